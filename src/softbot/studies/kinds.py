"""The registry of robot kinds: what ``sweep`` and ``fit`` compute from a robot document of each kind.

A kind's module provides ``sweep_outputs(doc) -> dict[str, float | bool]`` (the scalar results a sweep
records for one parameter set, validating ``doc`` itself: InputError on bad input) and optionally
``walk_outputs`` / ``batched_outputs`` / ``batched_points`` (walking robots) or ``fit_outputs``
(``fit``'s ``<kind>.<name>`` targets). The documents are parsed by ``softbot.robotfile``, whose
``KIND_NAMES`` lists the same kinds.

The modules are named, not imported, here: they load the compute layers, and the CLI refuses an
unknown kind through this registry before any of that is imported (``softbot --help`` and refusals
stay fast). A kind outside softbot registers by adding its module's name to ``KINDS``.
"""

from __future__ import annotations

import importlib
from types import ModuleType
from typing import Any

from softbot.errors import InputError

KINDS: dict[str, str] = {
    "chain": "softbot.studies.chain_outputs",
    "frame": "softbot.studies.frame_outputs",
}


def check_kind(doc: dict[str, Any]) -> str:
    """The document's ``kind``, refused (InputError) when no module computes it."""
    kind = doc.get("kind")
    if kind not in KINDS:
        raise InputError("kind", f"unknown robot kind {kind!r}; known: {', '.join(sorted(KINDS))}")
    return str(kind)


def kind_module(doc: dict[str, Any]) -> ModuleType:
    """The outputs module of the document's ``kind`` (InputError for an unknown kind)."""
    return importlib.import_module(KINDS[check_kind(doc)])
