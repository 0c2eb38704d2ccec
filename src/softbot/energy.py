"""An energy U(x, *args) as a value the solvers take: the function, and optionally its derivatives.

``Energy(fn)`` is enough: the solvers then take ∇U and ∇²U by autodiff. A model whose energy has
structure the autodiff graph does not see (a chain: separable internal energies, only the kinematics
coupled) also passes ``derivatives(x, *args) -> (∇U, ∇²U)``, which the solvers call instead. Both are
static fields: an ``Energy`` has no array leaves, so it is hashable, equal when its functions are, and
can be a static argument of ``jax.jit`` (or an ordinary one: it flattens to no leaves). The numbers
the energy depends on (voltages, loads, the model's parameters) are always ``args``, never closed
over, so one compiled solve serves every model of the same shape.

It sits at the base of the package (beside ``pytree``) because energies are written in every layer
that describes physics (``components``, ``models``) and minimised in ``analyses``: the type must be
importable from all of them without a model importing an analysis.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import jax
import jax.numpy as jnp
from jax import Array

from softbot.pytree import pytree_dataclass, static_field

Derivatives = Callable[..., tuple[Array, Array]]


@pytree_dataclass
class Energy:
    """U(x, *args) (J), with optional structured ``derivatives(x, *args) -> (∇U, ∇²U)``."""

    fn: Callable[..., Array] = static_field()
    derivatives: Derivatives | None = static_field(default=None)

    def __call__(self, x: Array, *args: Any) -> Array:
        return self.fn(x, *args)

    def gradient_and_hessian(self, x: Array, args: tuple) -> tuple[Array, Array]:
        if self.derivatives is not None:
            return self.derivatives(x, *args)
        return autodiff_derivatives(self.fn, x, args)


def as_energy(f: Energy | Callable[..., Array]) -> Energy:
    """``f`` itself if it is an ``Energy``, else the plain function with autodiff derivatives."""
    return f if isinstance(f, Energy) else Energy(f)


def autodiff_derivatives(f: Callable[..., Array], x: Array, args: tuple) -> tuple[Array, Array]:
    """Gradient and Hessian of ``f(x, *args)`` in x; for a scalar x in one forward-over-reverse pass
    (shares the primal work), for a vector x the reverse gradient and its forward Jacobian."""
    grad = jax.grad(f)
    if jnp.ndim(x) == 0:
        return jax.jvp(lambda y: grad(y, *args), (x,), (jnp.ones_like(x),))
    return grad(x, *args), jax.jacfwd(grad)(x, *args)
