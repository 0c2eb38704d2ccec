"""Reproductions of the papers' stated numbers: each module's ``run()`` returns ``Row``s, and
``reproduce(name)`` returns them as one ``Reproduction`` (a ``softbot.results.Result``).

Withheld values are never guessed: only numbers the papers state appear here.
"""

from __future__ import annotations

import importlib
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

from softbot.errors import InputError
from softbot.results import Flag, dataset_attrs, header

if TYPE_CHECKING:
    import xarray as xr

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


    def as_dict(self) -> dict[str, Any]:
        return {"quantity": self.quantity, "paper": self.paper, "softbot": self.softbot,
                "difference": self.difference, "unit": self.unit, "tolerance": self.tolerance,
                "uncertainty": self.uncertainty, "within": self.within, "note": self.note,
                "flags": [f.as_dict() for f in self.flags]}


@dataclass(frozen=True)
class Reproduction:
    """One paper's stated numbers beside softbot's: a ``Result`` whose ``flags`` are every row's
    flags, each once (each row keeps its own), and whose ``converged`` says row by row that the run
    behind the number carries no ``*not_converged`` flag. A row without a softbot number (the paper's
    data is not published) has no run, and its note says so: it is not a failure to converge."""

    study: str
    rows: tuple[Row, ...]

    @property
    def method(self) -> str:
        return f"reproduction of the {self.study} paper's stated numbers (softbot.studies.papers.reproduce)"

    @property
    def converged(self) -> tuple[bool, ...]:
        return tuple(not any(f.name.endswith("not_converged") for f in r.flags) for r in self.rows)

    @property
    def flags(self) -> tuple[Flag, ...]:
        return tuple(dict.fromkeys(f for r in self.rows for f in r.flags))

    def to_json(self) -> dict[str, Any]:
        return {**header(self), "study": self.study, "rows": [r.as_dict() for r in self.rows]}

    def to_dataset(self) -> xr.Dataset:
        import numpy as np
        import xarray as xr

        def col(values: list[float | None]) -> Any:
            return np.array([np.nan if v is None else v for v in values], dtype=float)

        q = [r.quantity for r in self.rows]
        data = {"paper": col([r.paper for r in self.rows]), "softbot": col([r.softbot for r in self.rows]),
                "difference": col([r.difference for r in self.rows])}
        ds = xr.Dataset({k: ("quantity", v) for k, v in data.items()}, coords={"quantity": q})
        ds = ds.assign(unit=("quantity", [r.unit for r in self.rows]),
                       within=("quantity", [np.nan if r.within is None else float(r.within) for r in self.rows]))
        for k in ds.data_vars:  # each row has its own unit: the ``unit`` variable names it
            ds[k].attrs["units"] = ""
        ds.coords["quantity"].attrs["units"] = ""
        ds.attrs.update(dataset_attrs(self), study=self.study)
        return ds


def reproduce(name: str) -> Reproduction:
    if name not in REPRODUCTIONS:
        raise InputError("reproduce", f"unknown study {name!r}; known: {', '.join(sorted(REPRODUCTIONS))}")
    return Reproduction(name, tuple(importlib.import_module(REPRODUCTIONS[name]).run()))
