"""Small canonical stick–slip systems, each in JAX (for the engine) and NumPy (for the reference).

Used by the tests (closed forms, symmetry, energy balance, SciPy agreement) and the benchmark, so
both check the engine on exactly the same problems.

* ``base_ratchet``: a block on a base that moves as ``A sin(wt)``, written in the base's frame
  (coordinate ``s`` = block relative to base; the frame force is ``m A w^2 sin wt``), with
  direction-dependent friction under the block's weight.
* ``two_feet``: a body and two feet joined by springs whose rest lengths the drive changes by
  ``+/- u0 sin(wt)`` (feet pushed apart and together), feet on the ground with friction under a
  prescribed normal load; a minimal crawler independent of any geometry.
"""

from __future__ import annotations

from typing import Any

import jax.numpy as jnp
import numpy as np

from softbot.analyses.stickslip import ContactSystem
from softbot.laws.friction import DirectionalFriction
from softbot.pytree import pytree_dataclass
from softbot.units import G


@pytree_dataclass
class BaseParams:
    amplitude: Any
    omega: Any
    mass: Any


def _base_force(t: Any, x: Any, v: Any, p: BaseParams) -> Any:
    return jnp.stack([p.mass * p.amplitude * p.omega**2 * jnp.sin(p.omega * t)])


def _base_normal(t: Any, x: Any, v: Any, p: BaseParams) -> Any:
    return jnp.stack([p.mass * G])


def friction(mu_sf: float, mu_sb: float, mu_kf: float, mu_kb: float, n: int = 1) -> DirectionalFriction:
    return DirectionalFriction(
        mu_static_forward=jnp.full(n, mu_sf),
        mu_static_backward=jnp.full(n, mu_sb),
        mu_kinetic_forward=jnp.full(n, mu_kf),
        mu_kinetic_backward=jnp.full(n, mu_kb),
    )


def base_ratchet(mass: float, amplitude: Any, omega: Any, fr: DirectionalFriction) -> ContactSystem:
    return ContactSystem(
        mass=jnp.array([mass]),
        friction=fr,
        params=BaseParams(jnp.asarray(amplitude, float), jnp.asarray(omega, float), jnp.asarray(mass, float)),
        force=_base_force,
        tangent_dof=(0,),
        normal_dof=(-1,),
        normal_force=_base_normal,
    )


def base_ratchet_numpy(mass: float, amplitude: float, omega: float) -> tuple[Any, Any]:
    def force(t: float, x: np.ndarray, v: np.ndarray) -> np.ndarray:
        return np.array([mass * amplitude * omega**2 * np.sin(omega * t)])

    def normal(t: float, x: np.ndarray, v: np.ndarray) -> np.ndarray:
        return np.array([mass * G])

    return force, normal


def base_ratchet_closed_form(
    amplitude: float, omega: float, mu_s_forward: float, mu_k_forward: float
) -> tuple[float, float, float]:
    """Forward slip per cycle of the block when backward slip never happens (a ratchet).

    The block is held until the frame force ``m A w^2 sin wt`` reaches ``mu_s m g`` at ``t1``, then
    slides with ``s'' = A w^2 sin wt - mu_k g`` until ``s' = 0`` at ``t2`` (one scalar root).
    Returns ``(slip_per_cycle, t1, t2)``.
    """
    from scipy.optimize import brentq

    a = amplitude * omega**2
    if a <= mu_s_forward * G:
        return 0.0, float("nan"), float("nan")
    t1 = np.arcsin(mu_s_forward * G / a) / omega

    def sdot(t: float) -> float:
        return amplitude * omega * (np.cos(omega * t1) - np.cos(omega * t)) - mu_k_forward * G * (t - t1)

    period = 2 * np.pi / omega
    # s' rises from 0 at t1, so bracket its next zero from just after t1 up to one period later.
    grid = np.linspace(t1 + 1e-4 * period, t1 + period, 20001)
    vals = np.array([sdot(t) for t in grid])
    k = int(np.argmax(vals < 0))
    if k == 0 or vals[k] >= 0:
        raise ValueError("the slip does not end within a cycle; the closed form does not apply")
    t2 = brentq(sdot, grid[k - 1], grid[k], xtol=1e-15, rtol=1e-14)
    tau = t2 - t1
    slip = (
        amplitude * omega * np.cos(omega * t1) * tau
        - amplitude * (np.sin(omega * t2) - np.sin(omega * t1))
        - 0.5 * mu_k_forward * G * tau**2
    )
    return float(slip), float(t1), float(t2)


@pytree_dataclass
class TwoFeetParams:
    stroke: Any  # u0 [m], each foot's free displacement amplitude
    omega: Any
    stiffness: Any  # body-foot spring [N/m]
    damping: Any  # body-foot dashpot [N s/m]
    normal: Any  # normal force on each foot [N]


def _two_feet_force(t: Any, x: Any, v: Any, p: TwoFeetParams) -> Any:
    # x = [body, left foot, right foot], each measured from its rest position
    u = p.stroke * jnp.sin(p.omega * t)
    er = p.stiffness * (x[0] + u - x[2]) + p.damping * (v[0] - v[2])
    el = p.stiffness * (x[0] - u - x[1]) + p.damping * (v[0] - v[1])
    return jnp.stack([-(er + el), el, er])


def _two_feet_normal(t: Any, x: Any, v: Any, p: TwoFeetParams) -> Any:
    return jnp.stack([p.normal, p.normal])


def two_feet(
    masses: tuple[float, float], stroke: Any, omega: Any, stiffness: float, damping: float, normal: float,
    fr: DirectionalFriction,
) -> ContactSystem:
    mb, mf = masses
    return ContactSystem(
        mass=jnp.array([mb, mf, mf]),
        friction=fr,
        params=TwoFeetParams(
            jnp.asarray(stroke, float), jnp.asarray(omega, float), jnp.asarray(stiffness, float),
            jnp.asarray(damping, float), jnp.asarray(normal, float),
        ),
        force=_two_feet_force,
        tangent_dof=(1, 2),
        normal_dof=(-1, -1),
        normal_force=_two_feet_normal,
    )


def two_feet_numpy(
    stroke: float, omega: float, stiffness: float, damping: float, normal: float
) -> tuple[Any, Any]:
    def force(t: float, x: np.ndarray, v: np.ndarray) -> np.ndarray:
        u = stroke * np.sin(omega * t)
        er = stiffness * (x[0] + u - x[2]) + damping * (v[0] - v[2])
        el = stiffness * (x[0] - u - x[1]) + damping * (v[0] - v[1])
        return np.array([-(er + el), el, er])

    def normal_f(t: float, x: np.ndarray, v: np.ndarray) -> np.ndarray:
        return np.array([normal, normal])

    return force, normal_f
