"""A frame's parts: a beam member's section (``Section``), a dashpot beside a spring (``Dashpot``), the
factored stiffness K = Bᵀ D B (``StiffnessFactors``), and the names of a node's degrees of freedom.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType

import jax.numpy as jnp
import numpy as np
import scipy.sparse as sp

from softbot.components import beam as beam_el
from softbot.laws.damping import DampingLaw

COMPONENTS = ("x", "y", "rotation")
_COMP_INDEX = MappingProxyType({"x": 0, "y": 1, "rotation": 2, "rz": 2, "theta": 2})


# ----------------------------------------------------------------------------------------------- parts
@dataclass(frozen=True)
class Section:
    """Cross-section and material of a beam member (SI). ``G`` defaults to E / (2(1+ν))."""

    E: float
    A: float
    I: float
    rho: float
    nu: float = 0.3
    loss_factor: float = 0.0
    kappa: float | None = None  # shear coefficient; None -> Cowper's rectangle value
    name: str = ""

    @classmethod
    def rectangle(
        cls,
        width: float,
        thickness: float,
        E: float,
        nu: float,
        rho: float,
        loss_factor: float = 0.0,
        name: str = "",
    ) -> Section:
        """A b×t rectangle bending about the axis along its width (I = b t³/12)."""
        return cls(
            E=E,
            A=width * thickness,
            I=width * thickness**3 / 12.0,
            rho=rho,
            nu=nu,
            loss_factor=loss_factor,
            name=name,
        )

    @property
    def G(self) -> float:
        return self.E / (2.0 * (1.0 + self.nu))

    @property
    def shear_coefficient(self) -> float:
        return float(self.kappa if self.kappa is not None else beam_el.rectangle_shear_coefficient(self.nu))


@dataclass(frozen=True)
class Dashpot:
    """A dashpot in parallel with a spring: damping force c(f)·(pattern @ u̇), c(f) = law.coefficient(f, k)."""

    pattern: sp.csr_matrix  # unit-stiffness pattern of the spring (all DOFs)
    k: float
    law: DampingLaw
    name: str = ""

    def coefficient(self, f_hz: np.ndarray) -> np.ndarray:
        return np.asarray(self.law.coefficient(jnp.asarray(f_hz, dtype=float), self.k))


@dataclass(frozen=True)
class StiffnessFactors:
    """K = Bᵀ D B on the independent DOFs: B (m, n_free) maps q to the natural deformations of the beam
    elements and the stretch of the springs, D (m, m) is their block-diagonal stiffness (3×3 per beam,
    k per spring). Solving with B and D instead of K keeps the round-off of a fine mesh at the size of
    the deformations (cond B ~ n², against cond K ~ n⁴); ``of`` is the matrix they reproduce, so a model
    whose ``Krs`` was replaced (e.g. prestressed) is not solved with stale factors."""

    B: sp.csr_matrix
    D: sp.csr_matrix
    D_inv: sp.csr_matrix
    of: sp.csc_matrix

    def valid_for(self, Krs: sp.spmatrix) -> bool:
        return self.of is Krs
