"""What the robot kinds ``chain`` and ``gripper`` (a chain file with ``[gripper]``/``[object]``
tables; softbot.robotfile.chain) compute their outputs from: the chain's shape at the end of its
voltage ramp, the grasp of identical such fingers. The outputs themselves, with their units, are
listed once in ``softbot.studies.kinds.registry``.

A sweep point sets ``voltage`` to one value V; an equilibrium of the chain depends on the path (the
pull-in of a block is a fold), so V is reached from 0 V along a ramp of steps of at most
``MAX_STEP_V``, as ``softbot chain`` follows its ramp, and the state at V is recorded.
"""

from __future__ import annotations

from functools import cached_property

import numpy as np

from softbot.analyses.bending import BendResult, path_to, sweep_chain
from softbot.analyses.grasp import GraspResult, auto_base_x, grasp
from softbot.errors import InputError
from softbot.models.gripper import Gripper
from softbot.robotfile.chain import ChainInputs, GripperInputs, build_chain, make_finger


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


def chain_state(c: ChainInputs) -> BendResult:
    return sweep_chain(build_chain(c), path_to(c.voltages), c.load, c.force)


class ChainAnswers:
    """A chain's state at the end of its ramp, solved when an output first asks (its outputs:
    ``softbot.studies.kinds.registry.CHAIN_OUTPUTS``)."""

    def __init__(self, inputs: ChainInputs):
        self.inputs = inputs

    @cached_property
    def state(self) -> BendResult:
        return chain_state(self.inputs)

    def theta_deg(self) -> np.ndarray:
        return np.degrees(np.asarray(self.state.theta[-1], dtype=float))

    def total_theta_deg(self) -> float:
        return float(np.sum(self.theta_deg()))

    def tip_mm(self, axis: int) -> float:
        return float(1e3 * np.asarray(self.state.tip_position[-1], dtype=float)[axis])

    def converged(self) -> bool:
        return bool(np.all(self.state.converged))

    def stable(self) -> bool:
        return bool(np.all(self.state.stable))

    def above_breakdown(self) -> bool:
        return bool(np.any(self.state.above_breakdown[-1]))

    def slack(self) -> bool:
        return bool(np.any(self.state.slack[-1]))


class GripperAnswers:
    """A gripper's grasp along its fingers' ramp (its outputs: ``softbot.studies.kinds.registry.GRIPPER_OUTPUTS``)."""

    def __init__(self, inputs: GripperInputs):
        self.inputs = inputs

    @cached_property
    def grasp(self) -> GraspResult:
        return grasp(gripper_of(self.inputs), path_to(self.inputs.finger.voltages))

    def touch_voltage_kv(self) -> float:
        v = self.grasp.touch_voltage
        return float("nan") if v is None else float(v) / 1e3
