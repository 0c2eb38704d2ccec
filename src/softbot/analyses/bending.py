"""Bending of blocks and chains versus voltage and load: equilibria, stability, honest flags.

Two ways to ask:

* ``solve_block`` / ``solve_chain`` — one equilibrium per (design, voltage, load), jit- and
  vmap-able, for tables, benchmarks and calibration. Each result carries ``converged`` and ``stable``.
* ``sweep_block`` / ``sweep_chain`` — follow one branch of equilibria up a voltage ramp
  (``analyses.equilibrium.follow``); past the point where the branch ends (electromechanical
  instability, or no equilibrium at all) angles are NaN (null in JSON) and the voltage at which it was
  lost is reported.

Flags that never stop a result but are always reported: ``above_breakdown`` (film field E = V/t beyond
the material's breakdown strength) and ``slack`` (net film tension σ1 − εE² ≤ 0: the membrane would
wrinkle, where the energy model no longer holds).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial

import jax
import jax.numpy as jnp
import numpy as np
from jax import Array

from softbot.analyses.equilibrium import Equilibrium, FixedNewton, Newton, Solver, follow, minimize
from softbot.components import dea_block as blk
from softbot.models import chain as ch
from softbot.models import single_block as sb


def solve_block(
    p: blk.BlockParams, voltage: Array, load: Array, solver: Solver | None = None, theta0: Array | float = 0.0
) -> Equilibrium:
    """Equilibrium angle of one block (rad); ``load`` is a tip weight in N. Jitted; vmap-able."""
    return _solve_block(p, jnp.asarray(voltage, dtype=float), jnp.asarray(load, dtype=float),
                        jnp.asarray(theta0, dtype=float), solver or FixedNewton())


@partial(jax.jit, static_argnames=("solver",))
def _solve_block(p: blk.BlockParams, voltage: Array, load: Array, theta0: Array, solver: Solver) -> Equilibrium:
    return minimize(sb.energy, theta0, (voltage, load, p), solver)


def solve_chain(
    chain: ch.Chain,
    voltage: Array,
    load: Array,
    force: Array | None = None,
    solver: Solver | None = None,
    theta0: Array | None = None,
) -> Equilibrium:
    """Equilibrium angles of a chain (rad) from ``theta0`` (default straight). Jitted per chain length."""
    m = chain.phi.shape[0]
    x0 = jnp.zeros(m) if theta0 is None else jnp.asarray(theta0, dtype=float)
    f = jnp.zeros(3) if force is None else jnp.asarray(force, dtype=float)
    return _solve_chain(chain, jnp.asarray(voltage, dtype=float), jnp.asarray(load, dtype=float), f, x0,
                        solver or Newton())


@partial(jax.jit, static_argnames=("solver",))
def _solve_chain(chain: ch.Chain, voltage: Array, load: Array, force: Array, x0: Array, solver: Solver) -> Equilibrium:
    return minimize(ch.energy, x0, (voltage, load, force, chain), solver)


@dataclass(frozen=True)
class BendResult:
    """A voltage sweep of one block or chain. Angles in rad, lengths in m, NaN where invalid."""

    voltage: np.ndarray  # (K,)
    theta: np.ndarray  # (K,) for a block, (K, m) for a chain
    converged: np.ndarray  # (K,)
    stable: np.ndarray  # (K,)
    instability_voltage: float | None
    field: np.ndarray  # (K,) or (K, m), V/m
    above_breakdown: np.ndarray
    slack: np.ndarray
    tip_position: np.ndarray  # (K, 3)
    centroids: np.ndarray | None  # (K, m, 3) for chains
    method: str

    @property
    def valid(self) -> np.ndarray:
        return self.converged & self.stable


def _block_energy_path(theta: Array, voltage: Array, load: Array, p: blk.BlockParams) -> Array:
    return sb.energy(theta, voltage, load, p)


def _chain_energy_path(theta: Array, voltage: Array, load: Array, force: Array, c: ch.Chain) -> Array:
    return ch.energy(theta, voltage, load, force, c)


def film_flags(theta: Array, voltage: Array, p: blk.BlockParams) -> tuple[Array, Array, Array]:
    """Field in the film, whether it exceeds breakdown, whether the film is slack — one block."""
    E = blk.field_in_film(theta, voltage, p)
    tension = blk.net_film_tension(theta, voltage, p)
    return E, E > p.E_breakdown, tension <= 0


_block_flags = jax.jit(jax.vmap(film_flags, in_axes=(0, 0, None)))
_chain_flags = jax.jit(jax.vmap(film_flags, in_axes=(0, None, 0)))
_chain_points = jax.jit(ch.points)


def sweep_block(p: blk.BlockParams, voltages: np.ndarray, load: float) -> BendResult:
    path = follow(_block_energy_path, 0.0, np.asarray(voltages, dtype=float), (jnp.asarray(load), p))
    th = np.where(path.valid, path.x, np.nan)
    E, bd, sl = _block_flags(jnp.asarray(np.nan_to_num(th)), jnp.asarray(path.s), p)
    valid = path.valid
    tips = np.array(
        [np.asarray(sb_tip(t, p)) if v else np.full(3, np.nan) for t, v in zip(th, valid, strict=True)]
    )
    return BendResult(
        voltage=path.s,
        theta=th,
        converged=valid.copy(),
        stable=valid.copy(),
        instability_voltage=path.lost_at,
        field=np.where(valid, np.asarray(E), np.nan),
        above_breakdown=np.asarray(bd) & valid,
        slack=np.asarray(sl) & valid,
        tip_position=tips,
        centroids=None,
        method="newton path-following (local Newton, fold located by bisection + extended system)",
    )


def sb_tip(theta: float, p: blk.BlockParams) -> np.ndarray:
    """Tip of a single block standing along +Z, bending toward +X (same kinematics as a chain)."""
    c = ch.make_chain([p])
    tips, _, _ = _chain_points(jnp.atleast_1d(jnp.asarray(theta)), c)
    return np.asarray(tips[-1])


def sweep_chain(
    chain: ch.Chain, voltages: np.ndarray, load: float, force: np.ndarray | None = None
) -> BendResult:
    m = chain.phi.shape[0]
    f = jnp.zeros(3) if force is None else jnp.asarray(force, dtype=float)
    path = follow(_chain_energy_path, jnp.zeros(m), np.asarray(voltages, dtype=float), (jnp.asarray(load), f, chain))
    valid = path.valid
    th = np.where(valid[:, None], path.x, np.nan)
    tips = np.full((len(valid), 3), np.nan)
    mids = np.full((len(valid), m, 3), np.nan)
    fields = np.full((len(valid), m), np.nan)
    bd = np.zeros((len(valid), m), dtype=bool)
    sl = np.zeros((len(valid), m), dtype=bool)
    for k in np.flatnonzero(valid):
        t, c_, _ = _chain_points(jnp.asarray(th[k]), chain)
        tips[k] = np.asarray(t[-1])
        mids[k] = np.asarray(c_)
        E, b, s = _chain_flags(jnp.asarray(th[k]), jnp.asarray(path.s[k]), chain.blocks)
        fields[k], bd[k], sl[k] = np.asarray(E), np.asarray(b), np.asarray(s)
    return BendResult(
        voltage=path.s,
        theta=th,
        converged=valid.copy(),
        stable=valid.copy(),
        instability_voltage=path.lost_at,
        field=fields,
        above_breakdown=bd,
        slack=sl,
        tip_position=tips,
        centroids=mids,
        method="newton path-following (local Newton, fold located by bisection + extended system)",
    )
