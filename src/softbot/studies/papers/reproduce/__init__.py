"""Reproductions of the papers' stated numbers: each module's ``run()`` returns ``Row``s.

Withheld values are never guessed: only numbers the papers state appear here.
"""

from __future__ import annotations

import importlib
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

from softbot.errors import InputError
from softbot.results import Flag

REPRODUCTIONS: Mapping[str, str] = MappingProxyType({
    "building-blocks": "softbot.studies.papers.reproduce.building_blocks",
    "bristle-robot": "softbot.studies.papers.reproduce.bristle_robot",
    "piezo-crawler": "softbot.studies.papers.reproduce.piezo_crawler",
})


@dataclass(frozen=True)
class Row:
    quantity: str
    paper: float | None
    softbot: float | None
    unit: str
    tolerance: str  # e.g. "2 %" or "±2 Hz", with its reason in ``note``
    within: bool | None  # None where the paper gives no tolerance to judge by
    note: str = ""
    flags: tuple[Flag, ...] = ()  # the validity flags of the run behind the number (empty: clean)
    # the number's standard error where it is a statistic (a gait's mean over cycles, batch means), in
    # ``unit``; None where it is deterministic. Two runs of a chaotic gait under another arithmetic take
    # other trajectories: their numbers differ by this spread, not by round-off
    uncertainty: float | None = None
    # other values tied with this one within its spread (a speed curve's peaks: SpeedCurve.tied_peaks)
    alternatives: tuple[float, ...] = ()

    @property
    def difference(self) -> float | None:
        if self.paper is None or self.softbot is None:
            return None
        return self.softbot - self.paper


def reproduce(name: str) -> list[Row]:
    if name not in REPRODUCTIONS:
        raise InputError("reproduce", f"unknown study {name!r}; known: {', '.join(sorted(REPRODUCTIONS))}")
    return importlib.import_module(REPRODUCTIONS[name]).run()
