"""Every code block of the documentation site (mkdocs.yml: the pages under docs/) runs, and the built
site loads nothing from outside the machine.

A block is run by its language:

- ``python``: executed in a fresh namespace, in a temporary folder holding a copy of the repository's
  examples/ (so a block may read ``examples/NAME.toml``). The blocks of docs/*.md (the top folder) are
  run by tests/test_docs_examples.py already; this file runs those of the pages in docs/'s sub-folders.
- ``sh``/``console``/``bash``/``shell``, an unlabelled fence and an indented block: each command
  (``$ `` prompts, ``#`` comments and ``\\``-continued lines as a shell reads them) must be a ``softbot``
  command; it runs in-process through the CLI's entry point (``softbot.interfaces.cli.main.main``, what
  the ``softbot`` script calls) in such a folder and must exit 0, or with the code its line ends in
  (``# exit 2``).
- ``toml``: parsed (a robot file or a fragment of one must be valid TOML).
- ``text``: output shown to the reader, nothing to run.

A block is left out only where the line before it is ``<!-- illustrative: reason -->`` (the page says so
to the reader beside it), or, for the pages written before the site (docs/*.md), where
docs/hooks/not_run.toml gives a command's reason (each takes a minute or more: the suite must stay fast;
the site lists them at the top of their page).
"""

from __future__ import annotations

import os
import re
import shlex
import shutil
import subprocess
import sys
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
PAGES = sorted(DOCS.rglob("*.md"))

FENCE = re.compile(r"^(?P<indent> {0,3})```(?P<lang>[\w-]*)[^\n]*\n(?P<body>.*?)^(?P=indent)```[ \t]*$", re.M | re.S)
MARK = re.compile(r"<!--\s*(?:illustrative|no-test):\s*(\S.*?)\s*-->\s*$")
EXIT = re.compile(r"#\s*exit\s+(\d+)\s*$")
SHELL = {"", "sh", "bash", "console", "shell"}
SHOWN = {"text", "output"}

# Commands of the pages written before the site that the suite does not run, each with its reason (the
# page shows the list at its top). A command of those pages not listed there runs.
# An entry is its reason, or { reason, checked } where tests/test_docs_long.py runs the command another way.
NOT_RUN: dict[str, dict[str, Any]] = tomllib.loads((DOCS / "hooks" / "not_run.toml").read_text(encoding="utf-8"))


@dataclass(frozen=True)
class Block:
    page: Path
    line: int
    lang: str
    body: str
    skip: str | None

    @property
    def name(self) -> str:
        return f"{self.page.relative_to(ROOT)}:{self.line}"


def _indented_blocks(text: str) -> list[tuple[int, str]]:
    """(line, body) of each indented code block outside fences: a run of lines indented by 4 or more
    after a blank line, where the paragraph before is not a list item (whose continuation it would be)."""
    lines = text.splitlines()
    inside = [False] * len(lines)
    for m in FENCE.finditer(text):
        first = text.count("\n", 0, m.start())
        for i in range(first, text.count("\n", 0, m.end()) + 1):
            if i < len(inside):
                inside[i] = True
    out = []
    i = 0
    while i < len(lines):
        if (not inside[i] and lines[i].startswith("    ") and lines[i].strip() and i > 0
                and not lines[i - 1].strip()):
            before = next((x for x in reversed(lines[:i - 1]) if x.strip()), "")
            start = i
            while i < len(lines) and (lines[i].startswith("    ") or not lines[i].strip()) and not inside[i]:
                i += 1
            if not re.match(r"\s*([-*+]|\d+\.)\s", before) and not before.startswith("    "):
                out.append((start + 1, "\n".join(x[4:] for x in lines[start:i]).strip("\n") + "\n"))
            continue
        i += 1
    return out


def blocks(page: Path) -> list[Block]:
    text = page.read_text(encoding="utf-8")

    def mark(offset_line: int) -> str | None:
        before = text.splitlines()[: offset_line - 1]
        before = [x for x in before if x.strip()]
        m = MARK.search(before[-1]) if before else None
        return m.group(1) if m else None

    out = []
    for m in FENCE.finditer(text):
        line = text.count("\n", 0, m.start()) + 1
        body = "\n".join(x[len(m.group("indent")):] for x in m.group("body").splitlines()) + "\n"
        out.append(Block(page, line, m.group("lang").lower(), body, mark(line)))
    for line, body in _indented_blocks(text):
        out.append(Block(page, line, "", body, mark(line)))
    return sorted(out, key=lambda b: b.line)


def commands(body: str) -> list[tuple[str, int]]:
    """(command, expected exit code) of each command of a shell block."""
    out = []
    joined = re.sub(r"\\\n\s*", " ", body)
    for raw in joined.splitlines():
        line = raw.strip()
        if line.startswith("$ "):
            line = line[2:]
        if not line or line.startswith("#"):
            continue
        code = EXIT.search(line)
        out.append((line, int(code.group(1)) if code else 0))
    return out


BLOCKS = [b for p in PAGES for b in blocks(p)]
TOP = {p for p in PAGES if p.parent == DOCS}


def _not_run(block: Block, command: str) -> str | None:
    if block.page not in TOP:
        return None
    for prefix, entry in NOT_RUN.get(block.page.name, {}).items():
        if command.startswith(prefix):
            if isinstance(entry, str):
                return entry
            return f"{entry['reason']} (tests/test_docs_long.py runs it: {entry['checked']})"
    return None


def _cases() -> list:
    cases = []
    for b in BLOCKS:
        if b.lang in SHELL:
            for i, (cmd, code) in enumerate(commands(b.body)):
                cases.append(pytest.param(b, cmd, code, id=f"{b.name}#{i + 1}"))
        elif b.lang in ("python", "py") and b.page not in TOP:
            cases.append(pytest.param(b, None, 0, id=b.name))
    return cases


CASES = _cases()


@pytest.fixture
def workdir(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    shutil.copytree(ROOT / "examples", tmp_path / "examples")
    monkeypatch.chdir(tmp_path)
    return tmp_path


def test_the_site_has_runnable_blocks() -> None:
    """The site's own pages (outside docs/'s top folder) have python and softbot blocks, none left out."""
    own = [b for b in BLOCKS if b.page not in TOP]
    assert sum(b.lang == "python" for b in own) >= 5
    assert sum(b.lang in SHELL for b in own) >= 4
    assert [b.name for b in own if b.skip] == [], "a block of the site's own pages is left out"


def test_every_block_has_a_known_language() -> None:
    unknown = [f"{b.name} ({b.lang})" for b in BLOCKS if b.lang not in SHELL | SHOWN | {"python", "py", "toml"}]
    assert not unknown, f"blocks this test does not know how to run: {unknown}"


def test_the_top_pages_python_blocks_run_in_test_docs_examples() -> None:
    sys.path.insert(0, str(ROOT / "tests"))
    try:
        import test_docs_examples as other
    finally:
        sys.path.remove(str(ROOT / "tests"))
    covered = {(p, line) for p, line, _code, _reason in (c.values for c in other.CASES)}
    missing = [b.name for b in BLOCKS if b.lang == "python" and b.page in TOP and (b.page, b.line) not in covered]
    assert not missing, f"python blocks of docs/*.md that no test runs: {missing}"


def test_the_not_run_list_names_commands_that_exist() -> None:
    """Each reason of NOT_RUN is for a command still on its page (a stale entry fails here)."""
    for page, prefixes in NOT_RUN.items():
        cmds = [c for b in BLOCKS if b.page == DOCS / page and b.lang in SHELL for c, _ in commands(b.body)]
        for prefix in prefixes:
            assert any(c.startswith(prefix) for c in cmds), f"docs/{page}: no command starts with {prefix!r}"


@pytest.mark.parametrize("block,command,code", CASES)
def test_site_block_runs(block: Block, command: str | None, code: int, workdir: Path,
                         capsys: pytest.CaptureFixture[str]) -> None:
    if block.skip is not None:
        pytest.skip(f"illustrative: {block.skip}")
    if command is None:
        exec(compile(block.body, block.name, "exec"), {"__name__": "__docs_site__"})
        return
    reason = _not_run(block, command)
    if reason is not None:
        pytest.skip(reason)
    argv = shlex.split(command, comments=True)
    assert argv[0] == "softbot", f"{block.name}: {command!r} is not a softbot command; mark the block illustrative"
    from softbot.interfaces.cli.main import main

    try:
        got = main(argv[1:])
    except SystemExit as exc:  # argparse's own refusals
        got = int(exc.code or 0)
    out = capsys.readouterr()
    assert got == code, f"{block.name}: {command!r} exited {got}, expected {code}\n{out.err}"
    if code == 2:
        assert len(out.err.strip().splitlines()) == 1, out.err


@pytest.mark.parametrize("block", [b for b in BLOCKS if b.lang == "toml"], ids=lambda b: b.name)
def test_site_toml_parses(block: Block) -> None:
    tomllib.loads(block.body)


# What an offline site must not load: any src/href of a script, stylesheet, image, font or frame that
# leaves the machine (a link the reader clicks, <a href>, may point anywhere). The theme's script bundle
# holds two loaders that fetch from a CDN only when asked: mermaid, for a page with a mermaid diagram
# (none has one: checked below), and a ResizeObserver polyfill for browsers without it (none since 2020).
REMOTE = re.compile(r"<(?:script|link|img|iframe|source|video|audio)\b[^>]*\b(?:src|href)=\"(?:https?:)?//", re.I)
REMOTE_CSS = re.compile(r"(?:url\(\s*['\"]?(?:https?:)?//|@import\s+['\"]?(?:url\()?\s*['\"]?(?:https?:)?//)", re.I)


def _fresh_site() -> Path | None:
    """site/ when it was built after every source of the site last changed (`make test` builds it,
    strict, just before the tests: no second build), else None."""
    index = ROOT / "site" / "index.html"
    if not index.is_file():
        return None
    sources = [ROOT / "mkdocs.yml", *DOCS.rglob("*"), *(ROOT / "src" / "softbot").rglob("*.py")]
    newest = max(p.stat().st_mtime for p in sources if p.is_file())
    return index.parent if index.stat().st_mtime >= newest else None


def test_the_site_builds_strict_and_loads_nothing_remote(tmp_path: Path) -> None:
    site = _fresh_site()
    if site is None:
        mkdocs = shutil.which("mkdocs", path=str(Path(sys.executable).parent))
        if mkdocs is None:
            pytest.skip("mkdocs is not installed (pip install -e '.[dev]')")
        site = tmp_path / "site"
        run = subprocess.run([mkdocs, "build", "--strict", "--quiet", "--site-dir", str(site)], cwd=ROOT,
                             capture_output=True, text=True, timeout=300,
                             env={**os.environ, "NO_MKDOCS_2_WARNING": "1"})
        assert run.returncode == 0, run.stderr
    assert (site / "index.html").is_file() and (site / "reference" / "index.html").is_file()
    bad = []
    for f in site.rglob("*"):
        if f.suffix in (".html", ".css", ".js") and f.is_file():
            text = f.read_text(encoding="utf-8", errors="replace")
            hit = REMOTE.search(text) if f.suffix == ".html" else REMOTE_CSS.search(text)
            if hit:
                bad.append(f"{f.relative_to(site)}: {text[hit.start():hit.start() + 120]!r}")
    assert not bad, "the site loads from outside the machine:\n" + "\n".join(bad)
    mermaid = [str(f.relative_to(site)) for f in site.rglob("*.html") if 'class="mermaid"' in f.read_text("utf-8")]
    assert not mermaid, f"pages with a mermaid diagram make the theme fetch mermaid from a CDN: {mermaid}"
    reference = (site / "reference" / "index.html").read_text(encoding="utf-8")
    headed = set(re.findall(r'<h3 id="[^"]+" class="doc doc-heading">\s*<code[^>]*></code>\s*softbot\.(\w+)\s',
                            reference))
    import softbot

    public = set(softbot.__all__) - {"__version__"}
    assert headed == public, f"the API reference has {sorted(headed - public)} and misses {sorted(public - headed)}"
