"""Many different chains at once: the coupled equilibria of every chain drawn from a set of block designs.

``solve_chains`` (``analyses.bending``) solves one chain at many voltages and loads; a design search
needs the converse: hundreds of thousands of chains (m blocks, each one of n designs, each with its own
direction angles φ) at one voltage and load. Here the designs are a table ``BlockParams`` with a
leading axis n, a chain is a row of indices into it, and the blocks are gathered inside the compiled
kernel, chunk by chunk, so memory grows with the chunk and not with the number of chains.

The energy is the full chain energy of ``models.chain`` (internal energies, block weights at their
centroids, tip weight and tip force): nothing is decoupled or approximated. What makes it fast on a CPU:

* the kinematic (weights and loads) gradient and Hessian in closed form
  (``models.chain.energy_derivatives_closed``; equal to autodiff's to round-off; a whole gradient and
  Hessian of a 3-block chain then costs about half the CPU time of the autodiff one);

* the start is each design's own unloaded equilibrium (θ minimising its internal energy alone), solved
  once per design and gathered: weights then only correct it, and 4 Newton steps certify almost every
  chain (``DESIGN_SOLVER``);
* a large batch is split into equal parts solved from one Python thread per core
  (``equilibrium.threaded``): one XLA map runs on one core, two run side by side (1.7x on 2 cores),
  and every chain's numbers are its own, bit for bit, whichever part it was in;
* the m × m Newton systems are solved by an unrolled LDLᵀ elimination written over the batch (LAPACK's
  batched solve and ``eigvalsh`` on tiny matrices cost more than the energy itself); its pivots are
  the positive-definiteness test: H is positive definite iff every pivot is > 0 (Sylvester), which is
  what ``stable`` reports, relative to the Hessian's scale as in ``analyses.equilibrium``.

A chain is reported ``ok`` only if the last Newton step was below ``xtol`` (quadratic convergence: the
error left is of order step²) and the Hessian there is positive definite. Unlike a path follower this
solve does not know which branch a ramp from 0 V would follow, so a search verifies its answers with
``analyses.bending.sweep_chain``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial

import jax
import jax.numpy as jnp
from jax import Array

from softbot.analyses.equilibrium import FixedNewton, batched, threaded
from softbot.components import dea_block as blk
from softbot.models import chain as ch
from softbot.models.kinematics import end_axis
from softbot.pytree import pytree_dataclass


@dataclass(frozen=True)
class BatchSolver:
    """Fixed capped Newton steps with the unrolled LDLᵀ solve; judged by the last step taken."""

    iters: int = 4
    max_step: float = 0.5
    xtol: float = 3e-7  # rad: the error left after a step this small is of order its square
    method = "fixed-step newton, unrolled LDL^T (batched chains)"


DESIGN_SOLVER = BatchSolver()


def ldl_solve(H: Array, g: Array) -> tuple[Array, Array]:
    """x = H⁻¹ g for one small symmetric H (m × m, m a trace-time constant) and its smallest LDLᵀ pivot.

    No pivoting: for a positive definite H the elimination is stable, and where H is not positive
    definite a pivot ≤ 0 says so (the caller then does not trust the step).
    """
    m = H.shape[0]
    zero = jnp.zeros_like(H[0, 0])
    L: list[list[Array]] = [[zero] * m for _ in range(m)]
    d: list[Array] = [zero] * m
    for j in range(m):
        s = H[j, j]
        for k in range(j):
            s = s - L[j][k] * L[j][k] * d[k]
        d[j] = s
        inv = 1.0 / jnp.where(s == 0, 1e-300, s)
        for i in range(j + 1, m):
            t = H[i, j]
            for k in range(j):
                t = t - L[i][k] * L[j][k] * d[k]
            L[i][j] = t * inv
    y: list[Array] = [zero] * m
    for i in range(m):
        t = g[i]
        for k in range(i):
            t = t - L[i][k] * y[k]
        y[i] = t
    x: list[Array] = [zero] * m
    for i in reversed(range(m)):
        t = y[i] / d[i]
        for k in range(i + 1, m):
            t = t - L[k][i] * x[k]
        x[i] = t
    return jnp.stack(x), jnp.min(jnp.stack(d))


@jax.jit  # eager, its vmapped unrolled Newton compiled ~80 one-op programs and dispatched them each call
def unloaded_angles(table: blk.BlockParams, voltage: Array) -> Array:
    """θ minimising each design's internal energy alone at ``voltage`` (n,): the chains' Newton start."""
    solver = FixedNewton(iters=8)
    return jax.vmap(lambda p: solver.minimize(blk.internal_energy, jnp.asarray(0.0), (voltage, p)).x)(table)


def coupled_equilibrium(
    chain: ch.Chain, theta0: Array, voltage: Array, load: Array, force: Array, solver: BatchSolver
) -> tuple[Array, Array, Array]:
    """(θ, step, min pivot / scale) of one chain from ``theta0``, by ``solver``'s capped Newton steps."""
    args = (voltage, load, force, chain)

    # a loop, not the steps unrolled: XLA compiled the unrolled m = 3 solve in ~4x the time of one step
    def newton_step(_: int, s: tuple[Array, Array, Array]) -> tuple[Array, Array, Array]:
        x, step, piv = s
        g, H = ch.energy_derivatives_closed(x, *args)
        d, piv_raw = ldl_solve(H, g)
        scale = jnp.max(jnp.abs(H))
        piv = piv_raw / scale
        d = -d
        # not a descent direction (H not positive definite here): a scaled gradient step instead
        d = jnp.where((piv > 0) & (jnp.dot(d, g) < 0), d, -g / jnp.max(jnp.abs(jnp.diag(H))))
        n = jnp.max(jnp.abs(d))
        d = d * jnp.minimum(1.0, solver.max_step / jnp.where(n > 0, n, 1.0))
        return x + d, jnp.max(jnp.abs(d)), piv

    return jax.lax.fori_loop(0, solver.iters, newton_step, (theta0, jnp.asarray(jnp.inf), jnp.asarray(-1.0)))


@pytree_dataclass
class ChainBatch:
    """Equilibria of N chains: angles (N, m) rad, tip (N, 3) m and tip axis (N, 3) in the base frame, ok."""

    theta: Array
    tip: Array
    tip_axis: Array
    ok: Array


def solve_design_chains(
    table: blk.BlockParams,
    index: Array,
    phi: Array,
    voltage: float | Array,
    load: float | Array = 0.0,
    force: Array | None = None,
    gravity_dir: tuple[float, float, float] = (0.0, 0.0, -1.0),
    solver: BatchSolver = DESIGN_SOLVER,
    batch_size: int = 1024,
    pad: bool = False,
) -> ChainBatch:
    """Coupled equilibria of N chains at one voltage and load: ``index`` (N, m) rows into ``table``
    (base to tip), ``phi`` (N, m) rad. Jitted once per (N, m, solver, batch size); table and index are
    arguments. N need not be a multiple of ``batch_size`` (``lax.map`` handles the remainder).
    ``pad``: solve N rounded up to one of a few sizes (``equilibrium.bucket``), for callers whose N
    changes from call to call."""
    f = jnp.zeros(3) if force is None else jnp.asarray(force, dtype=float)
    v = jnp.asarray(voltage, dtype=float)
    th0 = unloaded_angles(table, v)
    rest = (v, jnp.asarray(load, dtype=float), f, jnp.asarray(gravity_dir, dtype=float), solver, batch_size)
    return threaded(lambda idx, ph: _solve(table, th0, idx, ph, *rest), (index, jnp.asarray(phi, dtype=float)),
                    batch_size, pad)


@partial(jax.jit, static_argnames=("solver", "batch_size"))
def _solve(table: blk.BlockParams, th0: Array, index: Array, phi: Array, voltage: Array, load: Array,
           force: Array, gdir: Array, solver: BatchSolver, batch_size: int) -> ChainBatch:
    def one(idx: Array, ph: Array) -> tuple[Array, Array, Array, Array]:
        blocks = jax.tree_util.tree_map(lambda a: a[idx], table)
        chain = ch.Chain(blocks=blocks, phi=ph, gravity_dir=gdir, base_rotation=jnp.eye(3))
        x, step, piv = coupled_equilibrium(chain, th0[idx], voltage, load, force, solver)
        tips, _, R = ch.points(x, chain)
        axis = end_axis(R[-1], ph[-1], x[-1])
        ok = (step < solver.xtol) & (piv > 1e-12) & jnp.all(jnp.isfinite(x))
        return x, tips[-1], axis, ok

    x, tip, axis, ok = batched(one, index, phi, batch_size=batch_size)
    return ChainBatch(theta=x, tip=tip, tip_axis=axis, ok=ok)
