"""mkdocs hooks: the API reference page lists every name of ``softbot.__all__``, each documented from the
module that defines it (static analysis of its source by mkdocstrings/griffe), and headed by the name a
user imports (``softbot.modes``).

The names and their modules come from the package itself (``softbot._LAZY``, the table its lazy
``__getattr__`` reads), so moving a function to another module re-points the reference with no edit here.
The page marks the place with ``<!-- softbot.__all__ -->``.

A page with commands the tests do not run (not_run.toml beside this file, read by tests/test_docs_site.py
too) says so at its top, with each command's reason.
"""

from __future__ import annotations

import importlib
import tomllib
from pathlib import Path
from typing import Any

MARK = "<!-- softbot.__all__ -->"

# sections of the reference, in the pipeline's order; a name goes to the first whose module prefix it has
SECTIONS = [
    ("Set-up", ("softbot.configuration",)),
    ("Quantities and errors", ("softbot.units", "softbot.errors")),
    ("Robot files", ("softbot.robotfile",)),
    ("Models", ("softbot.models", "softbot.components", "softbot.energy")),
    ("Analyses", ("softbot.analyses",)),
    ("Studies", ("softbot.studies",)),
    ("Results", ("softbot.results",)),
    ("The validity envelope", ("softbot.validity",)),
]


def public_paths() -> dict[str, str]:
    """``{name: dotted path of its definition}`` for every public name but ``__version__``."""
    softbot = importlib.import_module("softbot")
    lazy: dict[str, str] = softbot._LAZY
    out = {}
    for name in softbot.__all__:
        if name == "__version__":
            continue
        if name in lazy:
            module, _, attr = lazy[name].partition(":")
            out[name] = f"{module}.{attr or name}"
        else:  # imported eagerly by softbot/__init__.py
            out[name] = f"{getattr(softbot, name).__module__}.{name}"
    return out


def reference_markdown() -> str:
    paths = public_paths()
    placed: dict[str, list[str]] = {title: [] for title, _ in SECTIONS}
    for name, path in paths.items():
        title = next((t for t, prefixes in SECTIONS if path.startswith(prefixes)), None)
        if title is None:
            raise ValueError(f"softbot.{name} ({path}): no section of the API reference takes its module")
        placed[title].append(name)
    parts = []
    for title, names in placed.items():
        if not names:
            continue
        parts.append(f"## {title}\n")
        for name in sorted(names, key=str.lower):
            module, _, attr = paths[name].rpartition(".")
            parts.append(f"::: {paths[name]}\n    options:\n      heading: \"softbot.{name}\"\n"
                         f"      toc_label: \"{name}\"\n")
            parts.append(f"*Defined in `{module}`" + (f" as `{attr}`" if attr != name else "") + ".*\n")
    return "\n".join(parts)


NOT_RUN: dict[str, dict[str, Any]] = tomllib.loads((Path(__file__).parent / "not_run.toml").read_text("utf-8"))

HOW = {
    "session": "the tests run it as written, its rows the test session's one reproduction",
    "python": "the tests run its code as written, in-process",
    "dry": ("the test command runs it as written up to the computation (parsed, its files read, every input "
            "validated); `make test-long`, which CI runs, computes it in full"),
    "sequence": "the tests run it as written and in full, after the block's lines before it, in one folder",
    "benchmark": "`make test-long`, which CI runs, runs it as written",
}


def _why(entry: Any) -> str:
    if isinstance(entry, str):
        return entry
    return f"{entry['reason']}; {HOW[entry['checked']]} (`tests/test_docs_long.py`)"


def not_run_note(reasons: dict[str, Any]) -> str:
    rows = "\n".join(f"    - `{prefix.strip()} ...`: {_why(reason)}" for prefix, reason in reasons.items())
    return ('!!! note "Long commands on this page"\n    Every other code block on this site runs in full '
            "in the tests (`tests/test_docs_site.py`); these are run another way or not at all, each for the "
            "reason given:\n\n" + rows + "\n")


def on_page_markdown(markdown: str, page: Any, **kwargs: Any) -> str:
    if MARK in markdown:
        markdown = markdown.replace(MARK, reference_markdown())
    reasons = NOT_RUN.get(page.file.src_uri)
    if reasons:
        title, _, rest = markdown.partition("\n")  # after the page's title
        markdown = f"{title}\n\n{not_run_note(reasons)}\n{rest}"
    return markdown
