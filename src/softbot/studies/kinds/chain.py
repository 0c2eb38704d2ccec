"""``softbot chain``'s robot-level entries: a chain of DEA/NiTi blocks (Atia et al. 2024) up its voltage
ramp under a tip load or force (``chain``), or with a creeping film along a voltage history in time
(``creeping_chain``, ``softbot chain --film``), the answer held against every block's validity envelope,
as one ``Result`` the command and ``softbot serve`` print."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from softbot.analyses.bending import BendResult, sweep_chain
from softbot.analyses.block_envelope import block_flags
from softbot.models.chain import Chain
from softbot.results import Flag, header, json_ready
from softbot.robotfile.chain import ChainInputs, build_chain
from softbot.studies.kinds.answer import Answer
from softbot.studies.kinds.block import CreepAnswer, history_times

MODEL = "chain of blocks (Atia et al. 2024, Eqs. 30-38)"


@dataclass(frozen=True)
class ChainAnswer(Answer):
    """The bend of a chain along its ramp (``bend``, SI), the chain it was solved on, and the flags of
    its blocks' envelopes."""

    inputs: ChainInputs
    chain: Chain
    bend: BendResult
    flags: tuple[Flag, ...]
    model: str = MODEL
    inner: ClassVar[str] = "bend"

    def to_json(self) -> dict[str, Any]:
        """The command's JSON (the names and units ``softbot chain --json`` has always had)."""
        r, c = self.bend, self.inputs
        theta_deg = np.degrees(r.theta)
        return {**header(self), **json_ready({
            "model": self.model, "ids": c.ids, "phi_deg": np.degrees(np.asarray(self.chain.phi)),
            "parameters": c.parameters, "load_N": c.load,
            "force_N": None if c.force is None else np.asarray(c.force, dtype=float),
            "voltage_kV": r.voltage / 1e3, "theta_deg": theta_deg, "total_theta_deg": np.sum(theta_deg, axis=1),
            "converged": r.converged, "stable": r.stable,
            "instability_voltage_kV": None if r.instability_voltage is None else r.instability_voltage / 1e3,
            "tip_position_mm": r.tip_position * 1e3,
            "centroids_mm": None if r.centroids is None else r.centroids * 1e3,
            "field_V_per_um": r.field * 1e-6, "above_breakdown": r.above_breakdown, "slack": r.slack,
        })}


def chain(inputs: ChainInputs, built: Chain | None = None) -> ChainAnswer:
    """The chain of ``inputs`` up its ramp and its blocks' flags; ``built``: the chain model already built
    from these inputs (``softbot serve`` keeps them warm). With a creeping film, in time instead:
    ``creeping_chain``."""
    model = build_chain(inputs) if built is None else built
    r = sweep_chain(model, inputs.voltages, inputs.load, inputs.force)
    return ChainAnswer(inputs=inputs, chain=model, bend=r,
                       flags=block_flags(inputs.values, r.voltage, _tip_load(inputs), r.theta, r.field))


def _tip_load(inputs: ChainInputs) -> float:
    """The tip load the envelope's payload bound checks (N): the hanging weight, or a tip force's size."""
    return inputs.load if inputs.force is None else float(np.linalg.norm(inputs.force))


def creeping_chain(inputs: ChainInputs, film_path: str, initial: str = "relaxed") -> CreepAnswer:
    """``softbot chain ... --film``: the chain of ``inputs``, its every block's film the fitted creeping law
    of ``film_path`` (``softbot material fit``), along its voltage history (``inputs.history``): its bend
    in time, held against every block's envelope beside the films' own flags."""
    from softbot.analyses.chain_creep import creep_chain
    from softbot.studies.materials.material_fit import load_params

    film = load_params(film_path, "--film")
    t, v = history_times(inputs.history)
    r = creep_chain(build_chain(inputs), film.law(), t, v, load=inputs.load, force=inputs.force, initial=initial)
    return CreepAnswer(creep=r, film=film.name, model=film.spec.name, parameters=inputs.parameters,
                       chain=True, ids=inputs.ids,
                       envelope=block_flags(inputs.values, r.voltage, _tip_load(inputs), r.theta, film=False))
