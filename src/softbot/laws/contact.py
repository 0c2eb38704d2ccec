"""Normal contact laws of a foot on the ground, as values (pytrees: their numbers are per contact, or
one number for all, and batch under vmap).

``predict(ops, gap, un_old, un_free)`` is the law's part of one Moreau–Jean step
(softbot.analyses.walking: ``ops`` its step operators, of which the laws read the step ``h`` and the
Delassus matrix ``G``). A robot file names a law by a word (``walk.contact``); ``contact_law_of``
turns the word and its numbers into the value when the file is read (softbot.robotfile.walker).
"""

from __future__ import annotations

import math
from typing import Any, ClassVar

import jax.numpy as jnp

from softbot.pytree import pytree_dataclass

Array = Any


# --- normal contact laws (pytrees: their numbers are per contact and batch under vmap) ---

@pytree_dataclass
class ImpactLaw:
    """Signorini at velocity level with Newton restitution ``e`` (per contact): the normal impulse
    is solved with the friction in the Gauss–Seidel sweeps."""

    restitution: Array  # (nc,)
    solves_normal: ClassVar[bool] = True

    def predict(self, ops: Any, gap: Array, un_old: Array, un_free: Array) -> tuple[Array, Array, Array]:
        """(fixed normal impulses, contacts taking part, target normal velocity) of one step.

        A foot still above the ground may close the gap within the step; one on (or, by the
        θ-scheme's drift, just below) the ground is left at rest or rebounds with e. The target is
        never positive for a foot that is not bouncing: a contact never pushes a foot out (that
        would inject energy); the drift is removed by a position projection after the step."""
        h = ops.h
        active = gap + h * un_free <= 0.0
        target = jnp.where(gap > 0.0, -gap / h, 0.0)
        target = jnp.maximum(target, -self.restitution * un_old)
        return jnp.zeros(gap.shape[-1]), active, target


@pytree_dataclass
class CompliantLaw:
    """A spring ``stiffness`` [N/m] with the dashpot that gives restitution ``e`` for a contact of
    effective mass 1/G_nn (linear law: ζ = -ln e / sqrt(π² + ln² e)), explicit over the step."""

    stiffness: Array  # (nc,)
    restitution: Array  # (nc,)
    solves_normal: ClassVar[bool] = False

    def predict(self, ops: Any, gap: Array, un_old: Array, un_free: Array) -> tuple[Array, Array, None]:
        nc = gap.shape[-1]
        m_eff = 1.0 / jnp.diag(ops.G)[:nc]
        le = jnp.log(jnp.clip(self.restitution, 1e-6, 1.0))
        zeta = -le / jnp.sqrt(math.pi**2 + le**2)
        c_c = 2.0 * zeta * jnp.sqrt(self.stiffness * m_eff)
        force_n = jnp.maximum(0.0, -self.stiffness * gap - c_c * un_old) * (gap < 0.0)
        return ops.h * force_n, gap < 0.0, None


ContactLaw = ImpactLaw | CompliantLaw
CONTACT_LAWS = ("impact", "compliant")


def contact_law_of(name: str, restitution: Array, stiffness: Array | None = None) -> ContactLaw:
    """The contact law a robot file's word names (``walk.contact``), with its per-contact numbers."""
    if name == "impact":
        return ImpactLaw(restitution=restitution)
    if name == "compliant":
        if stiffness is None:
            raise ValueError("a compliant contact needs its stiffness")
        return CompliantLaw(stiffness=stiffness, restitution=restitution)
    raise ValueError(f"unknown contact law {name!r}; one of {CONTACT_LAWS}")


__all__ = ["CONTACT_LAWS", "CompliantLaw", "ContactLaw", "ImpactLaw", "contact_law_of"]
