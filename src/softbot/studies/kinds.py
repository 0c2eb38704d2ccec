"""The registry of robot kinds: what ``sweep`` and ``fit`` compute from a robot document of each kind.

A kind's module provides ``sweep_outputs(doc) -> dict[str, float | bool]`` (the scalar results a sweep
records for one parameter set, validating ``doc`` itself: InputError on bad input) and optionally
``walk_outputs`` / ``batched_outputs`` / ``batched_points`` (walking robots) or ``fit_outputs``
(``fit``'s ``<kind>.<name>`` targets). The documents are parsed by ``softbot.robotfile``, whose
``KIND_NAMES`` lists the same kinds.
"""

from __future__ import annotations

from types import ModuleType
from typing import Any

from softbot.errors import InputError
from softbot.studies import chain_outputs, frame_outputs

KINDS: dict[str, ModuleType] = {
    "chain": chain_outputs,
    "frame": frame_outputs,
}


def kind_module(doc: dict[str, Any]) -> ModuleType:
    """The outputs module of the document's ``kind`` (InputError for an unknown kind)."""
    kind = doc.get("kind")
    if kind not in KINDS:
        raise InputError("kind", f"unknown robot kind {kind!r}; known: {', '.join(sorted(KINDS))}")
    return KINDS[str(kind)]
