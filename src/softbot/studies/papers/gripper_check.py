"""Does the paper's gripper hold its object, and which unstated assumption decides it?

The paper's experiment (Section 4.3, Figs. 12–16): two fingers of two ID-36 blocks pick up an 8 g object
and hold it for about 30 s. softbot's grasp model (``analyses.grasp``) needs three set-up values the
paper does not state: the finger bases' inward tilt β, their gap, and the fingertip–object friction μ
(``models.gripper`` gives the defaults and why). The grasp holds where the per-finger normal force at
the top of the ramp, F_gr, reaches F_req = m g/(N_f μ) (Eq. 44).

``verdict`` reports F_gr, F_req and the margin F_gr/F_req − 1 at the defaults, then each assumption's
range of holding with the other two at their defaults:

* friction: F_gr does not depend on μ, so the grasp holds for μ ≥ m g/(N_f F_gr), exactly;
* base gap: closer bases touch earlier and press harder. The largest gap that holds is found by
  bisection; the smallest considered is the gap at which the tips already touch at 0 V (the paper's
  flowchart, Fig. 13a, starts out of contact);
* base tilt: with the default gap rule (the object's face at mid-stroke of the free fingertip), β is
  scanned and the ends of the holding interval bisected.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import jax.numpy as jnp
import numpy as np

from softbot.analyses.equilibrium import follow
from softbot.analyses.grasp import FINGER_ENERGY, GraspResult, auto_base_x, grasp
from softbot.components import dea_block as blk
from softbot.models import chain as ch
from softbot.models.gripper import Gripper, finger_frame, make_finger
from softbot.robotfile.chain import design_blocks

# The paper's demonstration and softbot's stated choices for what it leaves unstated (models.gripper).
PAPER_IDS = (36, 36)
OBJECT_MASS = 8e-3  # kg, stated
N_FINGERS = 2  # stated
OBJECT_WIDTH = 20e-3  # m, inferred: an 8 g object of ≈ 1 g/cm³ is a 2 cm cube
BASE_ANGLE = float(np.radians(45.0))  # inferred from photos
FRICTION = 0.5  # inferred: polymer on polymer
V_MAX = 2.8e3  # V, the paper's largest voltage
RAMP = np.arange(0.0, V_MAX + 1.0, 100.0)


def paper_gripper(
    overrides: dict[str, float] | None = None,
    base_angle: float = BASE_ANGLE,
    base_x: float | None = None,
    friction: float = FRICTION,
) -> Gripper:
    """The paper's gripper; ``base_x`` (half the base gap) None places the face at mid-stroke (auto)."""
    blocks = [blk.make_block({**(overrides or {}), **b}) for b in design_blocks(list(PAPER_IDS))]
    finger = make_finger(blocks, base_angle)
    bx = auto_base_x(finger, base_angle, V_MAX, OBJECT_WIDTH / 2) if base_x is None else base_x
    return Gripper(finger=finger, n_fingers=N_FINGERS, base_angle=base_angle, base_x=bx,
                   object_half_width=OBJECT_WIDTH / 2, object_mass=OBJECT_MASS, friction=friction)


def free_tip_x(g: Gripper, voltages: np.ndarray) -> np.ndarray:
    """World X of the free (untouching) fingertip relative to its base, along a voltage ramp."""
    m = g.finger.phi.shape[0]
    path = follow(FINGER_ENERGY, jnp.zeros(m), np.asarray(voltages, dtype=float), (g.finger,))
    R = finger_frame(g.base_angle)
    return np.array([float((R @ np.asarray(ch.points(jnp.asarray(t), g.finger)[0][-1]))[0]) if ok else np.nan
                     for t, ok in zip(path.x, path.valid, strict=True)])


def _force(g: Gripper) -> float:
    r = grasp(g, RAMP)
    return r.grasp_force if r.converged and not r.separated else float("nan")


def _with(g: Gripper, **kw: float) -> Gripper:
    return replace(g, **kw)


@dataclass(frozen=True)
class GripperVerdict:
    result: GraspResult  # at the defaults
    base_gap: float  # m, the default (auto) gap
    grasp_force: float  # N per finger at V_MAX
    required_force: float  # N
    margin: float  # F_gr / F_req − 1
    holds: bool
    friction_min: float  # holds for μ ≥ this
    base_gap_range: tuple[float, float]  # m: from tips touching at 0 V to the largest gap that holds
    base_angle_range: tuple[float, float] | None  # rad, with the auto gap; None if it holds nowhere scanned
    base_angle_scan: tuple[np.ndarray, np.ndarray]  # (β rad, F_gr N) of the scan


def _bisect(f, lo: float, hi: float, tol: float) -> float:
    """Boundary between f(lo) True and f(hi) False."""
    while abs(hi - lo) > tol:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if f(mid) else (lo, mid)
    return lo


def verdict(
    overrides: dict[str, float] | None = None,
    gap_tol: float = 0.1e-3,
    angle_step_deg: float = 5.0,
    angle_tol_deg: float = 0.5,
    scan_angles: bool = True,
) -> GripperVerdict:
    g = paper_gripper(overrides)
    r = grasp(g, RAMP)
    F = r.grasp_force if r.converged and not r.separated else float("nan")
    f_req = r.required_force
    holds = bool(np.isfinite(F) and F >= f_req)
    mu_min = OBJECT_MASS * blk.G / (N_FINGERS * F) if np.isfinite(F) and F > 0 else float("inf")

    # base gap: touching at 0 V (x0) and at V_MAX (x1) bound the gaps at which contact happens on the ramp
    x0, x1 = free_tip_x(g, np.array([0.0, V_MAX]))
    bx_touch0 = g.object_half_width - x0  # tips touch at 0 V
    bx_touch_end = g.object_half_width - x1  # tips touch only at V_MAX: F_gr = 0

    def holds_at_gap(bx: float) -> bool:
        return bool(_force(_with(g, base_x=bx)) >= f_req)

    # holding is checked at the closest gap considered (touching at 0 V); the largest holding gap is then
    # bisected between a gap that holds and one that does not (the default, or touching only at V_MAX)
    nan = float("nan")
    if holds:
        bx_max = _bisect(holds_at_gap, g.base_x, bx_touch_end, gap_tol / 2)
        gap_range = (2 * bx_touch0 if holds_at_gap(bx_touch0) else nan, 2 * bx_max)
    elif holds_at_gap(bx_touch0):
        gap_range = (2 * bx_touch0, 2 * _bisect(holds_at_gap, bx_touch0, g.base_x, gap_tol / 2))
    else:
        gap_range = (nan, nan)

    betas = np.radians(np.arange(angle_step_deg, 90.0 - 1e-9, angle_step_deg)) if scan_angles else np.array([])

    def force_at_angle(b: float) -> float:
        try:
            return _force(paper_gripper(overrides, base_angle=b))
        except ValueError:  # the free tip does not move toward the object at this tilt
            return float("nan")

    forces = np.array([force_at_angle(float(b)) for b in betas])
    ok = np.isfinite(forces) & (forces >= f_req)
    angle_range: tuple[float, float] | None = None
    if ok.any():
        i0, i1 = int(np.argmax(ok)), len(ok) - 1 - int(np.argmax(ok[::-1]))
        tol = np.radians(angle_tol_deg)

        def holds_at_angle(b: float) -> bool:
            f = force_at_angle(b)
            return bool(np.isfinite(f) and f >= f_req)

        lo = betas[i0] if i0 == 0 else _bisect(holds_at_angle, betas[i0], betas[i0 - 1], tol)
        hi = betas[i1] if i1 == len(betas) - 1 else _bisect(holds_at_angle, betas[i1], betas[i1 + 1], tol)
        angle_range = (float(lo), float(hi))
    return GripperVerdict(result=r, base_gap=2 * g.base_x, grasp_force=F, required_force=f_req,
                          margin=F / f_req - 1 if np.isfinite(F) else float("nan"), holds=holds,
                          friction_min=mu_min, base_gap_range=gap_range, base_angle_range=angle_range,
                          base_angle_scan=(betas, forces))
