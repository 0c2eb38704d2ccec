"""Pre-stress: axial forces of a static state and the frame linearised about it (K + K_G).

``axial_forces(model, u)`` gives each element's axial force N = EA (u₂ − u₁)/L (tension > 0) from a
displacement vector over all DOFs; ``with_prestress(model, N)`` returns the same frame with the
consistent geometric stiffness of those forces added (softbot.components.beam.geometric_energy), so
``modes`` and ``frequency_response`` of the result are the pre-stressed ones. A compressive force
near an element chain's Euler load drives a mode's frequency to zero (buckling); beyond it
``modes`` reports a mechanism-like instability as an error rather than an imaginary frequency.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import scipy.sparse as sp

from softbot.components.beam import geometric_matrices
from softbot.models.frame import FrameModel


def axial_forces(model: FrameModel, u: np.ndarray) -> np.ndarray:
    """Element axial forces (N, tension positive) of the full-DOF displacement ``u``."""
    E = model.elements
    dofs = (3 * E[:, :, None] + np.arange(3)[None, None, :]).reshape(-1, 6)
    ql = np.einsum("eij,ej->ei", model.element_rotation, np.asarray(u)[dofs])
    return model.element_EA * (ql[:, 3] - ql[:, 0]) / model.element_length


def with_prestress(model: FrameModel, N: np.ndarray) -> FrameModel:
    """The frame linearised about a state with element axial forces ``N``: K -> K + K_G(N)."""
    N = np.asarray(N, dtype=float)
    if N.shape != (len(model.elements),):
        raise ValueError(f"need one axial force per element ({len(model.elements)}), got {N.shape}")
    R = model.element_rotation
    kg = np.einsum("eji,ejk,ekl->eil", R, geometric_matrices(model.element_length, N), R)
    E = model.elements
    dofs = (3 * E[:, :, None] + np.arange(3)[None, None, :]).reshape(-1, 6)
    KG = sp.csr_matrix(
        (kg.ravel(), (np.repeat(dofs, 6, axis=1).ravel(), np.tile(dofs, (1, 6)).ravel())),
        shape=(model.n_dof, model.n_dof),
    )
    KGr = sp.csc_matrix(model.T.T @ KG @ model.T)
    Krs = sp.csc_matrix(model.Krs + 0.5 * (KGr + KGr.T))
    return dataclasses.replace(model, K=sp.csr_matrix(model.K + KG), Krs=Krs, Kr=Krs.toarray())
