"""What ``design_chain`` answers (softbot.analyses.design.design_chain): one verified design (``ChainDesign``) and
the search's result (``ChainDesignResult``), with the search's limits and method words.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from softbot.analyses.design.design_inputs import TipTarget
from softbot.models.designs import DESIGN_D, DESIGN_L, DESIGN_LAMBDA1
from softbot.results import Flag, dataset_attrs, header, json_ready

if TYPE_CHECKING:
    import xarray as xr


EXHAUSTIVE_MAX = 2_000_000  # chain evaluations (chains × targets × voltages) searched exhaustively by default
CUSTOM_BOUNDS = {"D": (DESIGN_D[0], DESIGN_D[-1]), "L": (DESIGN_L[0], DESIGN_L[-1]),
                 "lambda1": (DESIGN_LAMBDA1[0], DESIGN_LAMBDA1[-1])}
METHOD_EXHAUSTIVE = "exhaustive batched coupled equilibria, then least-squares refinement, verified by sweep_chain"
METHOD_BEAM = ("beam search with rigorous prefix bounds (branch and bound with prove), batched coupled equilibria, "
               "refinement, verified by sweep_chain")


@dataclass(frozen=True)
class ChainDesign:
    """One verified candidate: blocks base to tip, its voltages and its verified tips and error."""

    ids: tuple[int, ...]  # table designs searched from (the start of a custom refinement)
    blocks: tuple[dict[str, float], ...]  # SI D, L, lambda1 of each block (custom: refined values)
    phi: np.ndarray  # (m,) rad
    voltages: np.ndarray  # (T,) V per target
    tips: np.ndarray  # (T, 3) m, verified forward solve
    axes: np.ndarray  # (T, 3) tip axis
    theta: np.ndarray  # (T, m) rad
    errors: np.ndarray  # (T,) m (with direction terms)
    error: float  # m, RMS over targets
    search_error: float  # m, the discrete search's error before refinement
    stable: bool
    flags: tuple[Flag, ...] = ()

    def as_dict(self) -> dict[str, Any]:
        return {
            "ids": list(self.ids), "custom": [{k: v for k, v in b.items()} for b in self.blocks],
            "phi_deg": np.degrees(self.phi), "voltage_kV": self.voltages / 1e3, "tip_mm": self.tips * 1e3,
            "tip_axis": self.axes, "theta_deg": np.degrees(self.theta), "errors_mm": self.errors * 1e3,
            "error_mm": self.error * 1e3, "search_error_mm": self.search_error * 1e3, "stable": self.stable,
            "flags": list(self.flags),
        }


@dataclass(frozen=True)
class ChainDesignResult:
    targets: tuple[TipTarget, ...]
    designs: tuple[ChainDesign, ...]  # best first
    search: str  # "exhaustive" or "beam"
    evaluated: int  # chain equilibria solved in the discrete search
    space: int  # chains in the discrete space
    bound: float | None  # beam: no chain of the space has a smaller search error (m, RMS); None: none pruned
    pruned: int  # prefixes the beam pruned (0: the search was in effect exhaustive)
    dropped: tuple[str, ...]  # candidates dropped at verification, and why
    seconds: float
    method: str
    custom: bool = False
    flags: tuple[Flag, ...] = field(default=())
    certificate: Certificate | None = None  # the branch and bound after the beam (``prove``)

    @property
    def converged(self) -> bool:
        return bool(self.designs) and all(d.stable for d in self.designs)

    @property
    def gap(self) -> float | None:
        """Beam search: the best search error found less the bound (0: no chain of the space beats it)."""
        if self.search == "beam" and self.pruned == 0 and self.designs:
            return 0.0
        if self.bound is None or not self.designs:
            return None
        return max(0.0, self.designs[0].search_error - self.bound)

    def to_json(self) -> dict[str, Any]:
        return {**header(self), **json_ready({
            "search": self.search, "custom": self.custom, "evaluated_chains": self.evaluated,
            "space_chains": self.space, "pruned_prefixes": self.pruned,
            "bound_mm": None if self.bound is None else self.bound * 1e3,
            "gap_mm": None if self.gap is None else self.gap * 1e3,
            "certificate": None if self.certificate is None else {
                "proven": self.certificate.proven, "bound_mm": self.certificate.bound * 1e3,
                "prefixes_bounded": self.certificate.nodes, "chains_solved": self.certificate.solved,
                "stopped_at_block": self.certificate.stopped_at},
            "targets": [{"text": t.text, "position_mm": t.position * 1e3,
                         "voltage_kV": None if t.voltage is None else t.voltage / 1e3, "load_N": t.load,
                         "direction": t.direction} for t in self.targets],
            "designs": [d.as_dict() for d in self.designs], "dropped": list(self.dropped),
            "seconds": self.seconds,
        })}

    def to_dataset(self) -> xr.Dataset:
        """Over ``rank`` (best first), ``target``, ``block`` and ``xyz``."""
        import xarray as xr

        d = self.designs
        ds = xr.Dataset(
            {
                "ids": (("rank", "block"), np.array([c.ids for c in d], dtype=int).reshape(len(d), -1), {"units": ""}),
                "phi": (("rank", "block"), np.array([c.phi for c in d]).reshape(len(d), -1), {"units": "rad"}),
                "voltage": (("rank", "target"), np.array([c.voltages for c in d]).reshape(len(d), -1),
                            {"units": "V"}),
                "tip": (("rank", "target", "xyz"), np.array([c.tips for c in d]).reshape(len(d), -1, 3),
                        {"units": "m"}),
                "error": ("rank", np.array([c.error for c in d]), {"units": "m"}),
                "stable": ("rank", np.array([c.stable for c in d]), {"units": ""}),
                "target_position": (("target", "xyz"), np.array([t.position for t in self.targets]), {"units": "m"}),
            },
            coords={"xyz": ("xyz", ["x", "y", "z"], {"units": ""})},
            attrs={**dataset_attrs(self), "search": self.search, "evaluated_chains": self.evaluated},
        )
        return ds


@dataclass(frozen=True)
class Certificate:
    """Branch and bound after the beam: every prefix whose rigorous bound exceeds the best error found is
    pruned, the rest expanded, and the chains left at the last level solved."""

    proven: bool  # every chain of the space is below the bound or was solved
    bound: float  # m, RMS: no chain of the space has a smaller search error
    nodes: int  # prefixes bounded
    solved: int  # chain equilibria solved at the last level
    stopped_at: int | None  # the level (blocks) at which more than max_nodes prefixes survived
