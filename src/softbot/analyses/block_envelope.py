"""A bending answer held against the building block's validity envelope (``data/validity/blocks.toml``).

Inputs were refused or passed when they were read (``robotfile.block_inputs.check_values``); what
is checked here needs the answer too: the rods' bending strain against NiTi's linear and
superelastic limits, the film field against breakdown, a slack film, and the voltages and loads
against the ranges the paper's model was calibrated on. One ``Flag`` per bound crossed, at its
worst point, so a table of angles never leaves the model's validity silently.
"""

from __future__ import annotations

from collections.abc import Sequence

import jax
import jax.numpy as jnp
import numpy as np

from softbot import validity
from softbot.components import dea_block as blk
from softbot.components.block_defaults import PAPER_DEFAULTS, envelope_inputs
from softbot.results import Flag

_tension = jax.jit(jax.vmap(blk.net_film_tension, in_axes=(0, 0, None)))
_field = jax.jit(jax.vmap(blk.field_in_film, in_axes=(0, 0, None)))


def block_flags(blocks: Sequence[dict[str, float]], voltage: np.ndarray, load: float | np.ndarray,
                theta: np.ndarray, field: np.ndarray | None = None, film: bool = True) -> tuple[Flag, ...]:
    """Flags of one answer: ``blocks`` the SI values of each block (base to tip), ``theta`` (K,) for one
    block or (K, m) for a chain, ``field`` the film field per point and block (V/m; computed from
    ``theta`` when not given, so an answer built on blocks, a grasp say, carries their breakdown flag
    too). NaN points (past a fold) are not checked. ``film=False`` leaves the film's field and tension
    out: a creeping film's answer checks them with its own law at its own state
    (``block_creep.history_flags``), which the blocks' hyperelastic film here is not."""
    v = np.atleast_1d(np.asarray(voltage, dtype=float))
    th = np.asarray(theta, dtype=float).reshape(len(v), -1)
    strain = np.concatenate([
        np.atleast_1d(validity.niti_bending_strain(b["D"], th[:, i], b["L"])) for i, b in enumerate(blocks)
    ])
    values: dict[str, object] = {"niti_strain": strain, "voltage": np.asarray(voltage, dtype=float),
                                 "payload": np.atleast_1d(np.asarray(load, dtype=float))}
    inputs = [envelope_inputs(b) for b in blocks]
    for q in ("rod_diameter", "free_length", "lambda1", "lambda2", "slenderness", "cap_fraction"):
        values[q] = np.array([x[q] for x in inputs])
    values["cap_contact"] = np.concatenate([_cap_contact(th[:, i], {**PAPER_DEFAULTS, **b})
                                            for i, b in enumerate(blocks)])
    if not film:
        return validity.BLOCKS.check(values)
    if field is None:
        field = np.stack([np.asarray(_field(jnp.asarray(th[:, i]), jnp.asarray(v), blk.make_block(b)))
                          for i, b in enumerate(blocks)], axis=1)
    values["film_field"] = np.asarray(field, dtype=float)
    values["breakdown_field"] = float(min({**PAPER_DEFAULTS, **b}["E_breakdown"] for b in blocks))
    values["film_tension"] = np.concatenate([
        np.asarray(_tension(jnp.asarray(th[:, i]), jnp.asarray(v), blk.make_block(b)))
        for i, b in enumerate(blocks)
    ])
    return validity.BLOCKS.check(values)


def _cap_contact(theta: np.ndarray, b: dict[str, float]) -> np.ndarray:
    """|θ| over the bend at which the caps' inner faces touch: on the film side (θ > 0) at d_cap/2 + h
    from the rods, on the rod side at d_cap/2 − h (the faces are L apart at the rods)."""
    arm = np.where(theta >= 0, 0.5 * b["d_cap"] + b["h"], max(0.5 * b["d_cap"] - b["h"], 1e-12))
    return np.abs(theta) * arm / b["L"]
