"""The paper robots' example files (``examples/*.toml``): robots are data, not code, so the studies
and reproductions read them from the source tree."""

from __future__ import annotations

from importlib import resources
from pathlib import Path
from typing import Any


def example_path(name: str) -> Path:
    """``examples/<name>`` of the source tree (the checkout this package is installed from)."""
    here = Path(__file__).resolve()
    for parent in here.parents:
        cand = parent / "examples" / name
        if cand.is_file():
            return cand
    return Path(str(resources.files("softbot"))).parent.parent / "examples" / name


def load_example(name: str, **values: Any) -> dict[str, Any]:
    """The example robot document, with fields set by (dotted or unique) name."""
    from softbot.robotfile.document import load_robot_file, with_values

    path = example_path(name)
    if not path.is_file():
        raise FileNotFoundError(f"the paper's robot file {path} is missing")
    doc = load_robot_file(path)
    return with_values(doc, values) if values else doc
