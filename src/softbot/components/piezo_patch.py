"""A piezoelectric patch bonded to a beam through an adhesive layer (shear lag) (crawler paper, Eqs. 1-3).

Driven by ``U = U0 sin(wt)`` across its thickness, the patch's free strain amplitude is
``Lambda = d31 U0 / h`` and its 1-D modulus is ``Y = 1/s11_E`` (the thin-patch reduction of the
material's full data set, ``softbot.components.piezo_material``; the paper's Eq. 2 is written with the
clamped constants c11_E, e31, which are not the 1-D ones). The
adhesive (shear modulus ``Gj``, thickness ``hj``) transmits it to the beam as a shear stress that is
concentrated near the patch ends. Patch equilibrium with its inertia (Eq. 1) over a rigid substrate,

    Y h u'' - (Gj / hj) u + rho h w^2 u = 0,     u'(+-l/2) = Lambda,

gives ``u = Lambda sinh(gamma x) / (gamma cosh(gamma l/2))`` with ``gamma^2 = (Gj - rho h hj w^2) /
(Y h hj)``. The resultant of the shear stress over one half of the patch and its centroid are

    Q  = Gj Lambda b / (gamma^2 hj) * (1 - sech(gamma l/2))
    l0 = (a - tanh a) / (gamma (1 - sech a)),      a = gamma l / 2.

Deviation from the paper (documented in docs/piezo_crawler.md): the paper prints Eq. 3 with
``sec``/``cos`` and ``gamma^2 = (rho h hj w^2 + Gj)/(c11_E h hj)``, and ``l0`` with ``gamma cos`` where
``(gamma l/2) cos`` is needed for the units to agree. Its trigonometric form is the analytic
continuation of the hyperbolic one to ``gamma^2 < 0``, which happens only when patch inertia beats
the bond (``rho h hj w^2 > Gj``, i.e. MHz for any real glue); with the printed sign, ``gamma l/2`` is
~40 rad at 240 Hz and ``sec`` oscillates without meaning. softbot uses the consistent form above and
continues it to ``gamma^2 < 0`` with ``sec``/``cos``, where the paper's expression then holds.

The beam sees the patch as a pair of opposite bending moments ``M`` at ``+-l0`` about the patch
centre. ``M = Q (z_p - z_na)``: the transmitted force acts at the patch mid-plane, offset from the
neutral axis of the bonded (composite) section. In the perfect-bond limit (``gamma -> inf``: ``Q ->
Y h b Lambda``, ``l0 -> l/2``) this is the exact Euler-Bernoulli unimorph (Timoshenko's bimetal
curvature), and for a thin patch on a thick beam it reduces to the paper's moment pair of arm
``hb/2`` (tests/test_piezo_patch.py checks both).
"""

from __future__ import annotations

from typing import Any

import jax.numpy as jnp

from softbot.components.piezo_material import patch_constants
from softbot.pytree import pytree_dataclass

Array = Any


@pytree_dataclass
class PiezoPatch:
    length: Array  # l [m]
    width: Array  # b [m]
    thickness: Array  # h [m]
    density: Array  # rho [kg/m^3]
    Y: Array  # 1-D modulus 1/s11_E [Pa]
    d31: Array  # [C/N] = [m/V]
    adhesive_shear_modulus: Array  # Gj [Pa]
    adhesive_thickness: Array  # hj [m]

    @property
    def mass(self) -> Array:
        return self.density * self.length * self.width * self.thickness


@pytree_dataclass
class BeamSection:
    """A rectangular beam section of one material."""

    E: Array
    width: Array
    thickness: Array

    @property
    def EI(self) -> Array:
        return self.E * self.width * self.thickness**3 / 12.0

    @property
    def EA(self) -> Array:
        return self.E * self.width * self.thickness


def piezo_constants(material: str) -> dict[str, float]:
    """density, Y (1/s11_E), d31, e31, eps33_S, coercive_field of a piezo material, in SI."""
    return patch_constants(material)


def free_strain(patch: PiezoPatch, voltage_amplitude: Array) -> Array:
    """Lambda = d31 U0 / h: the strain amplitude of an unbonded, unloaded patch."""
    return patch.d31 * voltage_amplitude / patch.thickness


def gamma_squared(patch: PiezoPatch, omega: Array) -> Array:
    """Shear-lag parameter gamma^2 [1/m^2] (consistent sign: the bond stiffens, patch inertia softens)."""
    h, hj = patch.thickness, patch.adhesive_thickness
    return (patch.adhesive_shear_modulus - patch.density * h * hj * omega**2) / (patch.Y * h * hj)


def _branches(g2: Array, half_length: Array) -> tuple[Array, Array]:
    """(1 - sech(a)) / g2 and the centroid of the half-patch shear stress, for either sign of g2."""
    pos = g2 > 0
    g = jnp.sqrt(jnp.where(pos, g2, 1.0))
    b = jnp.sqrt(jnp.where(pos, 1.0, -g2))
    a = g * half_length
    # hyperbolic (bond-dominated) branch, written with tanh/sech so that large a does not overflow
    sech = 1.0 / jnp.cosh(jnp.minimum(a, 700.0))
    f_h = (1.0 - sech) / jnp.where(pos, g2, 1.0)
    c_h = (a - jnp.tanh(a)) / (g * (1.0 - sech))
    # trigonometric branch (the paper's printed form)
    ab = b * half_length
    f_t = (1.0 / jnp.cos(ab) - 1.0) / jnp.where(pos, 1.0, -g2)
    c_t = (jnp.sin(ab) - ab * jnp.cos(ab)) / (b * (1.0 - jnp.cos(ab)))
    return jnp.where(pos, f_h, f_t), jnp.where(pos, c_h, c_t)


def shear_lag(patch: PiezoPatch, voltage_amplitude: Array, omega: Array) -> tuple[Array, Array]:
    """(Q, l0): amplitude of the force the bond transmits over half the patch [N] and its position [m]."""
    lam = jnp.abs(free_strain(patch, voltage_amplitude))
    f, l0 = _branches(gamma_squared(patch, omega), 0.5 * patch.length)
    Q = patch.adhesive_shear_modulus * lam * patch.width / patch.adhesive_thickness * f
    return Q, l0


def composite_section(patch: PiezoPatch, beam: BeamSection) -> tuple[Array, Array]:
    """(EI about the composite neutral axis, lever arm z_p - z_na) of the patch-covered beam section.

    Heights are measured from the beam's mid-plane; the adhesive adds offset but no stiffness.
    """
    Ab, Ap = beam.width * beam.thickness, patch.width * patch.thickness
    Eb, Ep = beam.E, patch.Y
    zp = 0.5 * beam.thickness + patch.adhesive_thickness + 0.5 * patch.thickness
    zna = Ep * Ap * zp / (Eb * Ab + Ep * Ap)
    EI = (
        Eb * (beam.width * beam.thickness**3 / 12.0 + Ab * zna**2)
        + Ep * (patch.width * patch.thickness**3 / 12.0 + Ap * (zp - zna) ** 2)
    )
    return EI, zp - zna


def equivalent_moment(
    patch: PiezoPatch, beam: BeamSection, voltage_amplitude: Array, omega: Array
) -> tuple[Array, Array, Array]:
    """(M, l0, EI_c): moment-pair amplitude [N m] at +-l0 and the bending stiffness between them."""
    Q, l0 = shear_lag(patch, voltage_amplitude, omega)
    EI_c, arm = composite_section(patch, beam)
    return Q * arm, l0, EI_c
