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

import math
from dataclasses import dataclass, replace
from functools import partial
from typing import TYPE_CHECKING, Any

import jax
import jax.numpy as jnp
import numpy as np
from jax import Array

from softbot.analyses.equilibrium import (
    Equilibrium,
    FixedNewton,
    LastStep,
    Newton,
    PathResult,
    Solver,
    batched,
    follow,
    minimize,
)
from softbot.components import dea_block as blk
from softbot.models import chain as ch
from softbot.models import single_block as sb
from softbot.results import Flag, dataset_attrs, header, json_ready

if TYPE_CHECKING:
    import xarray as xr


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
    """Equilibrium angles of a chain (rad). Jitted per chain shape (number of blocks), the chain an argument.

    Without ``theta0`` the start is each block's own equilibrium with gravity and loads left out (cheap
    scalar solves): the coupling through the weights is then a small correction, and Newton needs
    about half the iterations it needs from a straight chain.
    """
    f = jnp.zeros(3) if force is None else jnp.asarray(force, dtype=float)
    x0 = None if theta0 is None else jnp.asarray(theta0, dtype=float)
    return _solve_chain(chain, jnp.asarray(voltage, dtype=float), jnp.asarray(load, dtype=float), f, x0,
                        solver or Newton())


def decoupled_guess(chain: ch.Chain, voltage: Array) -> Array:
    """θ_m minimising each block's internal energy alone (no weights, no loads)."""
    v = jnp.broadcast_to(voltage, chain.phi.shape)
    solver = FixedNewton(iters=6)
    return jax.vmap(lambda vv, p: solver.minimize(blk.internal_energy, jnp.asarray(0.0), (vv, p)).x)(
        v, chain.blocks
    )


@partial(jax.jit, static_argnames=("solver",))
def _solve_chain(
    chain: ch.Chain, voltage: Array, load: Array, force: Array, x0: Array | None, solver: Solver
) -> Equilibrium:
    start = decoupled_guess(chain, voltage) if x0 is None else x0
    return minimize(ch.ENERGY, start, (voltage, load, force, chain), solver)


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
    flags: tuple[Flag, ...] = ()

    @property
    def valid(self) -> np.ndarray:
        return self.converged & self.stable

    def to_json(self) -> dict[str, Any]:
        return {**header(self), **json_ready({
            "voltage": self.voltage, "theta": self.theta, "stable": self.stable,
            "instability_voltage": self.instability_voltage, "field": self.field,
            "above_breakdown": self.above_breakdown, "slack": self.slack, "tip_position": self.tip_position,
            "centroids": self.centroids,
        })}

    def to_dataset(self) -> xr.Dataset:
        """Over ``voltage`` (and ``block`` for a chain); ``instability_voltage`` an attribute (NaN: none)."""
        import xarray as xr

        per = ("voltage",) if self.theta.ndim == 1 else ("voltage", "block")
        data: dict[str, Any] = {
            "theta": (per, self.theta, {"units": "rad"}),
            "converged": ("voltage", self.converged, {"units": ""}),
            "stable": ("voltage", self.stable, {"units": ""}),
            "field": (per, self.field, {"units": "V/m"}),
            "above_breakdown": (per, self.above_breakdown, {"units": ""}),
            "slack": (per, self.slack, {"units": ""}),
            "tip_position": (("voltage", "xyz"), self.tip_position, {"units": "m"}),
        }
        if self.centroids is not None:
            data["centroids"] = (("voltage", "block", "xyz"), self.centroids, {"units": "m"})
        iv = np.nan if self.instability_voltage is None else self.instability_voltage
        ds = xr.Dataset(data, coords={"voltage": ("voltage", self.voltage, {"units": "V"}), "xyz": ["x", "y", "z"]},
                        attrs={**dataset_attrs(self), "instability_voltage": iv})
        ds["xyz"].attrs["units"] = ""
        return ds


def film_flags(theta: Array, voltage: Array, p: blk.BlockParams) -> tuple[Array, Array, Array]:
    """Field in the film, whether it exceeds breakdown, whether the film is slack — one block."""
    E = blk.field_in_film(theta, voltage, p)
    tension = blk.net_film_tension(theta, voltage, p)
    return E, E > p.E_breakdown, tension <= 0


_chain_flags = jax.jit(jax.vmap(film_flags, in_axes=(0, None, 0)))
_chain_points = jax.jit(ch.points)
_METHOD = "newton path-following (local Newton, fold located by bisection + extended system)"


def sweep_block(p: blk.BlockParams, voltages: np.ndarray, load: float) -> BendResult:
    """A single block up a voltage ramp (scalar energy of ``models.single_block``)."""
    path = follow(sb.energy, 0.0, np.asarray(voltages, dtype=float), (jnp.asarray(load), p))
    r = _path_result(path, ch.make_chain([p]), np.asarray(path.x)[:, None])
    return replace(
        r, theta=r.theta[:, 0], field=r.field[:, 0], above_breakdown=r.above_breakdown[:, 0], slack=r.slack[:, 0],
        centroids=None,
    )


MAX_STEP_V = 100.0  # continuation step toward a single voltage (the CLI's default ramp step, 0.1 kV)


def path_to(voltages: np.ndarray) -> np.ndarray:
    """The ramp itself, or for a single voltage V a ramp 0 → V in steps of at most MAX_STEP_V."""
    if voltages.size > 1 or voltages[0] == 0:
        return voltages
    n = max(1, math.ceil(float(voltages[0]) / MAX_STEP_V))
    return np.linspace(0.0, float(voltages[0]), n + 1)


def sweep_chain(
    chain: ch.Chain, voltages: np.ndarray, load: float, force: np.ndarray | None = None
) -> BendResult:
    m = chain.phi.shape[0]
    f = jnp.zeros(3) if force is None else jnp.asarray(force, dtype=float)
    path = follow(ch.ENERGY, jnp.zeros(m), np.asarray(voltages, dtype=float), (jnp.asarray(load), f, chain))
    return _path_result(path, chain, np.asarray(path.x))


def _path_result(path: PathResult, chain: ch.Chain, x: np.ndarray) -> BendResult:
    """Positions and film flags at every valid point of a followed branch; NaN / False elsewhere."""
    valid = path.valid
    K, m = x.shape
    th = np.where(valid[:, None], x, np.nan)
    tips = np.full((K, 3), np.nan)
    mids = np.full((K, m, 3), np.nan)
    fields = np.full((K, m), np.nan)
    bd = np.zeros((K, m), dtype=bool)
    sl = np.zeros((K, m), dtype=bool)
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
        method=_METHOD,
    )


FAST_BLOCK_SOLVER = FixedNewton(iters=5, max_step=0.8, judge=LastStep())


def solve_blocks(
    p: blk.BlockParams,
    voltage: Array,
    load: Array,
    solver: Solver = FAST_BLOCK_SOLVER,
    batch_size: int = 2048,
) -> tuple[Array, Array]:
    """Many independent single-block equilibria at once (leading axis of every argument).

    Returns (θ, ok) with ok = converged & stable. Only what is needed leaves the kernel: asking XLA for
    every field of ``Equilibrium`` over a large batch costs about half the throughput.
    """
    return _solve_blocks(p, jnp.asarray(voltage), jnp.asarray(load), solver, batch_size)


@partial(jax.jit, static_argnames=("solver", "batch_size"))
def _solve_blocks(
    p: blk.BlockParams, voltage: Array, load: Array, solver: Solver, batch_size: int
) -> tuple[Array, Array]:
    def one(pp: blk.BlockParams, v: Array, w: Array) -> tuple[Array, Array]:
        r = minimize(sb.energy, jnp.asarray(0.0), (v, w, pp), solver)
        return r.x, r.converged & r.stable

    return batched(one, p, voltage, load, batch_size=batch_size)


def solve_blocks_checked(p: blk.BlockParams, voltage: Array, load: Array) -> tuple[np.ndarray, np.ndarray]:
    """``solve_blocks`` with the fast solver, then the points it could not certify re-solved carefully
    (more Newton steps, then globalised Newton). ok is False only where no stable equilibrium was found."""
    th, ok = (np.array(a) for a in solve_blocks(p, voltage, load))
    bad = np.flatnonzero(~ok)
    for solver in (FixedNewton(iters=12), Newton(max_iter=80)):
        if bad.size == 0:
            break
        # pad to a power of two so that a different count of hard points does not recompile
        size = 1 << int(np.ceil(np.log2(bad.size)))
        idx = np.concatenate([bad, np.full(size - bad.size, bad[-1])])
        sub = jax.tree_util.tree_map(lambda x, idx=idx: x[idx], p)
        v = jnp.asarray(np.asarray(voltage)[idx])
        w = jnp.asarray(np.asarray(load)[idx])
        t2, ok2 = (np.asarray(a)[: bad.size] for a in solve_blocks(sub, v, w, solver, 256))
        th[bad], ok[bad] = t2, ok2
        bad = bad[~ok2]
    return th, ok


CHAIN_BATCH_SOLVER = FixedNewton(iters=4)


def solve_chains(
    chain: ch.Chain, voltage: Array, load: Array, solver: Solver = CHAIN_BATCH_SOLVER, batch_size: int = 512
) -> tuple[Array, Array]:
    """One chain design at many (voltage, tip weight) pairs: (θ (N, m), ok).

    The chain is an argument of the compiled solve, not a constant in it: one compilation per chain
    shape (number of blocks, film law), solver and batch size serves every chain of that shape."""
    return _solve_chains(chain, jnp.asarray(voltage), jnp.asarray(load), solver, batch_size)


@partial(jax.jit, static_argnames=("solver", "batch_size"))
def _solve_chains(chain: ch.Chain, voltage: Array, load: Array, solver: Solver, batch_size: int) -> tuple[Array, Array]:
    def one(v: Array, w: Array) -> tuple[Array, Array]:
        r = _solve_chain(chain, v, w, jnp.zeros(3), None, solver)
        return r.x, r.converged & r.stable

    return batched(one, voltage, load, batch_size=batch_size)
