"""Grasp force of a gripper (paper Section 4.3, flowchart of Fig. 13).

1. Follow each finger's equilibrium from 0 V up the voltage ramp until its tip reaches the object's
   face; the touching voltage is located by bisection on the gap.
2. From there on the tip is held where it touched (sticking contact: the paper keeps θ1, θ2 fixed,
   which for a two-block finger is the same as pinning the tip). At each higher voltage the constrained
   equilibrium  min U(θ; V)  s.t.  tip(θ) = P_contact  is solved by Newton on its KKT system; the
   multiplier is the contact force (normal = grasp force F_gr, tangential = friction demanded).
   softbot solves for both force components instead of assuming the force perpendicular to the
   fingertip (Eq. 43), which leaves two equations for one unknown.
3. The grasp holds where F_gr ≥ F_req = W/(N_f μ) (Eq. 44). A normal force that turns negative means the
   finger would pull away: reported as ``separated``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import jax
import jax.numpy as jnp
import numpy as np
from jax import Array

from softbot.analyses.equilibrium import LocalNewton, follow, jit_minimize
from softbot.energy import Energy
from softbot.models import chain as ch
from softbot.models.gripper import Gripper, required_force, tip_world
from softbot.results import Flag, dataset_attrs, header, json_ready

if TYPE_CHECKING:
    import xarray as xr


@dataclass(frozen=True)
class GraspResult:
    voltage: np.ndarray  # (K,)
    theta: np.ndarray  # (K, m) rad (free before contact, constrained after)
    tip: np.ndarray  # (K, 2) world X, Z
    in_contact: np.ndarray  # (K,)
    normal_force: np.ndarray  # (K,) N, per finger (0 before contact)
    tangential_force: np.ndarray  # (K,) N, along +Z on the fingertip
    touch_voltage: float | None
    grasp_force: float  # N, per finger at the last voltage
    required_force: float
    reaches_required: bool
    separated: bool
    converged: bool
    method: str
    flags: tuple[Flag, ...] = ()

    def to_json(self) -> dict[str, Any]:
        return {**header(self), **json_ready({
            "voltage": self.voltage, "theta": self.theta, "tip": self.tip, "in_contact": self.in_contact,
            "normal_force": self.normal_force, "tangential_force": self.tangential_force,
            "touch_voltage": self.touch_voltage, "grasp_force": self.grasp_force,
            "required_force": self.required_force, "reaches_required": self.reaches_required,
            "separated": self.separated,
        })}

    def to_dataset(self) -> xr.Dataset:
        """Over ``voltage`` (and ``block``, world ``xz``); scalars as attributes (NaN: no touch)."""
        import xarray as xr

        ds = xr.Dataset(
            {
                "theta": (("voltage", "block"), self.theta, {"units": "rad"}),
                "tip": (("voltage", "xz"), self.tip, {"units": "m"}),
                "in_contact": ("voltage", self.in_contact, {"units": ""}),
                "normal_force": ("voltage", self.normal_force, {"units": "N"}),
                "tangential_force": ("voltage", self.tangential_force, {"units": "N"}),
            },
            coords={"voltage": ("voltage", self.voltage, {"units": "V"}), "xz": ("xz", ["x", "z"], {"units": ""})},
            attrs={
                **dataset_attrs(self),
                "touch_voltage": np.nan if self.touch_voltage is None else self.touch_voltage,
                "grasp_force": self.grasp_force, "required_force": self.required_force,
                "reaches_required": int(self.reaches_required), "separated": int(self.separated),
            },
        )
        return ds


def _finger_energy_fn(theta: Array, v: Array, g_chain: ch.Chain) -> Array:
    return ch.energy(theta, v, jnp.asarray(0.0), jnp.zeros(3), g_chain)


def _finger_derivatives(theta: Array, v: Array, g_chain: ch.Chain) -> tuple[Array, Array]:
    return ch.energy_derivatives(theta, v, jnp.asarray(0.0), jnp.zeros(3), g_chain)


# a free finger: the chain's energy with no tip weight and no tip force, U(θ, voltage, finger)
FINGER_ENERGY = Energy(_finger_energy_fn, derivatives=_finger_derivatives)


def _kkt_solver(g: Gripper):
    def residual(z: Array, v: Array, pc: Array) -> Array:
        m = g.finger.phi.shape[0]
        th, lam = z[:m], z[m:]
        grad = jax.grad(FINGER_ENERGY)(th, v, g.finger)
        J = jax.jacfwd(lambda t: tip_world(t, g))(th)
        return jnp.concatenate([grad - J.T @ lam, tip_world(th, g) - pc])

    res = jax.jit(residual)
    jac = jax.jit(jax.jacfwd(residual))

    def solve(z0: np.ndarray, v: float, pc: np.ndarray) -> tuple[np.ndarray, bool]:
        z = np.asarray(z0, dtype=float)
        for _ in range(40):
            r = np.asarray(res(z, v, pc))
            J = np.asarray(jac(z, v, pc))
            if not (np.all(np.isfinite(r)) and np.all(np.isfinite(J))):
                return z, False  # left the model's domain (e.g. a film stretch below zero): not converged
            dz = np.linalg.lstsq(J, -r, rcond=None)[0]
            z = z + dz
            if not np.all(np.isfinite(z)):
                return z, False
            if np.max(np.abs(dz)) < 1e-12 * max(1.0, np.max(np.abs(z))):
                return z, True
        return z, False

    return solve


def grasp(g: Gripper, voltages: np.ndarray) -> GraspResult:
    m = g.finger.phi.shape[0]
    if m < 2:
        raise ValueError("a sticking fingertip needs at least two blocks per finger")
    voltages = np.asarray(voltages, dtype=float)
    path = follow(FINGER_ENERGY, jnp.zeros(m), voltages, (g.finger,))
    tip_fn = jax.jit(lambda t: tip_world(t, g))
    gaps = np.array([float(tip_fn(jnp.asarray(t))[0]) - g.object_half_width if ok else np.nan
                     for t, ok in zip(path.x, path.valid, strict=True)])
    K = len(voltages)
    theta = np.full((K, m), np.nan)
    tips = np.full((K, 2), np.nan)
    contact = np.zeros(K, dtype=bool)
    fn = np.zeros(K)
    ft = np.zeros(K)
    converged = bool(path.valid[0])
    separated = False
    k_touch = next((k for k in range(K) if path.valid[k] and gaps[k] <= 0), None)
    last_free = K if k_touch is None else k_touch
    for k in range(last_free):
        if path.valid[k]:
            theta[k] = path.x[k]
            tips[k] = np.asarray(tip_fn(jnp.asarray(path.x[k])))
        else:
            converged = False
    touch_v: float | None = None
    f_req = required_force(g)
    if k_touch is not None:
        touch_v, th_touch = _touch(g, voltages, path.x, k_touch, tip_fn)
        pc = np.array(tip_fn(jnp.asarray(th_touch)))
        pc[0] = g.object_half_width  # the face itself
        solve = _kkt_solver(g)
        z = np.concatenate([th_touch, np.zeros(2)])
        for k in range(k_touch, K):
            z, ok = solve(z, float(voltages[k]), pc)
            if not ok:  # no constrained equilibrium found: report it and give no numbers from here on
                converged = False
                fn[k:], ft[k:] = np.nan, np.nan
                contact[k:] = True
                break
            theta[k] = z[:m]
            tips[k] = pc
            contact[k] = True
            fn[k], ft[k] = z[m], z[m + 1]
            if z[m] < -1e-9 * f_req:  # below round-off of a zero force (touching at 0 V gives ~1e-16 N)
                separated = True
    F = float(fn[-1]) if contact[-1] else 0.0  # NaN where the last constrained solve failed
    return GraspResult(
        voltage=voltages,
        theta=theta,
        tip=tips,
        in_contact=contact,
        normal_force=fn,
        tangential_force=ft,
        touch_voltage=touch_v,
        grasp_force=F,
        required_force=f_req,
        reaches_required=bool(converged and F >= f_req and not separated),
        separated=separated,
        converged=converged,
        method="path following to contact; sticking-contact KKT Newton (multiplier = contact force)",
    )


def _touch(g: Gripper, voltages: np.ndarray, xs: np.ndarray, k_touch: int, tip_fn: Any) -> tuple[float, np.ndarray]:
    """The voltage and angles at which the fingertip reaches the face: bisected between the path's last free
    voltage and the first past the face (``k_touch``), each point a local solve from the free side."""
    if k_touch == 0:
        return float(voltages[0]), xs[0]

    def local(x: Array, v: float) -> Any:
        return jit_minimize(FINGER_ENERGY, x, (jnp.asarray(v, dtype=float), g.finger), LocalNewton())

    lo, hi, th_lo = float(voltages[k_touch - 1]), float(voltages[k_touch]), xs[k_touch - 1]
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        r = local(jnp.asarray(th_lo), mid)
        if not bool(r.converged):
            hi = mid
            continue
        if float(tip_fn(r.x)[0]) - g.object_half_width > 0:
            lo, th_lo = mid, np.asarray(r.x)
        else:
            hi = mid
        if hi - lo < 1e-9 * hi:
            break
    return lo, th_lo


def auto_base_x(finger: ch.Chain, beta: float, v_max: float, half_width: float) -> float:
    """|X| of the finger bases that puts the object's face at mid-stroke of the free fingertip."""
    from softbot.models.gripper import finger_frame

    m = finger.phi.shape[0]
    path = follow(FINGER_ENERGY, jnp.zeros(m), np.array([0.0, v_max]), (finger,))
    if not path.valid.all():
        raise ValueError("the free finger has no stable equilibrium over the voltage range")
    R = finger_frame(beta)
    xs = [float((R @ np.asarray(ch.points(jnp.asarray(t), finger)[0][-1]))[0]) for t in path.x]
    if xs[1] >= xs[0]:
        raise ValueError("the fingertip does not move toward the object as voltage rises; change base_angle")
    return half_width - 0.5 * (xs[0] + xs[1])
