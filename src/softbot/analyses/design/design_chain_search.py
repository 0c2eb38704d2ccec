"""The discrete search of ``design_chain`` (softbot.analyses.design.design_chain): the candidate space, the batched
coupled evaluation of chains, the exhaustive search, the beam search with rigorous prefix bounds, and
branch and bound (``Certificate``).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from softbot.analyses.chain_batch import solve_design_chains, unloaded_angles
from softbot.analyses.chain_bounds import angle_grid, prefix_lower_bounds
from softbot.analyses.design.design_chain_results import Certificate
from softbot.analyses.design.design_inputs import TipTarget
from softbot.components import dea_block as blk
from softbot.models import chain as ch
from softbot.models.designs import design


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
