"""``softbot grasp``'s robot-level entry: a gripper of DEA/NiTi-block fingers (Atia et al. 2024, Sec. 4.3)
closing on its object up the voltage ramp, the answer held against its fingers' block envelopes and the
stated friction's plausibility (``grasp``), as one ``Result`` the command, ``softbot serve`` and Python
users get alike."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from softbot import validity
from softbot.analyses.block_envelope import block_flags
from softbot.analyses.grasp import GraspResult
from softbot.analyses.grasp import grasp as grasp_of
from softbot.models.gripper import Gripper
from softbot.results import Flag, header, json_ready
from softbot.robotfile.chain import GripperInputs
from softbot.studies.kinds.answer import Answer
from softbot.units import G

MODEL = "two-finger grasp (Atia et al. 2024, Section 4.3), sticking fingertip contact"


@dataclass(frozen=True)
class GraspAnswer(Answer):
    """The grasp along the ramp (``grasp``, SI), the gripper it was solved on, and the flags of its
    fingers' blocks (film field, NiTi strain, caps) and of the stated friction."""

    inputs: GripperInputs
    gripper: Gripper
    grasp: GraspResult
    flags: tuple[Flag, ...]
    model: str = MODEL
    inner: ClassVar[str] = "grasp"

    def to_json(self) -> dict[str, Any]:
        """The command's JSON (the names and units ``softbot grasp --json`` has always had)."""
        r, g = self.grasp, self.gripper
        return {**header(self), **json_ready({
            "model": self.model, "converged": r.converged, "stable": r.converged, "base_gap_mm": 2e3 * g.base_x,
            "base_angle_deg": float(np.degrees(g.base_angle)),
            "touch_voltage_kV": None if r.touch_voltage is None else r.touch_voltage / 1e3,
            "instability_voltage_kV": None, "voltage_kV": r.voltage / 1e3, "theta_deg": np.degrees(r.theta),
            "tip_position_mm": r.tip * 1e3, "in_contact": r.in_contact, "grasp_force_curve_N": r.normal_force,
            "tangential_force_N": r.tangential_force, "grasp_force_N": r.grasp_force,
            "required_force_N": r.required_force, "reaches_required": r.reaches_required, "separated": r.separated,
        })}


def grasp(inputs: GripperInputs) -> GraspAnswer:
    """The gripper of ``inputs`` closing up its ramp, and every flag its answer rests on."""
    from softbot.studies.kinds.chain_outputs import gripper_of

    g = gripper_of(inputs)
    r = grasp_of(g, inputs.finger.voltages)
    flags = block_flags(inputs.finger.values, r.voltage, g.object_mass * G / g.n_fingers, r.theta)
    flags += validity.BLOCKS.check({"friction": g.friction}, {"friction": "--friction"})
    return GraspAnswer(inputs=inputs, gripper=g, grasp=r, flags=flags)
