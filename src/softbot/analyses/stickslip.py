"""softbot's general stick–slip engine: bodies whose feet slide with direction-dependent friction.

A ``ContactSystem`` is a set of generalised coordinates ``x`` with a diagonal mass, smooth forces
``force(t, x, v, params)`` (springs, drives, damping, gravity: anything continuous), and contacts.
Each contact slides along one coordinate (``tangent_dof``) with a ``DirectionalFriction`` law and is
pressed by either

* a unilateral ground contact on another coordinate (``normal_dof >= 0``; that coordinate is the
  contact's height above the ground, which must stay >= 0: lift-off, flight and plastic touch-down
  follow), or
* a prescribed normal force (``normal_dof = -1``; ``normal_force(t, x, v, params)``).

Time stepping is Moreau's velocity-level scheme (symplectic Euler for the smooth forces, the
contact and friction laws as exact set-valued laws over the step, see ``softbot.laws.friction``):
a contact that sticks has exactly zero velocity, a transition happens within the step in which it
occurs, and nothing creeps. Simulators follow the jax-md style: ``init_fn`` builds a
``StickSlipState`` and ``step_fn`` advances it; ``simulate`` scans ``step_fn``. Everything is pure
JAX, so ``jax.vmap`` over systems (frequencies, designs) and ``jax.jit`` apply.

Nothing here knows about any particular robot.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import jax
import jax.numpy as jnp

from softbot.laws.friction import DirectionalFriction, friction_impulse
from softbot.pytree import pytree_dataclass, static_field

Array = Any
ForceFn = Callable[[Array, Array, Array, Any], Array]


def _no_normal_force(t: Array, x: Array, v: Array, params: Any) -> Array:
    raise ValueError("a contact with normal_dof = -1 needs a normal_force function")


@pytree_dataclass
class ContactSystem:
    mass: Array  # (n,) diagonal mass of each coordinate [kg or kg m^2]
    friction: DirectionalFriction  # arrays of shape (n_contacts,)
    params: Any  # pytree handed to force / normal_force (drive amplitude, frequency, stiffness, ...)
    force: ForceFn = static_field()  # smooth generalised forces (n,)
    tangent_dof: tuple[int, ...] = static_field()
    normal_dof: tuple[int, ...] = static_field()
    normal_force: ForceFn = static_field(default=_no_normal_force)  # (n_contacts,) where normal_dof < 0


@pytree_dataclass
class StickSlipState:
    t: Array
    x: Array  # (n,)
    v: Array  # (n,)
    stuck: Array  # (n_contacts,) bool
    normal_impulse: Array  # (n_contacts,) of the last step [N s]
    friction_impulse: Array  # (n_contacts,) of the last step [N s]
    dissipated: Array  # friction + impact losses since init [J]
    airborne_steps: Array  # (n_contacts,) steps a unilateral contact spent off the ground
    slip_steps: Array  # (n_contacts,) steps spent sliding
    steps: Array  # steps taken


def init_fn(system: ContactSystem, x0: Array, v0: Array | None = None, t0: float = 0.0) -> StickSlipState:
    x0 = jnp.asarray(x0, dtype=jnp.float64)
    v0 = jnp.zeros_like(x0) if v0 is None else jnp.asarray(v0, dtype=jnp.float64)
    nc = len(system.tangent_dof)
    stuck = v0[jnp.asarray(system.tangent_dof, dtype=int)] == 0.0
    zc = jnp.zeros(nc, dtype=jnp.float64)
    return StickSlipState(
        t=jnp.asarray(t0, dtype=jnp.float64),
        x=x0,
        v=v0,
        stuck=stuck,
        normal_impulse=zc,
        friction_impulse=zc,
        dissipated=jnp.asarray(0.0, dtype=jnp.float64),
        airborne_steps=jnp.zeros(nc, dtype=jnp.int64),
        slip_steps=jnp.zeros(nc, dtype=jnp.int64),
        steps=jnp.asarray(0, dtype=jnp.int64),
    )


def step_fn(system: ContactSystem, state: StickSlipState, dt: Array) -> StickSlipState:
    """Advance one step of length ``dt``."""
    t, x, v = state.t, state.x, state.v
    m = system.mass
    v_free = v + dt * system.force(t, x, v, system.params) / m

    nd = jnp.asarray([max(j, 0) for j in system.normal_dof], dtype=int)
    has_ground = jnp.asarray([j >= 0 for j in system.normal_dof])
    td = jnp.asarray(system.tangent_dof, dtype=int)

    # Unilateral ground contacts: the impulse that brings the height to exactly 0 at the step's end
    # when it would go below it (plastic touch-down), zero otherwise (flight).
    gap, vn_free, mn = x[nd], v_free[nd], m[nd]
    closing = gap + dt * vn_free <= 0.0
    pn_ground = jnp.where(closing, jnp.maximum(0.0, mn * (-gap / dt - vn_free)), 0.0)
    if any(j < 0 for j in system.normal_dof):
        pn_given = dt * jnp.maximum(system.normal_force(t, x, v, system.params), 0.0)
    else:
        pn_given = jnp.zeros_like(pn_ground)
    p_n = jnp.where(has_ground, pn_ground, pn_given)
    vn_new = vn_free + pn_ground / mn
    v_new = v_free.at[nd].set(jnp.where(has_ground, vn_new, vn_free))
    impact_loss = jnp.sum(jnp.where(has_ground, -pn_ground * 0.5 * (vn_free + vn_new), 0.0))

    vt_free = v_new[td]
    p_t, vt_new, sticks = friction_impulse(system.friction, vt_free, m[td], p_n, state.stuck)
    v_new = v_new.at[td].set(vt_new)
    friction_loss = jnp.sum(-p_t * 0.5 * (vt_free + vt_new))

    airborne = has_ground & (x[nd] + dt * v_new[nd] > 0.0) & (pn_ground == 0.0)
    return StickSlipState(
        t=t + dt,
        x=x + dt * v_new,
        v=v_new,
        stuck=sticks,
        normal_impulse=p_n,
        friction_impulse=p_t,
        dissipated=state.dissipated + impact_loss + friction_loss,
        airborne_steps=state.airborne_steps + airborne.astype(jnp.int64),
        slip_steps=state.slip_steps + (~sticks).astype(jnp.int64),
        steps=state.steps + 1,
    )


def simulate(
    system: ContactSystem, state: StickSlipState, dt: Array, n_saves: int, steps_per_save: int
) -> tuple[StickSlipState, StickSlipState]:
    """Run ``n_saves * steps_per_save`` steps; return the final state and the states at each save.

    Shapes are static (``n_saves``, ``steps_per_save``), so a jitted/vmapped call compiles once per
    shape. The saved states are a ``StickSlipState`` whose leaves carry a leading ``n_saves`` axis.
    """

    def inner(s: StickSlipState, _: None) -> tuple[StickSlipState, None]:
        return step_fn(system, s, dt), None

    def outer(s: StickSlipState, _: None) -> tuple[StickSlipState, StickSlipState]:
        s, _ = jax.lax.scan(inner, s, None, length=steps_per_save)
        return s, s

    return jax.lax.scan(outer, state, None, length=n_saves)


def simulate_dense(
    system: ContactSystem, state: StickSlipState, dt: Array, n_steps: int
) -> tuple[StickSlipState, Array, Array]:
    """Run ``n_steps`` and return ``(final_state, t (n_steps,), x (n_steps, n))`` after every step."""

    def body(s: StickSlipState, _: None) -> tuple[StickSlipState, tuple[Array, Array]]:
        s = step_fn(system, s, dt)
        return s, (s.t, s.x)

    final, (ts, xs) = jax.lax.scan(body, state, None, length=n_steps)
    return final, ts, xs
