"""Inverse design of a chain of blocks: which designs, direction angles and voltages put the tip where asked.

The search, in three steps, each exact for what it claims:

1. **Discrete search** over m blocks drawn from candidate look-up-table designs, each with a direction
   angle φ from its allowed set. Every chain is solved *coupled* (``analyses.chain_batch``: internal
   energies, block weights, tip load) at each target's voltage and load; a target without a voltage
   is evaluated at every voltage of the grid and the best one kept. Where the space is small enough
   (``max_chains``; m = 3 over all 84 designs is 592,704 chains) every chain is evaluated
   (``exhaustive``). Otherwise a **beam search** grows chains base to tip, keeping the ``beam`` most
   promising prefixes at each level, ranked by an estimate: the prefix's coupled equilibrium with the
   blocks still to come lumped as a weight at its end, and its distance to each target less their
   reach. The ranking is a heuristic; what the search *states* is rigorous: every pruned prefix gets a
   lower bound on the error of any completion of it (``analyses.chain_bounds``: the angles each block
   can take under any load its completion could hang on it, the deviation of the prefix's end those
   angles allow, and the cone the blocks to come can reach from it), and the smallest is reported with
   the gap (best search error found less that bound; 0: no chain of the space beats the answer). With
   ``prove`` a gap is then closed by **branch and bound**: from the root, every prefix whose bound is
   above the beam's best error is pruned, the rest expanded, and the chains left at the last level all
   solved; it stops (and says where, with the bound it has) when more than ``max_nodes`` prefixes
   survive a level. Bounds and gap are on the search error (the table designs, the φ sets, the voltage
   grid, chains whose batched solve certifies an equilibrium), before refinement.
2. **Continuous refinement** of free voltages (and, with ``custom``, every block's D, L, λ1 within the
   table's range, the calibrated envelope) by least squares, with the Jacobian through the equilibrium
   by implicit differentiation (θ̂ = θ* − H⁻¹ ∇U(θ*, x) with θ*, H held: exact at θ*, as in
   ``studies.calibrate``).
3. **Verification** of every candidate by the forward path-following solve (``analyses.bending.sweep_chain``
   from 0 V to each target's voltage, as ``softbot chain`` would compute it). The reported error is that
   of the verified solve; a candidate whose ramp is not stable and converged all the way is dropped, and
   the drop is reported.

Error of a chain: the root mean square over targets of |tip − p| (m), with a direction target adding
(``dir_scale`` × angle between the tip axis and the asked direction)², dir_scale in m per rad.
"""

from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import jax
import jax.numpy as jnp
import numpy as np

from softbot.analyses.bending import solve_chain, sweep_chain
from softbot.analyses.block_envelope import block_flags
from softbot.analyses.chain_batch import solve_design_chains, unloaded_angles
from softbot.analyses.chain_bounds import angle_grid, prefix_lower_bounds
from softbot.components import dea_block as blk
from softbot.models import chain as ch
from softbot.models.designs import DESIGN_D, DESIGN_L, DESIGN_LAMBDA1, design
from softbot.models.kinematics import end_axis
from softbot.results import Flag, dataset_attrs, header, json_ready
from softbot.robotfile.block_inputs import check_values
from softbot.studies.chain_outputs import path_to
from softbot.studies.design_inputs import MAX_VOLTAGE, TipTarget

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


# ------------------------------------------------------------------------------------ the pieces
def design_table(ids: list[int]) -> blk.BlockParams:
    """BlockParams of the candidate designs, stacked (leading axis = len(ids))."""
    vals = [dict(zip(("D", "L", "lambda1"), design(i), strict=True)) for i in ids]
    return jax.tree_util.tree_map(lambda *xs: jnp.stack(xs), *[blk.make_block(v) for v in vals])


def _angle(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    c = np.clip(np.sum(a * b, axis=-1) / np.linalg.norm(a, axis=-1), -1.0, 1.0)
    return np.arccos(c)


def _target_error2(tip: np.ndarray, axis: np.ndarray, t: TipTarget, dir_scale: float) -> np.ndarray:
    e2 = np.sum((tip - t.position) ** 2, axis=-1)
    if t.direction is not None:
        e2 = e2 + (dir_scale * _angle(axis, t.direction)) ** 2
    return e2


@dataclass(frozen=True)
class _Space:
    ids: list[int]
    phis: list[list[float]]  # allowed φ per block
    targets: list[TipTarget]
    grid: np.ndarray  # voltages for free-voltage targets
    dir_scale: float

    def voltages(self, t: TipTarget) -> np.ndarray:
        """The voltages a chain is solved at for target ``t``: its own, or the grid for a free one."""
        return self.grid if t.voltage is None else np.array([t.voltage])

    @property
    def per_chain(self) -> int:
        """Equilibria solved per chain: one per target and voltage tried."""
        return sum(len(self.voltages(t)) for t in self.targets)


def _evaluate(table: blk.BlockParams, sp: _Space, index: np.ndarray, phi: np.ndarray,
              batch_size: int, pad: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """(sum over targets of error², (N, T) chosen voltages) of chains; inf where no certified equilibrium."""
    total = np.zeros(len(index))
    volts = np.zeros((len(index), len(sp.targets)))
    for j, t in enumerate(sp.targets):
        grid = sp.voltages(t)
        best = np.full(len(index), np.inf)
        for v in grid:
            r = solve_design_chains(table, index, phi, float(v), t.load, batch_size=batch_size, pad=pad)
            e2 = _target_error2(np.asarray(r.tip), np.asarray(r.tip_axis), t, sp.dir_scale)
            e2 = np.where(np.asarray(r.ok), e2, np.inf)
            better = e2 < best
            best[better], volts[better, j] = e2[better], v
        total += best
    return total, volts


def _rows(sp: _Space, m: int) -> tuple[np.ndarray, np.ndarray]:
    """Every chain of the space: (N, m) indices into the candidate table and (N, m) φ."""
    choices = [[(i, p) for i in range(len(sp.ids)) for p in sp.phis[b]] for b in range(m)]
    combos = np.array(list(itertools.product(*[range(len(c)) for c in choices])), dtype=np.int64)
    index = np.stack([np.array([choices[b][k][0] for k in range(len(choices[b]))])[combos[:, b]]
                      for b in range(m)], axis=1)
    phi = np.stack([np.array([choices[b][k][1] for k in range(len(choices[b]))])[combos[:, b]]
                    for b in range(m)], axis=1)
    return index, phi


def _top(err2: np.ndarray, n: int) -> np.ndarray:
    n = min(n, int(np.sum(np.isfinite(err2))))
    if n == 0:
        return np.zeros(0, dtype=int)
    idx = np.argpartition(err2, n - 1)[:n]
    return idx[np.argsort(err2[idx], kind="stable")]


def _exhaustive(table: blk.BlockParams, sp: _Space, m: int, keep: int,
                batch_size: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, int]:
    index, phi = _rows(sp, m)
    err2, volts = _evaluate(table, sp, index, phi, batch_size)
    top = _top(err2, keep)
    return index[top], phi[top], volts[top], err2[top], len(index)


def _expand(prefixes_i: np.ndarray, prefixes_p: np.ndarray, sp: _Space, j: int) -> tuple[np.ndarray, np.ndarray]:
    """Every prefix followed by every candidate (design, φ) of block j."""
    cand = [(i, p) for i in range(len(sp.ids)) for p in sp.phis[j]]
    P = len(prefixes_i)
    ci = np.array([c[0] for c in cand])
    cp = np.array([c[1] for c in cand])
    idx = np.concatenate([np.repeat(prefixes_i, len(cand), 0), np.tile(ci, P)[:, None]], axis=1)
    ph = np.concatenate([np.repeat(prefixes_p, len(cand), 0), np.tile(cp, P)[:, None]], axis=1)
    return idx, ph


class _Bounds:
    """Rigorous lower bounds (``analyses.chain_bounds``) of the summed squared target errors of every
    completion of prefixes, the angle samples of each voltage computed once."""

    def __init__(self, table: blk.BlockParams, sp: _Space, m: int, batch_size: int):
        self.table, self.sp, self.m, self.batch_size = table, sp, m, batch_size
        self.grids: dict[float, Any] = {}

    def __call__(self, idx: np.ndarray, ph: np.ndarray) -> np.ndarray:
        lb2 = np.zeros(len(idx))
        n_rest = self.m - idx.shape[1]
        for t in self.sp.targets:
            best = np.full(len(idx), np.inf)
            for v in self.sp.voltages(t):
                if float(v) not in self.grids:
                    self.grids[float(v)] = angle_grid(self.table, float(v))
                lb = prefix_lower_bounds(self.table, self.grids[float(v)], idx, ph, t.load, t.position[None, :],
                                         n_rest, batch_size=self.batch_size)
                best = np.minimum(best, np.asarray(lb)[:, 0] ** 2)
            lb2 += best
        return lb2


def _beam(table: blk.BlockParams, sp: _Space, m: int, keep: int, beam: int, bounds: _Bounds,
          batch_size: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, int, float, int]:
    """Beam search over prefixes, ranked by a lumped-weight estimate; returns the kept chains, the
    chain equilibria solved, the smallest rigorous bound (RMS, m) of a pruned prefix and the number pruned."""
    volts_all = [sp.voltages(t) for t in sp.targets]
    # unloaded angles and centreline lengths of every candidate at every voltage any target uses
    vset = np.unique(np.concatenate(volts_all))
    th0 = {float(v): np.asarray(unloaded_angles(table, jnp.asarray(float(v)))) for v in vset}
    reach = max(float(np.max(np.asarray(ch.centreline_length(jnp.asarray(th0[float(v)]), table)))) for v in vset)
    reach = max(reach, float(np.max(np.asarray(table.L + 2 * table.L_rigid))))
    mass = float(np.max(np.asarray(table.block_mass)))
    chord = float(np.median(np.asarray(table.L + 2 * table.L_rigid)))
    prefixes_i = np.zeros((1, 0), dtype=np.int64)
    prefixes_p = np.zeros((1, 0))
    pruned = np.inf
    n_pruned = 0
    evaluated = 0
    for j in range(m):
        idx, ph = _expand(prefixes_i, prefixes_p, sp, j)
        if j == m - 1:
            err2, volts = _evaluate(table, sp, idx, ph, batch_size)
            evaluated += len(idx) * sp.per_chain
            top = _top(err2, keep)
            return idx[top], ph[top], volts[top], err2[top], evaluated, pruned, n_pruned
        # the ranking (not a bound): the prefix's equilibrium with the blocks to come lumped as a weight at
        # its end, its distance to each target less their reach; ties ordered by how well the distance left
        # matches the typical length of the blocks to come
        est2 = np.zeros(len(idx))
        rest = (m - j - 1) * reach
        lumped = (m - j - 1) * mass * blk.G
        typical = (m - j - 1) * chord
        hsum = np.zeros(len(idx))
        for t, vs in zip(sp.targets, volts_all, strict=True):
            best = np.full(len(idx), np.inf)
            h = np.full(len(idx), np.inf)
            for v in vs:
                r = solve_design_chains(table, idx, ph, float(v), t.load + lumped, batch_size=batch_size)
                evaluated += len(idx)
                dist = np.linalg.norm(np.asarray(r.tip) - t.position, axis=1)
                d = np.maximum(0.0, dist - rest) ** 2
                best = np.minimum(best, np.where(np.asarray(r.ok), d, np.inf))
                h = np.minimum(h, np.where(np.asarray(r.ok), (dist - typical) ** 2, np.inf))
            est2 += best
            hsum += h
        order = np.lexsort((hsum, est2))
        if len(order) > beam:
            lb2 = bounds(idx[order[beam:]], ph[order[beam:]])
            pruned = min(pruned, float(np.sqrt(np.min(lb2) / len(sp.targets))))
            n_pruned += len(order) - beam
            order = order[:beam]
        prefixes_i, prefixes_p = idx[order], ph[order]
    raise AssertionError("unreachable")


@dataclass(frozen=True)
class Certificate:
    """Branch and bound after the beam: every prefix whose rigorous bound exceeds the best error found is
    pruned, the rest expanded, and the chains left at the last level solved."""

    proven: bool  # every chain of the space is below the bound or was solved
    bound: float  # m, RMS: no chain of the space has a smaller search error
    nodes: int  # prefixes bounded
    solved: int  # chain equilibria solved at the last level
    stopped_at: int | None  # the level (blocks) at which more than max_nodes prefixes survived


def _certify(table: blk.BlockParams, sp: _Space, m: int, best2: float, keep: int, max_nodes: int, bounds: _Bounds,
             batch_size: int) -> tuple[Certificate, tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
    """Branch and bound with the incumbent ``best2`` (summed squared errors); returns the certificate and
    the best chains it solved (which may beat the beam's)."""
    T = len(sp.targets)
    prefixes_i = np.zeros((1, 0), dtype=np.int64)
    prefixes_p = np.zeros((1, 0))
    nodes = 0
    empty = (np.zeros((0, m), dtype=np.int64), np.zeros((0, m)), np.zeros((0, T)), np.zeros(0))
    for j in range(m):
        idx, ph = _expand(prefixes_i, prefixes_p, sp, j)
        if j == m - 1:
            err2, volts = _evaluate(table, sp, idx, ph, batch_size, pad=True)
            solved = len(idx) * sp.per_chain
            top = _top(err2, keep)
            low = min(best2, float(np.min(err2))) if len(err2) else best2
            return (Certificate(True, math.sqrt(low / T), nodes, solved, None),
                    (idx[top], ph[top], volts[top], err2[top]))
        lb2 = bounds(idx, ph)
        nodes += len(idx)
        alive = lb2 <= best2
        if int(np.sum(alive)) > max_nodes:
            low = min(best2, float(np.min(lb2[alive])))
            return Certificate(False, math.sqrt(low / T), nodes, 0, j + 1), empty
        prefixes_i, prefixes_p = idx[alive], ph[alive]
        if len(prefixes_i) == 0:
            return Certificate(True, math.sqrt(best2 / T), nodes, 0, None), empty
    raise AssertionError("unreachable")


# ------------------------------------------------------------------------ refinement, verification
def _chain_of(blocks: list[dict[str, float]], phi: np.ndarray) -> ch.Chain:
    return ch.make_chain([blk.make_block(b) for b in blocks], phi=phi)


def _tip_and_axis(theta: jax.Array, chain: ch.Chain) -> jax.Array:
    tips, _, R = ch.points(theta, chain)
    return jnp.concatenate([tips[-1], end_axis(R[-1], chain.phi[-1], theta[-1])])


_NAMES = ("D", "L", "lambda1")
_SCALE = np.array([CUSTOM_BOUNDS[k][1] for k in _NAMES])
_energy_grad = jax.grad(ch.energy)


def _unpack(x: jax.Array, volts: jax.Array, dl0: jax.Array, free_v: tuple[int, ...],
            custom: bool) -> tuple[jax.Array, jax.Array]:
    v = volts
    for q, j in enumerate(free_v):
        v = v.at[j].set(x[q] * MAX_VOLTAGE)
    dl = x[len(free_v):].reshape(dl0.shape) * jnp.asarray(_SCALE) if custom else dl0
    return v, dl


def _chain_at(dl: jax.Array, phi: jax.Array) -> ch.Chain:
    blocks = jax.vmap(lambda a: blk.make_block({"D": a[0], "L": a[1], "lambda1": a[2]}))(dl)
    return ch.Chain(blocks=blocks, phi=phi, gravity_dir=jnp.array([0.0, 0.0, -1.0]), base_rotation=jnp.eye(3))


def _residual(x: jax.Array, thetas: jax.Array, volts: jax.Array, dl0: jax.Array, phi: jax.Array,
              pos: jax.Array, dirs: jax.Array, loads: jax.Array, dir_scale: jax.Array,
              has_dir: tuple[bool, ...], free_v: tuple[int, ...], custom: bool) -> jax.Array:
    """Tip (and direction) residuals of every target, differentiable in x through the equilibrium."""
    v, dl = _unpack(x, volts, dl0, free_v, custom)
    chain = _chain_at(dl, phi)
    out = []
    for j in range(len(has_dir)):
        th = jax.lax.stop_gradient(thetas[j])
        args = (v[j], loads[j], jnp.zeros(3), chain)
        H = jax.lax.stop_gradient(jax.hessian(ch.energy)(th, *args))
        th_hat = th - jnp.linalg.solve(H, _energy_grad(th, *args))  # exact at θ*: the implicit derivative
        ta = _tip_and_axis(th_hat, chain)
        out.append(ta[:3] - pos[j])
        if has_dir[j]:
            out.append(dir_scale * (ta[3:] - dirs[j]))
    return jnp.concatenate(out)


_STATIC = ("has_dir", "free_v", "custom")
_residual_j = jax.jit(_residual, static_argnames=_STATIC)
_jacobian_j = jax.jit(jax.jacfwd(_residual), static_argnames=_STATIC)


def _refine(blocks: list[dict[str, float]], phi: np.ndarray, volts: np.ndarray, sp: _Space,
            custom: bool) -> tuple[list[dict[str, float]], np.ndarray]:
    """Least squares on the free voltages (and with ``custom`` the blocks' D, L, λ1), the Jacobian
    through the equilibrium by implicit differentiation. Returns the refined blocks and voltages."""
    from scipy.optimize import least_squares

    free_v = tuple(j for j, t in enumerate(sp.targets) if t.voltage is None)
    x0, lo, hi = [], [], []
    for j in free_v:
        x0.append(volts[j] / MAX_VOLTAGE)
        lo.append(0.0)
        hi.append(1.0)
    if custom:
        for b in blocks:
            for k in _NAMES:
                a, z = CUSTOM_BOUNDS[k]
                x0.append(b[k] / z)
                lo.append(a / z)
                hi.append(1.0)
    if not x0:
        return blocks, volts
    x0a = np.clip(np.array(x0), lo, hi)
    dl0 = jnp.array([[b[k] for k in _NAMES] for b in blocks])
    vj, phj = jnp.asarray(volts, dtype=float), jnp.asarray(phi, dtype=float)
    T = len(sp.targets)
    pos = jnp.asarray(np.array([t.position for t in sp.targets]))
    dirs = jnp.asarray(np.array([t.direction if t.direction is not None else np.zeros(3) for t in sp.targets]))
    loads = jnp.asarray(np.array([t.load for t in sp.targets]))
    statics = {"has_dir": tuple(t.direction is not None for t in sp.targets), "free_v": free_v, "custom": custom}
    cache: dict[bytes, jax.Array] = {}

    def thetas(x: np.ndarray) -> jax.Array:
        key = np.asarray(x).tobytes()
        if key not in cache:
            v, dl = _unpack(jnp.asarray(x), vj, dl0, free_v, custom)
            chain = _chain_at(dl, phj)
            cache.clear()
            cache[key] = jnp.stack([solve_chain(chain, v[j], loads[j]).x for j in range(T)])
        return cache[key]

    def args(x: np.ndarray) -> tuple:
        return (jnp.asarray(x), thetas(x), vj, dl0, phj, pos, dirs, loads, jnp.asarray(sp.dir_scale))

    # residuals in mm: in metres the gradient of a µm-sized residual is below any sensible gtol
    sol = least_squares(lambda x: 1e3 * np.asarray(_residual_j(*args(x), **statics)), x0a,
                        jac=lambda x: 1e3 * np.asarray(_jacobian_j(*args(x), **statics)),
                        bounds=(lo, hi), method="trf", xtol=1e-12, ftol=1e-14, gtol=1e-14, max_nfev=40)
    v, dl = _unpack(jnp.asarray(sol.x), vj, dl0, free_v, custom)
    new_blocks = [dict(zip(_NAMES, (float(a) for a in np.asarray(dl[i])), strict=True)) for i in range(len(blocks))] \
        if custom else blocks
    return new_blocks, np.asarray(v)


def _verify(ids: tuple[int, ...], blocks: list[dict[str, float]], phi: np.ndarray, volts: np.ndarray,
            sp: _Space, search_error: float) -> tuple[ChainDesign | None, str]:
    """The forward path-following solve at each target; None (and why) if any ramp is not stable."""
    chain = _chain_of(blocks, phi)
    m = len(blocks)
    T = len(sp.targets)
    tips, axes, thetas, e2 = np.zeros((T, 3)), np.zeros((T, 3)), np.zeros((T, m)), np.zeros(T)
    flags: list[Flag] = []
    ta_fn = jax.jit(_tip_and_axis)
    for j, t in enumerate(sp.targets):
        r = sweep_chain(chain, path_to(np.array([volts[j]])), t.load)
        if not (bool(np.all(r.converged)) and bool(np.all(r.stable))):
            lost = "" if r.instability_voltage is None else f" (branch lost at {r.instability_voltage / 1e3:.4g} kV)"
            return None, f"target {j + 1}: the ramp to {volts[j] / 1e3:.4g} kV is not stable{lost}"
        thetas[j] = r.theta[-1]
        ta = np.asarray(ta_fn(jnp.asarray(r.theta[-1]), chain))
        tips[j], axes[j] = ta[:3], ta[3:]
        e2[j] = float(_target_error2(tips[j], axes[j], t, sp.dir_scale))
        flags.extend(block_flags(blocks, r.voltage, t.load, r.theta, r.field))
    seen: dict[str, Flag] = {}
    for f in flags:
        if f.name not in seen or abs(f.value) > abs(seen[f.name].value):
            seen[f.name] = f
    err = float(np.sqrt(np.mean(e2)))
    return ChainDesign(ids=ids, blocks=tuple(blocks), phi=phi, voltages=volts, tips=tips, axes=axes, theta=thetas,
                       errors=np.sqrt(e2), error=err, search_error=search_error, stable=True,
                       flags=tuple(seen.values())), ""


def _merge(a: tuple[np.ndarray, ...], b: tuple[np.ndarray, ...], keep: int) -> tuple[np.ndarray, ...]:
    """The best ``keep`` of two sets of (index, φ, voltages, err²), each chain once."""
    rows = [np.concatenate([x, y]) for x, y in zip(a, b, strict=True)]
    key = np.concatenate([rows[0], rows[1], rows[2]], axis=1)
    _, first = np.unique(key, axis=0, return_index=True)
    sel = first[_top(rows[3][first], keep)]
    return tuple(r[sel] for r in rows)


# ---------------------------------------------------------------------------------------- search
def design_chain(
    targets: list[TipTarget],
    m: int,
    ids: list[int],
    phis: list[list[float]],
    grid: np.ndarray,
    top_k: int = 5,
    custom: bool = False,
    dir_scale: float = 0.01,
    max_chains: int = EXHAUSTIVE_MAX,
    beam: int = 2000,
    batch_size: int = 1024,
    refine: bool = True,
    prove: bool = False,
    max_nodes: int = 200_000,
) -> ChainDesignResult:
    """The top-k chains of m blocks from ``ids`` (φ per block from ``phis``) for ``targets``; see the
    module docstring. ``grid``: voltages (V) tried for targets without one. ``prove``: after a beam
    search with a gap, branch and bound with the beam's best as incumbent, up to ``max_nodes`` live
    prefixes per level."""
    t0 = time.perf_counter()
    sp = _Space(ids=ids, phis=phis, targets=targets, grid=np.asarray(grid, dtype=float), dir_scale=dir_scale)
    table = design_table(ids)
    space = math.prod(len(ids) * len(p) for p in phis)
    per_chain = sp.per_chain
    keep = max(3 * top_k, top_k + 5)  # spares: some may be dropped at verification or refined apart
    bound: float | None
    n_pruned = 0
    certificate: Certificate | None = None
    if space * per_chain <= max_chains:
        index, phi, volts, err2, _ = _exhaustive(table, sp, m, keep, batch_size)
        evaluated, search, bound = space * per_chain, "exhaustive", None
    else:
        bounds = _Bounds(table, sp, m, batch_size)  # the beam's and the branch and bound's: angle samples once
        index, phi, volts, err2, evaluated, pb, n_pruned = _beam(table, sp, m, keep, beam, bounds, batch_size)
        search, bound = "beam", (None if not np.isfinite(pb) else pb)
        if prove and n_pruned and len(err2) and bound is not None and bound < math.sqrt(err2[0] / len(targets)):
            certificate, found = _certify(table, sp, m, float(err2[0]), keep, max_nodes, bounds, batch_size)
            evaluated += certificate.solved
            bound = certificate.bound
            index, phi, volts, err2 = _merge((index, phi, volts, err2), found, keep)
    designs: list[ChainDesign] = []
    dropped: list[str] = []
    T = len(targets)
    for row, ph, vv, e2 in zip(index, phi, volts, err2, strict=True):
        chosen = tuple(ids[i] for i in row)
        blocks = [dict(zip(("D", "L", "lambda1"), design(i), strict=True)) for i in chosen]
        search_error = float(np.sqrt(e2 / T))
        label = ",".join(map(str, chosen)) + " phi " + ",".join(f"{np.degrees(p):g}" for p in ph) + " deg"
        if refine:
            try:
                blocks2, vv2 = _refine(blocks, ph, vv, sp, custom)
            except (np.linalg.LinAlgError, ValueError) as exc:
                blocks2, vv2 = blocks, vv
                dropped.append(f"{label}: refinement failed ({exc}); kept the search's values")
        else:
            blocks2, vv2 = blocks, vv
        if custom:
            for k, b in enumerate(blocks2):
                check_values(b, where=f"custom block {k + 1}: ")
        d, why = _verify(chosen, blocks2, ph, np.asarray(vv2, dtype=float), sp, search_error)
        if d is None and (refine and (custom or any(t.voltage is None for t in targets))):
            d, why2 = _verify(chosen, blocks, ph, np.asarray(vv, dtype=float), sp, search_error)
            if d is not None:
                dropped.append(f"{label}: refined design not stable ({why}); the unrefined one kept")
        if d is None:
            dropped.append(f"{label}: {why}")
            continue
        designs.append(d)
    designs.sort(key=lambda d: d.error)
    designs = designs[:top_k]
    method = METHOD_EXHAUSTIVE if search == "exhaustive" else METHOD_BEAM
    flags: dict[str, Flag] = {}
    for d in designs:
        for f in d.flags:
            flags.setdefault(f.name, f)
    return ChainDesignResult(targets=tuple(targets), designs=tuple(designs), search=search, evaluated=evaluated,
                             space=space, bound=bound, pruned=n_pruned, certificate=certificate,
                             dropped=tuple(dropped),
                             seconds=time.perf_counter() - t0,
                             method=method, custom=custom, flags=tuple(flags.values()))


__all__ = ["ChainDesign", "ChainDesignResult", "design_chain", "design_table"]
