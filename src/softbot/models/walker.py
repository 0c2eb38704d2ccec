"""Walking robots in SI: a frame model with an actuator, feet and a drive (``WalkingRobot``).

A walking robot file is a frame robot file (``kind = "frame"``) with ``[[actuators]]``, ``[[feet]]``
and a ``[walk]`` table, read by ``softbot.robotfile.walker``. Models describe, analyses compute:
``softbot.analyses.gait`` makes the robot walk.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from softbot.laws.contact import ContactLaw
from softbot.laws.waveforms import Waveform
from softbot.models.frame import FrameModel


@dataclass(frozen=True)
class Foot:
    node: str
    friction_name: str
    mu: tuple[float, float, float, float]  # static fwd, static bwd, kinetic fwd, kinetic bwd
    source: str


@dataclass(frozen=True)
class WalkSettings:
    """The walking engine's settings: counts, and the normal contact law as a value (one restitution,
    one stiffness, for every foot: ``softbot.laws.contact``)."""

    elastic_modes: int
    contact: ContactLaw
    cycles: int
    measure_cycles: int
    steps_per_cycle: int


@dataclass(frozen=True)
class WalkingRobot:
    """A walking robot in SI: what ``softbot.analyses.gait`` needs, nothing computed yet."""

    name: str
    model: FrameModel
    drive_vector: np.ndarray  # (n_dof,) load per unit amplitude
    amplitude: float
    amplitude_unit: str  # "V" or "N"
    frequency: float
    waveform: Waveform  # the drive's unit waveform (softbot.laws.waveforms)
    feet: tuple[Foot, ...]
    settings: WalkSettings
    jump_height: float
    patch: dict[str, Any] | None  # the piezo patch's constants (validity: field vs coercive field)

    @property
    def foot_indices(self) -> list[int]:
        """Node indices of the feet, in the order of ``feet``."""
        return [self.model.node_index(f.node) for f in self.feet]

    @property
    def ground_y(self) -> float:
        """Height of the ground: the feet's (they all stand on it at rest)."""
        return float(min(self.model.xy[i, 1] for i in self.foot_indices))
