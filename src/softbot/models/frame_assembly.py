"""The frame's assembly, as ``FrameBuilder.build`` does it: element matrices batched in fixed sizes into
COO triplets (``_Assembly``), the deformation matrix B with its stiffness D, the constraints u = T q
(supports, rigid members, imposed symmetry) and the mirror map of the nodes.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.sparse as sp
from scipy.spatial import cKDTree

from softbot.components import beam as beam_el
from softbot.errors import InputError
from softbot.models.frame_parts import StiffnessFactors


@dataclass
class _Assembly:
    """The COO triplets of K, M and K_loss, and those of the deformation matrix B with its stiffness D
    (3×3 blocks per beam element, then k per spring), as the build gathers them."""

    rows: list[np.ndarray] = field(default_factory=list)
    cols: list[np.ndarray] = field(default_factory=list)
    kv: list[np.ndarray] = field(default_factory=list)
    mv: list[np.ndarray] = field(default_factory=list)
    lv: list[np.ndarray] = field(default_factory=list)
    b_rows: list[np.ndarray] = field(default_factory=list)
    b_cols: list[np.ndarray] = field(default_factory=list)
    b_vals: list[np.ndarray] = field(default_factory=list)
    d_blocks: list[np.ndarray] = field(default_factory=list)  # (k, 3, 3) beam blocks
    d_inv_blocks: list[np.ndarray] = field(default_factory=list)
    d_springs: list[float] = field(default_factory=list)

    def add(self, r: Iterable[int], cc: Iterable[int], k: Iterable[float], m: Iterable[float]) -> None:
        rr, cc2 = np.asarray(list(r), dtype=int), np.asarray(list(cc), dtype=int)
        self.rows.append(rr)
        self.cols.append(cc2)
        self.kv.append(np.asarray(list(k), dtype=float))
        self.mv.append(np.asarray(list(m), dtype=float))
        self.lv.append(np.zeros(len(rr)))

    @property
    def n_beam_rows(self) -> int:
        return 3 * sum(len(b) for b in self.d_blocks)

    def add_spring_deformation(self, idx: list[int], gvec: np.ndarray, k: float) -> None:
        """A spring's stretch gvec·u is one more row of B (after every beam's three), with stiffness k."""
        self.b_rows.append(np.full(len(idx), self.n_beam_rows + len(self.d_springs)))
        self.b_cols.append(np.asarray(idx, dtype=int))
        self.b_vals.append(gvec)
        self.d_springs.append(k)

    def matrices(self, n_dof: int) -> tuple[sp.csr_matrix, sp.csr_matrix, sp.csr_matrix]:
        """K, M and K_loss over all DOFs (CSR; duplicate triplets summed)."""
        r_all = np.concatenate(self.rows) if self.rows else np.zeros(0, dtype=int)
        c_all = np.concatenate(self.cols) if self.cols else np.zeros(0, dtype=int)
        return tuple(  # type: ignore[return-value]
            sp.csr_matrix((np.concatenate(v) if v else [], (r_all, c_all)), shape=(n_dof, n_dof))
            for v in (self.kv, self.mv, self.lv)
        )

    def stiffness_factors(self, T: sp.csr_matrix, n_dof: int, Krs: sp.csc_matrix) -> StiffnessFactors:
        """K = Bᵀ D B on the independent DOFs (B over all DOFs times T)."""
        n_b = self.n_beam_rows + len(self.d_springs)
        Bfull = sp.csr_matrix(
            (
                np.concatenate(self.b_vals) if self.b_vals else np.zeros(0),
                (
                    np.concatenate(self.b_rows) if self.b_rows else np.zeros(0, dtype=int),
                    np.concatenate(self.b_cols) if self.b_cols else np.zeros(0, dtype=int),
                ),
            ),
            shape=(n_b, n_dof),
        )
        k_springs = np.asarray(self.d_springs, dtype=float)
        return StiffnessFactors(
            B=sp.csr_matrix(Bfull @ T),
            D=_block_diagonal(np.concatenate(self.d_blocks) if self.d_blocks else np.zeros((0, 3, 3)), k_springs),
            D_inv=_block_diagonal(
                np.concatenate(self.d_inv_blocks) if self.d_inv_blocks else np.zeros((0, 3, 3)), 1.0 / k_springs
            ),
            of=Krs,
        )


def _depth(el: dict[str, Any], rigid_mask: np.ndarray) -> np.ndarray:
    """Each beam's depth as the rectangle of its A and I, sqrt(12 I / A) = sqrt(12 EI / EA); 0 if rigid."""
    return np.where(rigid_mask, 0.0, np.sqrt(12.0 * el["EI"] / np.where(el["EA"] > 0, el["EA"], 1.0)))


def _add_elements(
    asm: _Assembly, XY: np.ndarray, E: np.ndarray, el: dict[str, Any]
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The beam and rigid elements' global K, M, K_loss and the beams' natural deformations (rows of B)
    with their stiffness blocks; returns each element's (length, EA, rotation)."""
    rigid_mask = el["rigid"]
    if not len(E):
        return np.zeros(0), np.zeros(0), np.zeros((0, 6, 6))
    d = XY[E[:, 1]] - XY[E[:, 0]]
    Ls = np.linalg.norm(d, axis=1)
    c, s = d[:, 0] / Ls, d[:, 1] / Ls
    EA, EI, rhoA, rhoI, eta = el["EA"], el["EI"], el["rhoA"], el["rhoI"], el["eta"]
    phi = np.where(el["timoshenko"], beam_el.shear_phi(el["EI_over_kGA"], np.where(Ls > 0, Ls, 1.0)), 0.0)
    # identical elements (a uniform mesh) are computed and rotated once
    key = np.column_stack([Ls, EA, EI, phi, rhoA, rhoI, c, s, rigid_mask.astype(float)])
    uniq, inverse = beam_el.unique_rows(key)
    Lu, cu, su = uniq[:, 0], uniq[:, 6], uniq[:, 7]
    Kl, Ml = beam_el.element_matrices(Lu, uniq[:, 1], uniq[:, 2], uniq[:, 3], uniq[:, 4], uniq[:, 5])
    Ru = beam_el.rotation(cu, su)
    Kgu = np.einsum("eji,ejk,ekl->eil", Ru, Kl, Ru)
    Mgu = np.einsum("eji,ejk,ekl->eil", Ru, Ml, Ru)
    Kgu[uniq[:, 8] > 0] = 0.0  # rigid: only its mass matters; its stiffness is dropped
    # natural deformations in global DOFs (B_local R) and their stiffness, for the beams
    Bgu = beam_el.deformation_matrices(Lu) @ Ru
    Du = beam_el.deformation_stiffness(Kl)
    Du_inv = np.linalg.inv(Du) if len(Du) else Du
    Kg, Mg = Kgu[inverse], Mgu[inverse]
    dofs = (3 * E[:, :, None] + np.arange(3)[None, None, :]).reshape(-1, 6)
    asm.rows.append(np.repeat(dofs, 6, axis=1).ravel())
    asm.cols.append(np.tile(dofs, (1, 6)).ravel())
    asm.kv.append(Kg.ravel())
    asm.mv.append(Mg.ravel())
    asm.lv.append((Kg * eta[:, None, None]).ravel())
    beams = np.where(~rigid_mask)[0]
    if beams.size:
        brow = 3 * np.arange(beams.size)[:, None] + np.arange(3)[None, :]  # (k, 3)
        asm.b_rows.append(np.repeat(brow, 6, axis=1).ravel())
        asm.b_cols.append(np.tile(dofs[beams], (1, 3)).ravel())
        asm.b_vals.append(Bgu[inverse[beams]].ravel())
        asm.d_blocks.append(Du[inverse[beams]])
        asm.d_inv_blocks.append(Du_inv[inverse[beams]])
    return Ls, np.where(rigid_mask, 0.0, EA), Ru[inverse]


def _block_diagonal(blocks: np.ndarray, scalars: np.ndarray) -> sp.csr_matrix:
    """A sparse block-diagonal matrix of (k, 3, 3) blocks followed by 1×1 scalars."""
    k = len(blocks)
    base = 3 * np.arange(k)[:, None, None]
    r = np.broadcast_to(base + np.arange(3)[None, :, None], (k, 3, 3)).ravel()
    c = np.broadcast_to(base + np.arange(3)[None, None, :], (k, 3, 3)).ravel()
    diag = 3 * k + np.arange(len(scalars))
    n = 3 * k + len(scalars)
    return sp.csr_matrix(
        (np.concatenate([blocks.ravel(), scalars]), (np.concatenate([r, diag]), np.concatenate([c, diag]))),
        shape=(n, n),
    )


def _constraints(
    XY: np.ndarray, names: list[str], rigid_pairs: np.ndarray, fixed: np.ndarray, supported: np.ndarray
) -> sp.csr_matrix:
    """T (n_dof, n_free) with u = T q: fixed DOFs dropped, every node of a rigid group moving with its
    master (a supported node stays the master, so its support applies directly)."""
    n_nodes = len(XY)
    n_dof = 3 * n_nodes
    # rigid members: union-find to a root (master) node, over the nodes of rigid members only
    parent: dict[int, int] = {}

    def root(i: int) -> int:
        parent.setdefault(i, i)
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    node_supported: np.ndarray = np.asarray(supported.reshape(-1, 3).any(axis=1))
    for i, j in rigid_pairs.tolist():
        ri_, rj = root(i), root(j)
        if ri_ != rj:
            if node_supported[rj] and not node_supported[ri_]:
                ri_, rj = rj, ri_
            parent[rj] = ri_
    master = np.arange(n_nodes)
    for i in list(parent):
        master[i] = root(i)
    is_master = master == np.arange(n_nodes)
    slaves = np.where(~is_master)[0]
    bad = slaves[supported.reshape(-1, 3)[slaves].any(axis=1)]
    if bad.size:
        i = int(bad[0])
        raise InputError(
            f"supports.{names[i]}", f"node moves rigidly with {names[int(master[i])]!r}; support that node instead"
        )
    free = np.repeat(is_master, 3) & ~fixed
    col = int(free.sum())
    if col == 0:
        raise InputError("supports", "every DOF is fixed; nothing can move")
    col_of = np.full(n_dof, -1)
    col_of[free] = np.arange(col)
    free_idx = np.where(free)[0]
    tr, tc, tv = [free_idx], [col_of[free_idx]], [np.ones(col)]
    if slaves.size:
        r = master[slaves]
        dx, dy = (XY[slaves] - XY[r]).T
        # small rotation θ of the rigid body about its master node r
        for comp, mc, coeff in (
            (0, 0, np.ones(slaves.size)),
            (0, 2, -dy),
            (1, 1, np.ones(slaves.size)),
            (1, 2, dx),
            (2, 2, np.ones(slaves.size)),
        ):
            gm = 3 * r + mc
            keep = (col_of[gm] >= 0) & (coeff != 0.0)
            tr.append(3 * slaves[keep] + comp)
            tc.append(col_of[gm[keep]])
            tv.append(coeff[keep])
    return sp.csr_matrix((np.concatenate(tv), (np.concatenate(tr), np.concatenate(tc))), shape=(n_dof, col))


def _mirror_map(XY: np.ndarray, x0: float, scale: float, names: list[str]) -> tuple[np.ndarray, np.ndarray]:
    """DOF permutation and signs of the reflection x -> 2 x0 − x (u -> −u, v -> v, θ -> −θ)."""
    target = np.column_stack([2 * x0 - XY[:, 0], XY[:, 1]])
    if len(XY) <= 2048:
        dist = np.linalg.norm(XY[None, :, :] - target[:, None, :], axis=2)
        j = np.argmin(dist, axis=1)
        gap = dist[np.arange(len(XY)), j]
    else:  # a k-d tree: O(n log n) instead of the (n, n) table of distances
        gap, j = cKDTree(XY).query(target)
    bad = np.where(gap > 1e-7 * scale)[0]
    if len(bad):
        raise InputError("symmetry", f"node {names[bad[0]]!r} has no mirror image about x = {x0:.6g} m")
    perm = (3 * j[:, None] + np.arange(3)[None, :]).ravel()
    sign = np.tile([-1.0, 1.0, -1.0], len(XY))
    return perm, sign
