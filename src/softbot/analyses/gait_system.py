"""A walking robot made ready for the walking engine: its modal reduction, contact and centre-of-mass
rows, its stance under gravity (``Prepared``, ``prepare``), and the engine's systems built from it, one
or many stacked along a batch axis (``system``, ``batch_system``)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from softbot.analyses import walking as wk
from softbot.analyses.modal_reduction import ReducedFrame, reduce
from softbot.laws.friction import DirectionalFriction
from softbot.models.walker import WalkingRobot
from softbot.units import G


@dataclass(frozen=True)
class Prepared:
    """A robot's reduced model and the pieces of its walking system that do not depend on the drive."""

    robot: WalkingRobot
    reduced: ReducedFrame
    K: np.ndarray
    C_modal: np.ndarray
    f0: np.ndarray
    b: np.ndarray
    Wn: np.ndarray
    Wt: np.ndarray
    gap0: np.ndarray
    xt0: np.ndarray
    com: np.ndarray  # (2, n) rows: centre-of-mass x, y
    friction: DirectionalFriction
    q0: np.ndarray  # the stance under gravity (softbot.analyses.gait_system._rest)
    hold_ok: bool  # every foot holds at rest without slipping
    contact: wk.ContactLaw  # the feet's normal law, its numbers per foot (NumPy)
    drive: wk.Waveform


def prepare(robot: WalkingRobot, n_elastic: int | None = None) -> Prepared:
    m = robot.model
    n_el = robot.settings.elastic_modes if n_elastic is None else n_elastic
    feet_idx = robot.foot_indices
    corr = []
    for i in feet_idx:
        for c in (0, 1):
            e = np.zeros(m.n_dof)
            e[3 * i + c] = 1.0
            corr.append(e)
    corr.append(robot.drive_vector)
    red = reduce(m, n_el, corr)
    ey = np.zeros(m.n_dof)
    ey[1::3] = 1.0
    ex = np.zeros(m.n_dof)
    ex[0::3] = 1.0
    f_grav = -G * (m.M @ ey)
    Wt = np.stack([red.basis[3 * i] for i in feet_idx])
    Wn = np.stack([red.basis[3 * i + 1] for i in feet_idx])
    gap0 = np.array([float(m.xy[i, 1]) - robot.ground_y for i in feet_idx])
    xt0 = np.array([float(m.xy[i, 0]) for i in feet_idx])
    mt = m.total_mass
    com = np.stack([(ex @ (m.M @ red.basis)) / mt, (ey @ (m.M @ red.basis)) / mt])
    mu = np.array([f.mu for f in robot.feet])
    fr = DirectionalFriction(
        mu_static_forward=jnp.asarray(mu[:, 0]), mu_static_backward=jnp.asarray(mu[:, 1]),
        mu_kinetic_forward=jnp.asarray(mu[:, 2]), mu_kinetic_backward=jnp.asarray(mu[:, 3]),
    )
    K = np.diag(red.omega**2)
    f0 = red.project(f_grav)
    q0, lam, slipped = _rest(K, f0, Wn, Wt, mu[:, :2])
    nc = len(feet_idx)
    hold_ok = bool(np.all(lam[:nc] >= 0) and not slipped.any())
    # the robot's law holds one number for all feet; the engine's, one per contact
    contact = jax.tree_util.tree_map(lambda x: np.full(nc, float(x)), robot.settings.contact)
    return Prepared(
        robot=robot, reduced=red, K=K, C_modal=red.damping_matrix(), f0=f0, b=red.project(robot.drive_vector),
        Wn=Wn, Wt=Wt, gap0=gap0, xt0=xt0, com=com, friction=fr, q0=q0, hold_ok=hold_ok, contact=contact,
        drive=robot.waveform,
    )


def _rest(K: np.ndarray, f0: np.ndarray, Wn: np.ndarray, Wt: np.ndarray,
          mu: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The robot standing under its own weight: K q = f0 + Wnᵀ λn + Wtᵀ λt with every foot on the
    ground (Wn q = 0) and each foot either held (Wt q = 0) or, where holding would need more than
    its static friction, slipping with λt at the limit (the weight applied slowly: a foot that
    slips stops where its friction holds). Active-set iteration; least squares for an
    indeterminate stance. Returns (q, λ = [λn, λt], slipping)."""
    nc, n = Wn.shape
    slip = np.zeros(nc, bool)
    sign = np.zeros(nc)
    for _ in range(2 * nc + 1):
        rows = [Wn] + [Wt[~slip]]
        W = np.concatenate(rows)
        # slipping feet: λt_i = sign_i mu_i λn_i enters the balance as a column on λn_i
        Wn_eff = Wn.copy()
        if mu is not None:
            for i in np.flatnonzero(slip):
                m_i = mu[i, 0] if sign[i] < 0 else mu[i, 1]
                Wn_eff[i] = Wn[i] + sign[i] * m_i * Wt[i]
        cols = np.concatenate([Wn_eff, Wt[~slip]])
        c = W.shape[0]
        A = np.block([[K, -cols.T], [W, np.zeros((c, c))]])
        sol = np.linalg.lstsq(A, np.concatenate([f0, np.zeros(c)]), rcond=None)[0]
        q, lam_n = sol[:n], sol[n:n + nc]
        lam_t = np.zeros(nc)
        lam_t[~slip] = sol[n + nc:]
        for i in np.flatnonzero(slip):
            m_i = mu[i, 0] if sign[i] < 0 else mu[i, 1]  # type: ignore[index]
            lam_t[i] = sign[i] * m_i * lam_n[i]
        if mu is None:
            break
        # a held foot pushed forward is held back by at most mu_s,forward N (and vice versa)
        over = (~slip) & ((lam_t < -mu[:, 0] * lam_n - 1e-12) | (lam_t > mu[:, 1] * lam_n + 1e-12))
        if not over.any():
            break
        k = int(np.flatnonzero(over)[0])
        slip[k] = True
        sign[k] = np.sign(lam_t[k])
    return q, np.concatenate([lam_n, lam_t]), slip


def damping_at(p: Prepared, frequency: float) -> np.ndarray:
    """Modal damping plus the frame's dashpots at the drive frequency (Kelvin–Voigt laws of f)."""
    C = p.C_modal.copy()
    for dp, pat in zip(p.robot.model.dashpots, p.reduced.dashpot_patterns, strict=True):
        C = C + float(dp.coefficient(np.asarray([frequency]))[0]) * pat
    return C


def _leaves(p: Prepared, frequency: float, amplitude: float) -> dict[str, Any]:
    """The numeric parts of one walking system (NumPy), diagonal where the frame has no dashpots."""
    n = p.K.shape[0]
    C = damping_at(p, frequency)
    diagonal = not np.any(C - np.diag(np.diag(C)))  # no dashpots: the modal structure stays diagonal
    M, K = (np.ones(n), np.diag(p.K)) if diagonal else (np.eye(n), p.K)
    fr = p.friction
    return {
        "M": M, "C": np.diag(C) if diagonal else C, "K": K, "f0": p.f0, "b": p.b, "amplitude": float(amplitude),
        "omega": 2 * math.pi * frequency, "Wn": p.Wn, "Wt": p.Wt, "gap0": p.gap0,
        "friction": (fr.mu_static_forward, fr.mu_static_backward, fr.mu_kinetic_forward, fr.mu_kinetic_backward),
        "contact": p.contact,
    }


def _assemble(leaves: dict[str, Any], drive: wk.Waveform) -> wk.WalkingSystem:
    f = leaves.pop("friction")
    contact = jax.tree_util.tree_map(jnp.asarray, leaves.pop("contact"))
    return wk.WalkingSystem(
        **{k: jnp.asarray(v) for k, v in leaves.items()},
        friction=DirectionalFriction(*(jnp.asarray(x) for x in f)), contact=contact, drive=drive,
    )


def system(p: Prepared, frequency: float, amplitude: float) -> wk.WalkingSystem:
    return _assemble(_leaves(p, frequency, amplitude), p.drive)


def batch_system(items: list[tuple[Prepared, float, float]]) -> wk.WalkingSystem:
    """Many walking systems stacked along a leading axis (built in NumPy, one transfer per leaf);
    they must share the engine's static settings (drive waveform, contact law) and sizes."""
    parts = [_leaves(p, f, a) for p, f, a in items]
    p0 = items[0][0]
    for p, _, _ in items:
        if (p.drive, type(p.contact)) != (p0.drive, type(p0.contact)):
            raise ValueError("batched walking systems need the same waveform and contact law")
    stacked: dict[str, Any] = {
        k: np.stack([np.asarray(x[k], float) for x in parts]) for k in parts[0] if k not in ("friction", "contact")
    }
    stacked["friction"] = tuple(np.stack([np.asarray(x["friction"][i]) for x in parts]) for i in range(4))
    stacked["contact"] = jax.tree_util.tree_map(lambda *xs: np.stack([np.asarray(x, float) for x in xs]),
                                                *(x["contact"] for x in parts))
    return _assemble(stacked, p0.drive)


def natural_frequencies_hz(p: Prepared) -> np.ndarray:
    """The free frame's elastic frequencies kept in the reduced model."""
    return p.reduced.full_omega / (2 * math.pi)
