"""A free DE membrane under equal-biaxial stretch λ and voltage V: the textbook pull-in system.

Free energy per unit reference volume (film + voltage source):

    F(λ; V) = W(λ, λ) − ½ ε (V / t0)² λ⁴        (t = t0/λ², area ∝ λ²)

For an ideal neo-Hookean film the equilibrium V(λ) peaks at λc = 2^(1/3) with
V_c/t0 · √(ε/μ) = √(3/4)·2^(-1/3) ≈ 0.687 (Zhao & Suo 2007): beyond it no equilibrium exists.
"""

from __future__ import annotations

from jax import Array

from softbot.laws.electrostatic import EPS0
from softbot.laws.hyperelastic import Hyperelastic
from softbot.pytree import pytree_dataclass


@pytree_dataclass
class Membrane:
    film: Hyperelastic
    t0: Array
    eps_r: Array


def free_energy(lam: Array, voltage: Array, m: Membrane) -> Array:
    return m.film.density(lam, lam) - 0.5 * EPS0 * m.eps_r * (voltage / m.t0) ** 2 * lam**4


def voltage_scale(m: Membrane) -> Array:
    """t0 √(μ/ε): the voltage that normalises the pull-in curve."""
    return m.t0 * (m.film.shear_modulus / (EPS0 * m.eps_r)) ** 0.5
