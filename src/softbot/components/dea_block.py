"""One DEA/NiTi building block (Atia et al. 2024, Eqs. 1–22): its internal energies.

The block is two NiTi rods (diameter ``D``, free length ``L``) between two rigid linking caps, with a
pre-stretched DE film wrapped around the caps. Bending the block by θ shortens the film at its centroid
(offset ``h_c`` from the rods), so λ1 = λpre1 − h_c θ / L0 (Eq. 12). The internal energy is

    U_int(θ, V) = U_strain − U_ele + U_NiTi                                   (Eqs. 17, 19, 22)

Gravity and tip loads depend on where the block sits in a chain and live in ``softbot.models``.

Parameter names are the same everywhere (Python, ``--set``, JSON). Values the paper does not state, and
why softbot chooses what it does (see also docs/building_blocks.md):

``t0 = 43.13 µm``, ``h_c = 14.40 mm``  film thickness before stretching and the DE centroid's offset from
    the rods. Neither is stated. They are *identified*, as an exactly determined fit
    (``softbot.studies.papers.identify``), from the one stated fact that constrains them: the 84-design look-up
    table spans "approximately from 3° to 30°" at 0 V and no load (Section 4). At 0 V the film acts only
    through its force w0·t0·σ1/λ1 times the lever h_c, so the stiffest design (ID 64: D = 0.763 mm,
    L = 10 mm, λ1 = 1.5) near 3° fixes mainly the film force (t0, given w0), and the most compliant one
    (ID 21: D = 0.31 mm, L = 15 mm, λ1 = 2.1), whose angle is limited by how fast the film loses tension
    as it shortens by h_c·θ, fixes mainly h_c. Solved: 43.132 µm, 14.396 mm; rounded as shipped, the table
    spans 3.00°–29.99°. The two range ends are identification facts, not reproduced results.
    Sensitivity to "approximately" (θmin, θmax in °):
    (2.5, 30) → t0 = 34.5 µm, h_c = 14.26 mm; (3.5, 30) → 52.4 µm, 14.49 mm; (3, 27) → 47.8 µm, 16.08 mm;
    (3, 33) → 41.2 µm, 13.02 mm (docs/building_blocks.md has the grid). Earlier softbot defaults were
    t0 = 50 µm, h_c = 8 mm (a table of 3.48°–52.5°); they remain reachable as
    ``--set t0=50um --set h_c=8mm`` (which also gives back the full-wrap w0, below).
``w0``  unstretched film width. The film is one sheet wrapped round the caps (outer diameter ``d_cap`` =
    25 mm, Table 3) as an arc of half-angle α centred opposite the rods, which sit ``h`` = 8 mm from the cap
    axis (Eq. 30; also 25/2 − (25 − 20.5) = 8 mm from Table 3). Such an arc has its centroid
    (d_cap/2)·sin α/α from the axis, so h_c fixes α, and the stretched width is the arc length
    w = α·d_cap; w0 = w/λpre2. h_c = h is the full wrap (α = π, w = π·d_cap: softbot's earlier default);
    the identified h_c = 14.40 mm is an arc of 2α = 214°, w = 46.7 mm. A film with free edges rather than a
    closed tube agrees with the paper's "it is not attached to anything from the sides" (Section 3.1).
    At 0 V only the product w0·t0 matters, so with the full-wrap width instead the same range gives
    t0 = 25.7 µm (and the same h_c); the voltage response (∝ w0/t0) is what tells them apart. w0 is derived
    (and re-derived when h_c or A_lambda2 is fitted) unless set explicitly.
``block_mass = 3 g``  two printed caps of Ø25 mm × 2.5 mm (≈1.2 cm³ each at ≈1.2 g/cm³, less the rod
    and snap-fit holes) plus terminals; NiTi rods and film add < 0.1 g. Not identifiable from the range
    (the weight's lever is mm against the film's): identified with 0 g or 6 g instead, t0 = 43.65 or
    42.62 µm and h_c = 14.35 or 14.44 mm.
``A_lambda1, A_lambda2``  the paper's stretch-accuracy factors (Table 2) scale the design stretches:
    λpre1 = A_lambda1·λ1, λpre2 = A_lambda2·λ2, with λ2 = 2.5/λ1 unless given.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
from jax import Array

# the defaults and the settable names live in a JAX-free module (the CLI checks input without JAX)
from softbot.components.block_defaults import (  # noqa: E402,F401
    BLOCK_PARAMETERS,
    H_C_IDENTIFIED,
    PAPER_DEFAULTS,
    T0_IDENTIFIED,
    G,
)
from softbot.laws.electrostatic import EPS0, capacitor_energy
from softbot.laws.hyperelastic import Hyperelastic, Ogden
from softbot.pytree import pytree_dataclass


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
    w0 = v["w0"] if "w0" in v else film_arc_width(v["h_c"], v["h"], v["d_cap"]) / lp2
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


def film_arc_width(h_c: Array | float, h: Array | float, d_cap: Array | float) -> Array:
    """Stretched width α·d_cap of a film wrapped round the caps as one arc whose centroid is h_c off the rods.

    The rods sit h from the cap axis; an arc of half-angle α on a circle of radius r = d_cap/2 has its
    centroid r·sin α/α from the axis, on the side the arc is centred on. So sin α/α = |h_c − h|/r: h_c = h
    is the full wrap (α = π), and h_c must lie within the cap, |h_c − h| < r (``block_inputs`` checks it).
    α is found by Newton on f(α) = sin α − s α from α = π: f is concave on (0, π] and the root lies left
    of π, so the iterates decrease monotonically to it (fixed 40 steps, differentiable).
    """
    r = 0.5 * jnp.asarray(d_cap)
    s = jnp.clip(jnp.abs(jnp.asarray(h_c) - jnp.asarray(h)) / r, 0.0, 1.0 - 1e-12)
    return _arc_half_angle(s) * 2.0 * r


def _arc_step(_: int, carry: tuple[Array, Array]) -> tuple[Array, Array]:
    a, s = carry
    return a - (jnp.sin(a) - s * a) / (jnp.cos(a) - s), s


@jax.jit
def _arc_half_angle(s: Array) -> Array:
    # jitted at module level with a step that closes over nothing: a loop built per call (a closure over
    # s) was traced and compiled anew by every make_block, 0.1-0.2 s a block
    return jax.lax.fori_loop(0, 40, _arc_step, (jnp.pi * jnp.ones_like(s), s))[0]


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
    l1 = film_stretch(theta, p)
    dW = jax.grad(lambda a: p.film.density(a, p.lambda_pre2))(l1)
    sigma1 = l1 * dW
    return sigma1 - EPS0 * p.eps_r * field_in_film(theta, voltage, p) ** 2
