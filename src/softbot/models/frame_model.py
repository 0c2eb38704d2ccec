"""An assembled planar frame (``FrameModel``): nodes, members, K and M over all DOFs and reduced
(u = T q: supports, rigid members, symmetry); the dense reduced forms computed on each access, never stored.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.sparse as sp

from softbot.errors import InputError
from softbot.models.frame_parts import _COMP_INDEX, Dashpot, StiffnessFactors


class _LazyDense:
    """A dense reduced matrix (field of ``FrameModel``) computed from the sparse ones on each access
    and not stored, so a frozen model holds no cache and large models never hold an O(n²) array
    unless a small-model path asks for it (read it once into a local where it is used repeatedly).
    A value passed in (``dataclasses.replace(model, Kr=...)``) is the model's own and is returned."""

    def __init__(self, compute: Any) -> None:
        self._compute = compute
        self._slot = ""

    def __set_name__(self, owner: type, name: str) -> None:
        self._slot = "_given_" + name

    def __get__(self, obj: object | None, owner: type | None = None) -> Any:
        if obj is None:
            return None  # the dataclass default: computed on access
        given = obj.__dict__.get(self._slot)
        return self._compute(obj) if given is None else given

    def __set__(self, obj: object, value: Any) -> None:
        if value is None or isinstance(value, _LazyDense):  # the default: computed on each access
            obj.__dict__.pop(self._slot, None)
        else:
            obj.__dict__[self._slot] = value


def _dense_Kr(m: FrameModel) -> np.ndarray:
    return np.asarray(m.Krs.toarray())


def _dense_Mr(m: FrameModel) -> np.ndarray:
    return np.asarray(m.Mrs.toarray())


def _dense_Klr(m: FrameModel) -> np.ndarray:
    klr = np.asarray((m.T.T @ m.K_loss @ m.T).todense())
    return 0.5 * (klr + klr.T)


def _dense_Pr(m: FrameModel) -> tuple[np.ndarray, ...]:
    return tuple(np.asarray((m.T.T @ dp.pattern @ m.T).todense()) for dp in m.dashpots)


@dataclass(frozen=True)
class FrameModel:
    """An assembled frame. All arrays SI; matrices over all DOFs (3 per node) and reduced (T).

    ``Krs``/``Mrs`` are the sparse reduced matrices; ``Kr``, ``Mr``, ``Klr`` (Σ η_e K_e) and ``Pr``
    (dashpot patterns) are their dense forms, computed on each access (not stored), unless given."""

    node_names: tuple[str, ...]
    xy: np.ndarray  # (n_nodes, 2)
    named: Mapping[str, int]  # user-named nodes -> index
    elements: np.ndarray  # (n_el, 2) node indices (beam and rigid members, for drawing)
    element_rigid: np.ndarray  # (n_el,) bool
    element_member: tuple[str, ...]
    spring_nodes: tuple[tuple[int, int], ...]  # (i, j) with j = -1 for a grounded spring
    K: sp.csr_matrix
    M: sp.csr_matrix
    K_loss: sp.csr_matrix
    dashpots: tuple[Dashpot, ...]
    T: sp.csr_matrix  # (n_dof, n_free)
    mirror: tuple[np.ndarray, np.ndarray] | None  # (index map, sign) over DOFs, or None
    symmetry_imposed: str | None
    Krs: sp.csc_matrix = field(repr=False)
    Mrs: sp.csc_matrix = field(repr=False)
    element_length: np.ndarray = field(repr=False)  # (n_el,)
    element_EA: np.ndarray = field(repr=False)  # (n_el,), 0 for rigid members
    element_rotation: np.ndarray = field(repr=False)  # (n_el, 6, 6): q_local = R q_global
    # (n_el,) the depth of the rectangle with the section's A and I, sqrt(12 I / A); 0 for rigid members
    element_thickness: np.ndarray | None = field(default=None, repr=False)
    stiffness_factors: StiffnessFactors | None = field(default=None, repr=False)
    Kr: np.ndarray = field(default=_LazyDense(_dense_Kr), repr=False)  # type: ignore[assignment]
    Mr: np.ndarray = field(default=_LazyDense(_dense_Mr), repr=False)  # type: ignore[assignment]
    Klr: np.ndarray = field(default=_LazyDense(_dense_Klr), repr=False)  # type: ignore[assignment]
    Pr: tuple[np.ndarray, ...] = field(default=_LazyDense(_dense_Pr), repr=False)  # type: ignore[assignment]

    @property
    def n_dof(self) -> int:
        return 3 * len(self.node_names)

    @property
    def n_free(self) -> int:
        return int(self.T.shape[1])

    @property
    def dof_map(self) -> dict[str, tuple[int, int, int]]:
        """Global DOF indices (x, y, rotation) of every node, generated interior nodes included."""
        return {n: (3 * i, 3 * i + 1, 3 * i + 2) for i, n in enumerate(self.node_names)}

    def node_index(self, node: str) -> int:
        if node not in self.named:
            raise InputError("node", f"no node named {node!r}; nodes: {', '.join(self.named)}")
        return self.named[node]

    def dof(self, node: str, comp: str) -> int:
        if comp not in _COMP_INDEX:
            raise InputError("direction", f"{comp!r} is not a DOF; use x, y or rotation")
        return 3 * self.node_index(node) + _COMP_INDEX[comp]

    def load(self, forces: Mapping[tuple[str, str], float]) -> np.ndarray:
        """A force vector over all DOFs from {(node, "x"|"y"|"rotation"): value}."""
        f = np.zeros(self.n_dof)
        for (node, comp), value in forces.items():
            f[self.dof(node, comp)] += float(value)
        return f

    def value(self, u: np.ndarray, node: str, comp: str) -> np.ndarray:
        """Nodal value(s) of a full-DOF vector (or of the last axis of a stack of them)."""
        return np.asarray(u)[..., self.dof(node, comp)]

    def expand(self, q: np.ndarray) -> np.ndarray:
        """Independent DOFs -> all DOFs (last axis)."""
        return np.asarray(self.T @ np.asarray(q).T).T

    def reduce_load(self, f: np.ndarray) -> np.ndarray:
        return np.asarray(self.T.T @ f)

    @property
    def total_mass(self) -> float:
        """Translational mass (x direction) of everything in the model."""
        ex = np.zeros(self.n_dof)
        ex[0::3] = 1.0
        return float(ex @ (self.M @ ex))
