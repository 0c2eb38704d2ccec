"""Every ```python block of README.md and docs/*.md runs (in the style of scikit-fem's
test_examples.py): each block is executed in a fresh namespace, in a temporary working folder that
holds a copy of the repository's examples/, so a block may read ``examples/NAME.toml``.

A block is left out only where the line before it is an explicit ``<!-- no-test: reason -->``."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
FENCE = re.compile(r"^```python[^\n]*\n(.*?)^```", re.M | re.S)
NO_TEST = re.compile(r"<!--\s*no-test:\s*(\S.*?)\s*-->\s*$")


def blocks(path: Path) -> list[tuple[int, str, str | None]]:
    """(line, code, reason it is left out or None) of each python block of ``path``."""
    text = path.read_text(encoding="utf-8")
    out = []
    for m in FENCE.finditer(text):
        before = text[: m.start()].rstrip("\n").splitlines()
        skip = NO_TEST.search(before[-1]) if before else None
        out.append((text.count("\n", 0, m.start()) + 1, m.group(1), skip.group(1) if skip else None))
    return out


CASES = [pytest.param(p, line, code, reason, id=f"{p.relative_to(ROOT)}:{line}")
         for p in DOCS for line, code, reason in blocks(p)]


def test_the_docs_have_examples() -> None:
    assert len(CASES) >= 6
    assert any(p.name == "README.md" for p, *_ in (c.values for c in CASES))


@pytest.mark.parametrize("path,line,code,reason", CASES)
def test_docs_example_runs(path: Path, line: int, code: str, reason: str | None, tmp_path: Path,
                           monkeypatch: pytest.MonkeyPatch) -> None:
    if reason is not None:
        pytest.skip(f"marked no-test: {reason}")
    shutil.copytree(ROOT / "examples", tmp_path / "examples")
    monkeypatch.chdir(tmp_path)
    exec(compile(code, f"{path.relative_to(ROOT)}:{line}", "exec"), {"__name__": "__docs_example__"})


def test_every_public_name_is_shown_in_the_api_doc() -> None:
    import softbot

    text = (ROOT / "docs" / "api.md").read_text(encoding="utf-8")
    missing = [n for n in softbot.__all__ if n != "__version__" and f"`{n}`" not in text]
    assert not missing, f"docs/api.md does not list {missing}"
    for name in softbot.__all__:
        assert getattr(softbot, name) is not None
