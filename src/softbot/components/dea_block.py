"""One DEA/NiTi building block (Atia et al. 2024, Eqs. 1–22): its internal energies.

The block is two NiTi rods (diameter ``D``, free length ``L``) between two rigid linking caps, with a
pre-stretched DE film wrapped around the caps. Bending the block by θ shortens the film at its centroid
(offset ``h_c`` from the rods), so λ1 = λpre1 − h_c θ / L0 (Eq. 12). The internal energy is

    U_int(θ, V) = U_strain − U_ele + U_NiTi                                   (Eqs. 17, 19, 22)

Gravity and tip loads depend on where the block sits in a chain and live in ``softbot.models``.

Parameter names are the same everywhere (Python, ``--set``, JSON). Values the paper does not state, and
why softbot chooses what it does (see also docs/building_blocks.md):

``t0 = 50 µm``  film thickness before stretching. ELASTOSIL Film 2030 is sold in 20–200 µm; with the
    film wrapping the whole cap circumference, 50 µm is the thickness for which the 84-design table
    spans the paper's stated range of "approximately 3° to 30°" initial angles (100 µm roughly doubles
    the film force and the stiffest designs would start near 8°; 20 µm halves it). It is inferred from
    the stated range, not from any withheld angle.
``w0``  unstretched film width. The film is wrapped once around caps of outer diameter ``d_cap`` = 25 mm
    (Table 3), so its stretched width is the circumference π·d_cap and w0 = π·d_cap / λpre2. It is
    derived unless set explicitly.
``h_c = 8 mm``  DE centroid offset from the rods. A film wrapped around the whole cap has its centroid on
    the cap axis, and the rods sit h = 8 mm from that axis (Eq. 30; also 25/2 − (25 − 20.5) = 8 mm from
    Table 3's cap diameter and rod height).
``block_mass = 3 g``  two printed caps of Ø25 mm × 2.5 mm (≈1.2 cm³ each at ≈1.2 g/cm³, less the rod
    and snap-fit holes) plus terminals; NiTi rods and film add < 0.1 g.
``A_lambda1, A_lambda2``  the paper's stretch-accuracy factors (Table 2) scale the design stretches:
    λpre1 = A_lambda1·λ1, λpre2 = A_lambda2·λ2, with λ2 = 2.5/λ1 unless given.
"""

from __future__ import annotations

import math

import jax.numpy as jnp
from jax import Array

from softbot.laws.electrostatic import EPS0, capacitor_energy
from softbot.laws.hyperelastic import Hyperelastic, Ogden
from softbot.pytree import pytree_dataclass

G = 9.80665  # m/s², standard gravity

def _material_defaults() -> dict[str, float]:
    """E_NiTi, eps_r and E_breakdown from the materials data files (each entry cites its source)."""
    from softbot.materials import get_material

    niti, film = get_material("NiTi"), get_material("ELASTOSIL_2030")
    return {
        "E_NiTi": niti.q("E", "pressure"),
        "eps_r": film.q("eps_r", "dimensionless"),
        "E_breakdown": film.q("breakdown_field", "field"),
    }


# The paper's values (Tables 2 and 3) and softbot's documented inferences (module docstring), SI.
PAPER_DEFAULTS: dict[str, float] = {
    **_material_defaults(),
    "A_lambda1": 0.9552307,
    "A_lambda2": 0.910246,
    "t0": 50e-6,
    "h_c": 8e-3,
    "h": 8e-3,
    "L_rigid": 2.5e-3,
    "d_cap": 25e-3,
    "block_mass": 3e-3,
    "stretch_product": 2.5,
}

# name -> (dimension for parsing, description); the set of names a user may override.
BLOCK_PARAMETERS: dict[str, tuple[str, str]] = {
    "D": ("length", "NiTi rod diameter"),
    "L": ("length", "free NiTi rod length between the caps"),
    "lambda1": ("dimensionless", "design pre-stretch, longitudinal"),
    "lambda2": ("dimensionless", "design pre-stretch, circumferential (default stretch_product/lambda1)"),
    "stretch_product": ("dimensionless", "lambda1*lambda2 when lambda2 is not given (paper: 2.5)"),
    "E_NiTi": ("pressure", "NiTi Young's modulus"),
    "A_lambda1": ("dimensionless", "stretch accuracy factor, longitudinal"),
    "A_lambda2": ("dimensionless", "stretch accuracy factor, circumferential"),
    "t0": ("length", "unstretched film thickness"),
    "w0": ("length", "unstretched film width (default pi*d_cap/lambda_pre2)"),
    "h_c": ("length", "DE centroid offset from the rods"),
    "h": ("length", "rod offset from the block centreline (kinematics, Eq. 30)"),
    "L_rigid": ("length", "linking-cap width"),
    "d_cap": ("length", "linking-cap outer diameter"),
    "block_mass": ("mass", "mass of one block"),
    "eps_r": ("dimensionless", "film dielectric constant"),
    "E_breakdown": ("field", "film breakdown field (flag only)"),
}


@pytree_dataclass
class BlockParams:
    """Parameters of one block, SI. Every leaf may carry a batch axis (designs stacked for vmap)."""

    D: Array
    L: Array
    lambda_pre1: Array  # A_lambda1 * lambda1
    lambda_pre2: Array  # A_lambda2 * lambda2
    E_NiTi: Array
    t0: Array
    w0: Array
    h_c: Array
    h: Array
    L_rigid: Array
    block_mass: Array
    eps_r: Array
    E_breakdown: Array
    film: Hyperelastic


def make_block(values: dict[str, float], film: Hyperelastic | None = None) -> BlockParams:
    """BlockParams from named SI values (``D``, ``L``, ``lambda1`` required; the rest default).

    Written with jnp so that it is differentiable in every value (calibration differentiates through
    the derived ``w0`` and λpre when it fits ``A_lambda2`` and the like).
    """
    v = {**PAPER_DEFAULTS, **values}
    lam1 = v["lambda1"]
    lam2 = v["lambda2"] if "lambda2" in v else v["stretch_product"] / lam1
    lp1 = v["A_lambda1"] * lam1
    lp2 = v["A_lambda2"] * lam2
    w0 = v["w0"] if "w0" in v else math.pi * v["d_cap"] / lp2
    if film is None:
        film = elastosil_2030()
    f = jnp.asarray
    return BlockParams(
        D=f(v["D"]),
        L=f(v["L"]),
        lambda_pre1=f(lp1),
        lambda_pre2=f(lp2),
        E_NiTi=f(v["E_NiTi"]),
        t0=f(v["t0"]),
        w0=f(w0),
        h_c=f(v["h_c"]),
        h=f(v["h"]),
        L_rigid=f(v["L_rigid"]),
        block_mass=f(v["block_mass"]),
        eps_r=f(v["eps_r"]),
        E_breakdown=f(v["E_breakdown"]),
        film=film,
    )


def elastosil_2030() -> Ogden:
    """The paper's 3-term Ogden fit of ELASTOSIL Film 2030 (Table 3), from the materials data file."""
    from softbot.laws.hyperelastic import law_from_material

    law = law_from_material("ELASTOSIL_2030")
    assert isinstance(law, Ogden)
    return law


def rod_inertia(p: BlockParams) -> Array:
    """Second moment of area of the two rods about their common bending axis, πD⁴/32 (Eq. 21)."""
    return jnp.pi * p.D**4 / 32.0


def reference_length(p: BlockParams) -> Array:
    """L0 = L / λpre1 (Eq. 8): the film's unstretched length."""
    return p.L / p.lambda_pre1


def film_stretch(theta: Array, p: BlockParams) -> Array:
    """λ1(θ) = λpre1 − h_c θ / L0 (Eq. 12)."""
    return p.lambda_pre1 - p.h_c * theta / reference_length(p)


def film_thickness(theta: Array, p: BlockParams) -> Array:
    return p.t0 / (film_stretch(theta, p) * p.lambda_pre2)


def strain_energy(theta: Array, p: BlockParams) -> Array:
    """U_strain = W(λ1, λ2) · L0 w0 t0 (Eq. 17)."""
    l1 = film_stretch(theta, p)
    return p.film.density(l1, p.lambda_pre2) * reference_length(p) * p.w0 * p.t0


def electrostatic_energy(theta: Array, voltage: Array, p: BlockParams) -> Array:
    """½ ε w L_c V² / t with w = λ2 w0, L_c = λ1 L0, t = t0/(λ1 λ2) (Eqs. 18–19)."""
    l1 = film_stretch(theta, p)
    area = l1 * reference_length(p) * p.lambda_pre2 * p.w0
    return capacitor_energy(p.eps_r, area, p.t0 / (l1 * p.lambda_pre2), voltage)


def niti_energy(theta: Array, p: BlockParams) -> Array:
    """E I θ² / (2L) (Eq. 22)."""
    return p.E_NiTi * rod_inertia(p) * theta**2 / (2.0 * p.L)


def internal_energy(theta: Array, voltage: Array, p: BlockParams) -> Array:
    """U_strain − U_ele + U_NiTi: the free energy of film, rods and voltage source (Eq. 25 less gravity)."""
    return strain_energy(theta, p) - electrostatic_energy(theta, voltage, p) + niti_energy(theta, p)


def field_in_film(theta: Array, voltage: Array, p: BlockParams) -> Array:
    """E = V / t (V/m), compared against ``E_breakdown``."""
    return voltage / film_thickness(theta, p)


def net_film_tension(theta: Array, voltage: Array, p: BlockParams) -> Array:
    """True longitudinal stress less the Maxwell stress, σ1 − ε E² (Pa).

    A membrane cannot carry compression: where this is ≤ 0 the film wrinkles and the energy model no
    longer describes it. Results report that as ``slack``.
    """
    import jax

    l1 = film_stretch(theta, p)
    dW = jax.grad(lambda a: p.film.density(a, p.lambda_pre2))(l1)
    sigma1 = l1 * dW
    return sigma1 - EPS0 * p.eps_r * field_in_film(theta, voltage, p) ** 2
