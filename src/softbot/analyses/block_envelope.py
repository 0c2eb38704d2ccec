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
from softbot.components.block_defaults import PAPER_DEFAULTS, bend_quantities, envelope_inputs
from softbot.results import Flag

_tension = jax.jit(jax.vmap(blk.net_film_tension, in_axes=(0, 0, None)))
_field = jax.jit(jax.vmap(blk.field_in_film, in_axes=(0, 0, None)))


# the envelope's input quantities an answer is held against, one value per block
_PER_BLOCK = ("rod_diameter", "free_length", "lambda1", "lambda2", "slenderness", "cap_fraction")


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
    params = [blk.make_block(b) for b in blocks] if film else []
    inputs = [envelope_inputs(b) for b in blocks]
    bent = [bend_quantities(b, th[:, i]) for i, b in enumerate(blocks)]
    values: dict[str, object] = {q: np.array([x[q] for x in inputs]) for q in _PER_BLOCK}
    values.update({q: np.concatenate([x[q] for x in bent]) for q in ("niti_strain", "cap_contact")})
    values.update({"voltage": v, "payload": np.atleast_1d(np.asarray(load, dtype=float))})
    if not film:
        return validity.BLOCKS.check(values)
    if field is None:
        field = np.stack([np.asarray(_field(jnp.asarray(th[:, i]), jnp.asarray(v), p))
                          for i, p in enumerate(params)], axis=1)
    values["film_field"] = np.asarray(field, dtype=float)
    values["breakdown_field"] = float(min({**PAPER_DEFAULTS, **b}["E_breakdown"] for b in blocks))
    values["film_tension"] = np.concatenate([np.asarray(_tension(jnp.asarray(th[:, i]), jnp.asarray(v), p))
                                             for i, p in enumerate(params)])
    return validity.BLOCKS.check(values)

