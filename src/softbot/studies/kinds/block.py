"""``softbot block``'s robot-level entries: one DEA/NiTi block (Atia et al. 2024) up its voltage ramp
under one tip load (``block``), or with a creeping film along a voltage history in time
(``creeping_block``, ``softbot block --film``), the answer held against the block's validity envelope,
as one ``Result`` the command prints."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from softbot.analyses.bending import BendResult, sweep_block
from softbot.analyses.block_envelope import block_flags
from softbot.components.dea_block import G, make_block
from softbot.results import Flag, header, json_ready
from softbot.robotfile.chain import BlockInputs, VoltageHistory
from softbot.studies.kinds.answer import Answer

MODEL = "single block (Atia et al. 2024, Eqs. 1-29; centreline kinematics Eq. 30-33)"


@dataclass(frozen=True)
class BlockAnswer(Answer):
    """The bend of one block along its ramp (``bend``, SI) with the envelope's flags."""

    inputs: BlockInputs
    bend: BendResult
    flags: tuple[Flag, ...]
    model: str = MODEL
    inner: ClassVar[str] = "bend"

    def to_json(self) -> dict[str, Any]:
        """The command's JSON (the names and units ``softbot block --json`` has always had)."""
        r, load = self.bend, self.inputs.load
        return {**header(self), **json_ready({
            "model": self.model, "parameters": self.inputs.values, "load_N": load, "load_g": load / G * 1e3,
            "voltage_kV": r.voltage / 1e3, "theta_deg": np.degrees(r.theta), "converged": r.converged,
            "stable": r.stable,
            "instability_voltage_kV": None if r.instability_voltage is None else r.instability_voltage / 1e3,
            "tip_position_mm": r.tip_position * 1e3, "field_V_per_um": r.field * 1e-6,
            "above_breakdown": r.above_breakdown, "slack": r.slack,
        })}


def block(inputs: BlockInputs) -> BlockAnswer:
    """The block of ``inputs`` up its ramp (continuation through its folds) and its flags (with a
    creeping film, in time instead: ``creeping_block``)."""
    r = sweep_block(make_block(inputs.values), inputs.voltages, inputs.load)
    flags = block_flags([inputs.values], r.voltage, inputs.load, r.theta, r.field)
    return BlockAnswer(inputs=inputs, bend=r, flags=flags)


def creeping_block(inputs: BlockInputs, film_path: str, initial: str = "relaxed") -> CreepAnswer:
    """The block of ``inputs`` with the fitted creeping film of ``film_path`` (``softbot material fit``)
    along its voltage history (``inputs.history``): its bend in time, from a ``relaxed`` or a ``fresh``
    film, held against the block's envelope (rods, caps, voltages, load) beside the film's own flags."""
    from softbot.analyses.block_creep import creep_block
    from softbot.studies.materials.material_fit import load_params

    film = load_params(film_path, "--film")
    t, v = history_times(inputs.history)
    r = creep_block(make_block(inputs.values), film.law(), t, v, load=inputs.load, initial=initial)
    return CreepAnswer(creep=r, film=film.name, model=film.spec.name, parameters=inputs.values,
                       envelope=block_flags([inputs.values], r.voltage, inputs.load, r.theta, film=False))


def history_times(history: VoltageHistory | None) -> tuple[np.ndarray, np.ndarray]:
    """The times (s) and voltages (V) of a read voltage history (``softbot block/chain --film``)."""
    from softbot.analyses.block_creep import voltage_history

    if history is None:
        raise ValueError("a creeping film's answer needs the inputs' voltage history (read with --film)")
    return voltage_history(history.kind, history.amplitude, history.duration, n=history.steps,
                           period=history.period)


@dataclass(frozen=True)
class CreepAnswer(Answer):
    """A creeping block's (or chain's) bend in time (``creep``: softbot.analyses.block_creep's or
    chain_creep's result), its film, and the blocks' parameters."""

    creep: Any
    film: str  # the fitted law's name
    model: str  # the law's model
    parameters: Any = None  # the block's values, or the parameters set for every block of a chain
    chain: bool = False  # a chain's answer (its JSON names the blocks' design IDs)
    ids: Any = None  # the chain's design IDs (None for custom blocks)
    envelope: tuple[Flag, ...] = ()  # the blocks' envelope (rods, caps, voltages, load) along the history
    inner: ClassVar[str] = "creep"

    @property
    def flags(self) -> tuple[Flag, ...]:
        return tuple(self.creep.flags) + tuple(self.envelope)

    def to_json(self) -> dict[str, Any]:
        """The command's JSON: the creep result's, with the film, its law and the parameters, and the
        answer's flags (the film's and the envelope's)."""
        extra = {"film": self.film, "model": self.model}
        extra.update({"ids": self.ids} if self.chain else {})
        return {**self.creep.to_json(), **header(self), **json_ready({**extra, "parameters": self.parameters})}
