"""What ``sweep`` and ``fit`` compute for a robot file of kind ``chain`` (softbot.robotfile.chain):
the chain's shape at the end of its voltage ramp and, for a file with ``[gripper]``/``[object]``
tables, the grasp of identical such fingers.

A sweep point sets ``voltage`` to one value V; an equilibrium of the chain depends on the path (the
pull-in of a block is a fold), so V is reached from 0 V along a ramp of steps of at most
``MAX_STEP_V``, as ``softbot chain`` follows its ramp, and the state at V is recorded.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from softbot.analyses.bending import BendResult, sweep_chain
from softbot.analyses.grasp import GraspResult, auto_base_x, grasp
from softbot.errors import InputError
from softbot.models.gripper import Gripper
from softbot.robotfile.chain import ChainInputs, GripperInputs, build_chain, make_finger, read_chain, read_gripper

MAX_STEP_V = 100.0  # continuation step toward a single voltage (the CLI's default ramp step, 0.1 kV)


def gripper_of(gi: GripperInputs) -> Gripper:
    """The gripper model of checked inputs; base_gap = auto puts the object's face at the middle of
    the free fingertip's stroke over the ramp (softbot.analyses.grasp.auto_base_x)."""
    finger = make_finger(gi.finger, gi.base_angle)
    base_x = gi.base_x
    if base_x is None:
        try:
            base_x = auto_base_x(finger, gi.base_angle, float(gi.finger.voltages[-1]), gi.object_half_width)
        except ValueError as exc:
            raise InputError(gi.base_gap_field, str(exc)) from None
    return Gripper(finger=finger, n_fingers=gi.n_fingers, base_angle=gi.base_angle, base_x=base_x,
                   object_half_width=gi.object_half_width, object_mass=gi.object_mass, friction=gi.friction)


def path_to(voltages: np.ndarray) -> np.ndarray:
    """The ramp itself, or for a single voltage V a ramp 0 → V in steps of at most MAX_STEP_V."""
    if voltages.size > 1 or voltages[0] == 0:
        return voltages
    n = max(1, math.ceil(float(voltages[0]) / MAX_STEP_V))
    return np.linspace(0.0, float(voltages[0]), n + 1)


def chain_state(c: ChainInputs) -> BendResult:
    return sweep_chain(build_chain(c), path_to(c.voltages), c.load, c.force)


def _is_gripper(doc: dict[str, Any]) -> bool:
    return "gripper" in doc or "object" in doc


def _grasp(doc: dict[str, Any]) -> tuple[Gripper, GraspResult]:
    gi = read_gripper(doc, {})
    g = gripper_of(gi)
    return g, grasp(g, path_to(gi.finger.voltages))


def fit_outputs(doc: dict[str, Any]) -> dict[str, float]:
    """SI outputs at the end of the ramp (``fit``'s ``chain.<name>`` targets): ``theta<j>`` and
    ``total_theta`` (rad), ``tip_x``, ``tip_y``, ``tip_z`` (m); a gripper: ``grasp_force`` (N, per
    finger), ``touch_voltage`` (V)."""
    if _is_gripper(doc):
        _, r = _grasp(doc)
        return {"grasp_force": float(r.grasp_force),
                "touch_voltage": float("nan") if r.touch_voltage is None else float(r.touch_voltage)}
    s = chain_state(read_chain(doc))
    theta, tip = np.asarray(s.theta[-1], dtype=float), np.asarray(s.tip_position[-1], dtype=float)
    out = {f"theta{j + 1}": float(t) for j, t in enumerate(theta)}
    out.update(total_theta=float(np.sum(theta)), tip_x=float(tip[0]), tip_y=float(tip[1]), tip_z=float(tip[2]))
    return out


def sweep_outputs(doc: dict[str, Any]) -> dict[str, float | bool]:
    """One point's outputs: the chain's angles (deg) and tip (mm) at the end of its ramp, whether the
    whole path converged and stayed stable, and the film flags there; a gripper's grasp force (N per
    finger), touch voltage (kV) and whether it holds the object."""
    if _is_gripper(doc):
        g, gr = _grasp(doc)
        return {
            "grasp_force_n": float(gr.grasp_force),
            "required_force_n": float(gr.required_force),
            "touch_voltage_kv": float("nan") if gr.touch_voltage is None else gr.touch_voltage / 1e3,
            "reaches_required": bool(gr.reaches_required),
            "converged": bool(gr.converged),
        }
    r = chain_state(read_chain(doc))
    theta_deg = np.degrees(np.asarray(r.theta[-1], dtype=float))
    tip = 1e3 * np.asarray(r.tip_position[-1], dtype=float)
    out: dict[str, float | bool] = {f"theta{j + 1}_deg": float(t) for j, t in enumerate(theta_deg)}
    out.update(
        total_theta_deg=float(np.sum(theta_deg)), tip_x_mm=float(tip[0]), tip_y_mm=float(tip[1]),
        tip_z_mm=float(tip[2]), converged=bool(np.all(r.converged)), stable=bool(np.all(r.stable)),
        above_breakdown=bool(np.any(r.above_breakdown[-1])), slack=bool(np.any(r.slack[-1])),
    )
    return out
