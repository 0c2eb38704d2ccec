"""A rigorous lower bound on how close any completion of a chain's first blocks can bring its tip to a point.

A design search that grows chains base to tip (``studies.design_chain``'s beam search and its
branch and bound) needs, for a prefix of k blocks, a number no completion of it can beat. The prefix's
end is not known without its completion: the blocks still to come hang their weight (and the tip load)
off it at levers that depend on their own bending. What *is* known, and is all this bound uses:

1. **Where an equilibrium can be.** Block i is in equilibrium when its internal stiffness balances the
   generalised force of everything beyond it: U_int,i'(θ_i, V) = Q_i = −∂U_ext/∂θ_i. On the range the
   batched solver can reach (``analyses.chain_batch``: θ0 ± iters × max_step from the design's unloaded
   angle θ0, where its derivatives are finite) U_int,i' is sampled (``angle_grid``); it is increasing
   there for every table design at 0–3.5 kV (checked per design and voltage when sampled: a design
   whose samples are not increasing gets its whole reachable range, which is still a bound). So
   |Q_i| ≤ Q̄_i puts θ_i in [θ(−Q̄_i), θ(Q̄_i)], widened by one sample to each side.
2. **How large Q_i can be.** For a point mass w at x_p beyond block i,
   ∂(w up·x_p)/∂θ_i = w up·(R_i a_i') + w up·(ω_i × (x_p − e_i)), e_i block i's end, a_i the arc vector.
   With a(θ) = D(θ) f(θ), f the chord of a unit arc (|f| ≤ 1, |f'| ≤ ½) and D' = −h:
   |a'| ≤ h + |D|/2 (to the end) and h/2 + |D|/4 (to the centroid); and |up·(ω × r)| ≤ |r_⊥|, the
   part of r across gravity. So Q̄_i = w_i (h_i/2 + |D_i|/4) + Σ_beyond w_p (h_i + |D_i|/2 + lever_p),
   where lever_p bounds |(x_p − e_i)_⊥|: the centreline path between them (a chord is never longer than
   its arc), or the centre configuration's lever plus both points' deviations (item 3). The blocks
   still to come are counted with the heaviest candidate's weight, at levers growing by the longest
   candidate centreline per block.
3. **How far a point can move.** Over a box of angles, |∂x_p/∂θ_i| ≤ (h_i + |D_i|/2) + path(e_i, x_p)
   for i before p's block (the same two terms), so |x_p(θ) − x_p(θ_c)| ≤ Σ_i L_pi |θ_i − θ_c,i| about
   the box's centre θ_c.

Items 1–3 are applied in turn a few times (``sweeps``): each sweep starts from a box that holds every
equilibrium the solver can certify and ends with a smaller one that still does. The tip of any
completion is within the summed centreline lengths of the blocks to come of the prefix's end, so

    lb = max(0, dist(p, e_K(θ_c) + cone) − dev_K),

the cone having its apex at the prefix's end, its axis along the next block's base axis, the summed
centreline lengths of the blocks to come as its reach, and as its half-angle (n − ½) × their largest
bend plus the prefix's own angle uncertainty Σ|θ_i − θ_c,i| (a sum of chords each within that angle of
the axis stays in the cone while it is convex, half-angle < π/2; beyond, the ball of that reach).

The blocks still to come are themselves bounded the same way (``rest_bounds``): a block with n − 1
blocks and the tip load beyond it, each at the longest lever, so their centreline lengths are those of
their own reachable angles, not of any angle. What the bound does not use: the direction of gravity
relative to the chain (only |lever across gravity|), and the signs of the torques.

The bound is these inequalities evaluated in floating point, up to rounding and two assumptions that
are checked numerically but not proven: U_int' is monotone between samples 2 mrad apart, and a certified
angle (last Newton step < 3e-7 rad) is as good as the equilibrium it approximates; the measured slack of
every ingredient is far larger (at least 0.7 mrad in angle, 17 µm in length, over 1.6 million certified
chains of an adversarial review). Not covered: a tip force (only a tip weight), a gravity vector that is
not a unit vector (refused). ``tests/test_chain_bounds.py`` checks each
ingredient (|f'| ≤ ½, the arc-derivative bounds, the angle enclosure) and the bound itself against the
errors of every completion of random prefixes.
"""

from __future__ import annotations

from functools import partial

import jax
import jax.numpy as jnp
import numpy as np
from jax import Array

from softbot.analyses.chain_batch import DESIGN_SOLVER, BatchSolver, unloaded_angles
from softbot.analyses.equilibrium import batched, threaded
from softbot.components import dea_block as blk
from softbot.models import chain as ch
from softbot.models.kinematics import chain_points, end_axis
from softbot.pytree import pytree_dataclass

GRID_POINTS = 2001  # samples of U_int' over the reachable range (about 2 mrad apart for ±2 rad)
SWEEPS = 4  # box contractions (items 1–3 of the module docstring) per prefix


@pytree_dataclass
class AngleGrid:
    """U_int'(θ) of each design (n, G) on its reachable range at one voltage, for the angle enclosure."""

    theta: Array  # (n, G) rad, increasing
    du: Array  # (n, G) N·m: −inf below and +inf above the finite run (so searchsorted works on it)
    lo: Array  # (n,) rad: no certified equilibrium has θ below this
    hi: Array  # (n,) rad
    increasing: Array  # (n,) bool: the samples increase (else the enclosure is the whole range)


def angle_grid(table: blk.BlockParams, voltage: float | Array, solver: BatchSolver = DESIGN_SOLVER,
               points: int = GRID_POINTS) -> AngleGrid:
    """Samples of each design's U_int' over the range the batched solver can reach at ``voltage``."""
    v = jnp.asarray(voltage, dtype=float)
    th0 = unloaded_angles(table, v)
    return _angle_grid(table, th0, v, solver.iters * solver.max_step + solver.xtol, points)


@partial(jax.jit, static_argnames=("points",))
def _angle_grid(table: blk.BlockParams, th0: Array, v: Array, span: float, points: int) -> AngleGrid:
    theta = th0[:, None] + jnp.linspace(-span, span, points)[None, :]
    du = jax.vmap(lambda t, p: jax.vmap(lambda x: jax.grad(blk.internal_energy)(x, v, p))(t))(theta, table)
    fin = jnp.isfinite(du)
    k = jnp.arange(points)
    first = jnp.min(jnp.where(fin, k, points), axis=1)
    last = jnp.max(jnp.where(fin, k, -1), axis=1)
    contiguous = jnp.sum(fin, axis=1) == last - first + 1
    inside = fin & (k[None, :] >= first[:, None]) & (k[None, :] <= last[:, None])
    rising = jnp.all(jnp.where(inside[:, 1:] & inside[:, :-1], jnp.diff(du, axis=1) > 0, True), axis=1)
    masked = jnp.where(k[None, :] < first[:, None], -jnp.inf, jnp.where(k[None, :] > last[:, None], jnp.inf, du))
    # the finite run's edges lie within one sample outside its first and last finite samples
    lo = jnp.take_along_axis(theta, jnp.maximum(first - 1, 0)[:, None], axis=1)[:, 0]
    hi = jnp.take_along_axis(theta, jnp.minimum(last + 1, points - 1)[:, None], axis=1)[:, 0]
    return AngleGrid(theta=theta, du=masked, lo=lo, hi=hi, increasing=contiguous & rising & (last >= first))


def enclose(grid: AngleGrid, design: Array, qbar: Array) -> tuple[Array, Array]:
    """[lo, hi] holding every θ of each ``design`` (k,) with |U_int'(θ)| ≤ ``qbar`` (k,) on its reachable range."""

    def one(d: Array, q: Array) -> tuple[Array, Array]:
        du, th = grid.du[d], grid.theta[d]
        g = du.shape[-1]
        c_hi = jnp.searchsorted(du, q, side="right")  # samples ≤ q: the next one is above q
        c_lo = jnp.searchsorted(du, -q, side="left")  # samples < −q: the one before the first ≥ −q is below
        hi = jnp.minimum(th[jnp.minimum(c_hi, g - 1)], grid.hi[d])
        lo = jnp.maximum(th[jnp.maximum(c_lo - 1, 0)], grid.lo[d])
        ok = grid.increasing[d]
        return jnp.where(ok, lo, grid.lo[d]), jnp.where(ok, hi, grid.hi[d])

    return jax.vmap(one)(design, qbar)


def _length(theta: Array, p: blk.BlockParams) -> Array:
    return jnp.abs(ch.centreline_length(theta, p))


def _longest(lo: Array, hi: Array, p: blk.BlockParams) -> Array:
    """max |D(θ)| over [lo, hi] (D is linear in θ)."""
    return jnp.maximum(_length(lo, p), _length(hi, p))


@pytree_dataclass
class RestBound:
    """The blocks still to come, for any choice of them: heaviest weight (N), longest centreline (m)."""

    weight: Array
    length: Array
    bend: Array  # rad: the largest |θ| any of them can take


@partial(jax.jit, static_argnames=("n_rest", "sweeps"))  # eager, each call dispatched its ops one by one
def rest_bounds(table: blk.BlockParams, grid: AngleGrid, n_rest: int, load: float | Array,
                sweeps: int = SWEEPS) -> RestBound:
    """Bounds on any n_rest blocks drawn from ``table`` at the tip of a chain with tip weight ``load``."""
    w = table.block_mass * blk.G
    w_max = jnp.max(w)
    lo, hi = grid.lo, grid.hi
    length = jnp.max(_longest(lo, hi, table))
    if n_rest == 0:
        return RestBound(weight=w_max, length=jnp.asarray(0.0), bend=jnp.asarray(0.0))
    idx = jnp.arange(w.shape[0])
    for _ in range(sweeps):
        own = table.h + _longest(lo, hi, table) / 2
        # the first of the n_rest carries the most: n_rest − 1 blocks and the tip load beyond it
        levers = (n_rest - 1) ** 2 / 2  # Σ_{j<n−1} (j + ½), in lengths
        qbar = (w * (table.h / 2 + _longest(lo, hi, table) / 4) + (n_rest - 1) * w_max * own
                + w_max * length * levers + jnp.abs(jnp.asarray(load)) * (own + (n_rest - 1) * length))
        lo2, hi2 = enclose(grid, idx, qbar)
        lo, hi = jnp.maximum(lo, lo2), jnp.minimum(hi, hi2)
        length = jnp.max(_longest(lo, hi, table))
    bend = jnp.max(jnp.maximum(jnp.abs(lo), jnp.abs(hi)))
    # a block whose centreline could shorten through zero would point its chord backwards: no cone then
    shortest = jnp.min(jnp.minimum(ch.centreline_length(lo, table), ch.centreline_length(hi, table)))
    return RestBound(weight=w_max, length=length, bend=jnp.where(shortest > 0, bend, jnp.pi))


def prefix_box(idx: Array, phi: Array, table: blk.BlockParams, grid: AngleGrid, load: Array, rest: RestBound,
               n_rest: int, gravity_dir: Array, sweeps: int = SWEEPS) -> tuple[Array, Array, Array]:
    """(θ lo, θ hi) of the prefix's blocks (k,) and the bound on its end's deviation from the centre
    configuration's, for any completion by ``n_rest`` blocks bounded by ``rest`` (module docstring)."""
    p = jax.tree_util.tree_map(lambda a: a[idx], table)
    k = idx.shape[0]
    up = -gravity_dir
    w = p.block_mass * blk.G
    lo, hi = grid.lo[idx], grid.hi[idx]
    after = jnp.arange(k)[None, :] > jnp.arange(k)[:, None]  # [i, j]: block j is beyond block i
    half_rest = n_rest * n_rest / 2  # Σ_{l<n} (l + ½): the levers of the blocks to come, in lengths

    def sweep(_: int, box: tuple[Array, Array]) -> tuple[Array, Array]:
        lo, hi = box
        c, dlt = 0.5 * (lo + hi), 0.5 * (hi - lo)
        longest = _longest(lo, hi, p)
        tips, mids, _frames = chain_points(c, phi, ch.centreline_length(c, p), jnp.eye(3))
        end = jnp.cumsum(longest)  # path length from the base to each block's end
        start = end - longest
        own = p.h + longest / 2  # |a'| to a block's end
        # L[i, j] for a point on block j at fraction s: own_i + path(e_i, block j's base) + s |D_j| (i < j)
        path = start[None, :] - end[:, None]  # path(e_i, base of block j)
        lip_tip = jnp.where(after, own[:, None] + path + longest[None, :], 0.0) + jnp.diag(own)
        lip_mid = jnp.where(after, own[:, None] + path + longest[None, :] / 2, 0.0) + jnp.diag(p.h / 2 + longest / 4)
        dev_tip = dlt @ lip_tip  # (k,)
        dev_mid = dlt @ lip_mid

        def across(r: Array) -> Array:
            return jnp.linalg.norm(r - (r @ up)[..., None] * up, axis=-1)

        lever_mid = jnp.minimum(path + longest[None, :] / 2,
                                across(mids[None, :, :] - tips[:, None, :]) + dev_mid[None, :] + dev_tip[:, None])
        lever_end = jnp.minimum(end[-1] - end, across(tips[-1][None, :] - tips) + dev_tip[-1] + dev_tip)
        q = w * (p.h / 2 + longest / 4)
        q = q + jnp.sum(jnp.where(after, w[None, :] * (own[:, None] + lever_mid), 0.0), axis=1)
        q = q + rest.weight * (n_rest * (own + lever_end) + rest.length * half_rest)
        q = q + jnp.abs(load) * (own + lever_end + n_rest * rest.length)  # (a signed load: its size)
        lo2, hi2 = enclose(grid, idx, q)
        return jnp.maximum(lo, lo2), jnp.minimum(hi, hi2)

    # a loop, not unrolled: the compile stays small whatever ``sweeps`` is
    lo, hi = jax.lax.fori_loop(0, sweeps, sweep, (lo, hi))
    dlt = 0.5 * (hi - lo)
    longest = _longest(lo, hi, p)
    end = jnp.cumsum(longest)
    own = p.h + longest / 2
    lip_end = own + (end[-1] - end)
    return lo, hi, dlt @ lip_end


def prefix_lower_bounds(table: blk.BlockParams, grid: AngleGrid, index: Array, phi: Array, load: float | Array,
                        targets: Array, n_rest: int, gravity_dir: tuple[float, float, float] = (0.0, 0.0, -1.0),
                        sweeps: int = SWEEPS, batch_size: int = 1024) -> Array:
    """(P, T) lower bounds (m) on |tip − target| of every completion of each prefix (``index``, ``phi``
    (P, k)) by ``n_rest`` blocks from ``table`` whose batched solve certifies an equilibrium, with tip
    weight ``load`` (N, either sign), at the voltage ``grid`` was sampled at (with the same solver),
    ``gravity_dir`` a unit vector and no tip force (a force is not covered). ``targets`` (T, 3) m."""
    g = np.asarray(gravity_dir, dtype=float)
    if abs(float(np.linalg.norm(g)) - 1.0) > 1e-12:
        # the solver weighs with |gravity_dir| g; the bound's levers across gravity need its direction
        raise ValueError(f"gravity_dir must be a unit vector, got {tuple(g)}")
    rest = rest_bounds(table, grid, n_rest, load, sweeps)
    n = len(index)
    if n == 0:
        return jnp.zeros((0, len(targets)))
    args = (jnp.asarray(load, dtype=float), jnp.asarray(targets, dtype=float), rest,
            jnp.asarray(gravity_dir, dtype=float), n_rest, sweeps, batch_size)
    # callers' sizes vary level to level (pad: a few compiles, not one per size); large ones on every core
    return threaded(lambda idx, ph: _bounds(table, grid, idx, ph, *args),
                    (jnp.asarray(index), jnp.asarray(phi, dtype=float)), batch_size, pad=True)


def cone_distance(q: Array, axis: Array, half_angle: Array, reach: Array) -> Array:
    """Distance from the points ``q`` (T, 3) to {r v : 0 ≤ r ≤ reach, angle(v, axis) ≤ half_angle}, the
    apex at the origin; a half-angle of π/2 or more is taken as the whole ball (the cone is then not
    convex, and a sum of chords in it could leave it)."""
    dist = jnp.linalg.norm(q, axis=-1)
    cos_g = jnp.clip((q @ axis) / jnp.where(dist > 0, dist, 1.0), -1.0, 1.0)
    off = jnp.arccos(cos_g) - half_angle  # angle of q outside the cone
    ball = jnp.maximum(0.0, dist - reach)
    along = dist * jnp.cos(off)  # foot of q on the cone's nearest ray
    to_ray = jnp.where(along <= reach, dist * jnp.sin(off),
                       jnp.sqrt(jnp.maximum(0.0, dist**2 + reach**2 - 2 * dist * reach * jnp.cos(off))))
    outside = jnp.where(off >= jnp.pi / 2, dist, to_ray)
    return jnp.where((half_angle >= jnp.pi / 2) | (off <= 0), ball, outside)


@partial(jax.jit, static_argnames=("n_rest", "sweeps", "batch_size"))
def _bounds(table: blk.BlockParams, grid: AngleGrid, index: Array, phi: Array, load: Array, targets: Array,
            rest: RestBound, gdir: Array, n_rest: int, sweeps: int, batch_size: int) -> Array:
    def one(idx: Array, ph: Array) -> Array:
        lo, hi, dev = prefix_box(idx, ph, table, grid, load, rest, n_rest, gdir, sweeps)
        p = jax.tree_util.tree_map(lambda a: a[idx], table)
        c = 0.5 * (lo + hi)
        tips, _, R = chain_points(c, ph, ch.centreline_length(c, p), jnp.eye(3))
        axis = end_axis(R[-1], ph[-1], c[-1])  # the next block's base axis
        # the blocks to come: chords of length ≤ rest.length, the l-th within (l − ½) bend of that axis,
        # which is itself within Σ|θ − θ_c| of the centre's (rotations compose: their angles add)
        half = (n_rest - 0.5) * rest.bend + jnp.sum(0.5 * (hi - lo)) if n_rest else jnp.asarray(0.0)
        d = cone_distance(targets - tips[-1], axis, half, n_rest * rest.length)
        return jnp.maximum(0.0, d - dev)

    return batched(one, index, phi, batch_size=batch_size)


__all__ = ["AngleGrid", "RestBound", "angle_grid", "cone_distance", "enclose", "prefix_box", "prefix_lower_bounds",
           "rest_bounds"]
