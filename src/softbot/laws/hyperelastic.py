"""Incompressible hyperelastic energy densities W(λ1, λ2) for membranes, λ3 = 1/(λ1 λ2).

Pointwise laws only: each returns the strain energy per unit *reference* volume (Pa). Stresses and
tangents are autodiff derivatives of these functions, never written by hand.
"""

from __future__ import annotations

import jax.numpy as jnp
from jax import Array

from softbot.errors import InputError
from softbot.materials import get_material
from softbot.pytree import pytree_dataclass


@pytree_dataclass
class Ogden:
    """N-term Ogden law, the building-block paper's Eq. 13: W = Σ μi/αi (λ1^αi + λ2^αi + λ3^αi − 3)."""

    mu: Array  # (N,) Pa
    alpha: Array  # (N,)

    def density(self, l1: Array, l2: Array) -> Array:
        # λ^α as exp(α log λ), and λ3^α = 1/(λ1^α λ2^α): N exponentials per stretch, none for λ3
        # (this law sits in the innermost loop of every batched solve)
        a = jnp.asarray(self.alpha)
        m = jnp.asarray(self.mu)
        p1 = jnp.exp(a * jnp.log(l1)[..., None])
        p2 = jnp.exp(a * jnp.log(l2)[..., None])
        return jnp.sum(m / a * (p1 + p2 + 1.0 / (p1 * p2) - 3.0), axis=-1)

    @property
    def shear_modulus(self) -> Array:
        """Small-strain shear modulus μ0 = ½ Σ μi αi."""
        return 0.5 * jnp.sum(jnp.asarray(self.mu) * jnp.asarray(self.alpha))


@pytree_dataclass
class NeoHookean:
    """W = μ/2 (λ1² + λ2² + λ3² − 3)."""

    mu: Array

    def density(self, l1: Array, l2: Array) -> Array:
        l3 = 1.0 / (l1 * l2)
        return 0.5 * self.mu * (l1**2 + l2**2 + l3**2 - 3.0)

    @property
    def shear_modulus(self) -> Array:
        return jnp.asarray(self.mu)


@pytree_dataclass
class Gent:
    """W = −μ Jm/2 log(1 − (I1 − 3)/Jm); finite only below the locking stretch (I1 < 3 + Jm)."""

    mu: Array
    Jm: Array

    def density(self, l1: Array, l2: Array) -> Array:
        l3 = 1.0 / (l1 * l2)
        i1 = l1**2 + l2**2 + l3**2
        return -0.5 * self.mu * self.Jm * jnp.log1p(-(i1 - 3.0) / self.Jm)

    @property
    def shear_modulus(self) -> Array:
        return jnp.asarray(self.mu)


Hyperelastic = Ogden | NeoHookean | Gent


def law_from_material(name: str) -> Hyperelastic:
    """Build the law of a data-file elastomer (``law = "ogden" | "neo_hookean" | "gent"``)."""
    m = get_material(name)
    law = m.entry.get("law")
    if law == "ogden":
        return Ogden(mu=jnp.asarray(m.qs("mu", "pressure")), alpha=jnp.asarray(m.qs("alpha", "dimensionless")))
    if law == "neo_hookean":
        return NeoHookean(mu=jnp.asarray(m.q("mu", "pressure")))
    if law == "gent":
        return Gent(mu=jnp.asarray(m.q("mu", "pressure")), Jm=jnp.asarray(m.q("Jm", "dimensionless")))
    raise InputError(f"material {name}", f"is not an elastomer with a known law (got law={law!r})")
