"""A frame robot in SI: the assembled frame, its drive and measure, the analysis settings and, where
the file has one, the reduced (Rayleigh) model — what ``softbot.analyses.frame_response`` and
``softbot.analyses.modes`` need, nothing computed yet.

The robot file's ``[drive]``, ``[analysis]`` and ``[rayleigh]`` tables are read by
``softbot.robotfile.frame_robot`` (``load``), which gives every field here its SI value.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from softbot.errors import InputError
from softbot.models.frame import FrameModel
from softbot.models.rayleigh_arch import RayleighArch


@dataclass(frozen=True)
class FrameDrive:
    """The actuator driving the frame and the displacement it is measured by (SI)."""

    pattern: np.ndarray  # (n_dof,) load of a unit drive (N): a force pair or a nodal force
    measure: int | np.ndarray  # measured DOF index, or g with g·u = change of distance a–b
    static_stroke: float | None  # m: the drive amplitude is set so the static measure is this ...
    force: float | None  # N: ... or the drive amplitude itself
    waveform: str  # "sine" or "square"
    harmonics: int


@dataclass(frozen=True)
class FrameRobot:
    name: str
    model: FrameModel
    drive: FrameDrive | None
    freq: np.ndarray  # Hz, the file's default sweep ([analysis] freq)
    n_modes: int  # modes in the harmonic solver's Ritz basis
    rayleigh: RayleighArch | None = None
    # the document's [parameters] reader, for callers that report the file's parameters; nothing here uses it
    q: Any = None

    def rayleigh_model(self, transverse: str | None = None) -> RayleighArch:
        """The robot's ``[rayleigh]`` reduced model, with another transverse-stiffness variant if given."""
        if self.rayleigh is None:
            raise InputError("--method rayleigh", "this robot file has no [rayleigh] table (the reduced model)")
        return self.rayleigh if transverse is None else replace(self.rayleigh, transverse=transverse)

    def need_drive(self) -> FrameDrive:
        if self.drive is None:
            raise InputError("drive", "this robot file has no [drive] table (needed for a response)")
        return self.drive

    def drive_pattern(self) -> np.ndarray:
        """Load vector of a unit drive (N): the actuator's force pair or nodal force."""
        return self.need_drive().pattern

    def measure_dof(self) -> int | np.ndarray:
        """The measured DOF index, or (``between``) the vector g with g·u = change of distance a–b."""
        return self.need_drive().measure

    def static_stroke(self) -> float | None:
        return self.need_drive().static_stroke

    def frequencies(self) -> np.ndarray:
        """The file's default frequency sweep (Hz)."""
        return self.freq
