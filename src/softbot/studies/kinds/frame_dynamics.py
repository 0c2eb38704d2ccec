"""``softbot modes`` and ``softbot response``'s robot-level entries: a frame robot (its SI model, read by
``softbot.robotfile.frame_robot``) -> its natural frequencies (``modes``, ``rayleigh``) or its frequency
response with the lowest modes' shares of the stroke (``response``), each one ``Result`` that the
commands and ``softbot serve`` print alike."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from softbot.models.frame_robot import FrameRobot
from softbot.results import Flag, json_ready
from softbot.studies.kinds.answer import Answer


def modes(robot: FrameRobot, n: int = 5) -> Any:
    """The frame's ``n`` lowest modes (softbot.analyses.modes), flagged for the sag under its own weight
    and payload; a free frame (a walker on its feet) gets its rigid-body modes and ``n`` elastic ones. A
    supported frame that still moves is a mechanism (MechanismError)."""
    from softbot.analyses.frame_envelope import gravity_flags
    from softbot.analyses.modal_reduction import is_free
    from softbot.analyses.modes import MechanismError, free_modes
    from softbot.analyses.modes import modes as modes_of

    try:
        res = modes_of(robot.model, n=n)
    except MechanismError:
        if not is_free(robot.model):
            raise
        return free_modes(robot.model, n=n)
    return dataclasses.replace(res, flags=res.flags + gravity_flags(robot.model))  # the payload it carries


def rayleigh(robot: FrameRobot) -> Any:
    """One frequency by Rayleigh's method: the robot's ``[rayleigh]`` reduced model's (with its sub-system
    energies and the Castigliano bound check), or, for a robot without one, Rayleigh's quotient of the
    frame's static deflection under its drive (an upper bound of the FEM fundamental)."""
    if robot.rayleigh is None:
        from softbot.analyses.modes import static_deflection_rayleigh

        return static_deflection_rayleigh(robot.model, robot.drive_pattern() if robot.drive is not None else None)
    from softbot.models.rayleigh_arch import rayleigh as rayleigh_of

    return rayleigh_of(robot.rayleigh_model())


@dataclass(frozen=True)
class ResponseAnswer(Answer):
    """The frame's locomotion response over a frequency grid (``locomotion``: stroke, speed v = dx f, its
    peak) and the lowest modes' frequency, symmetry and static share of the stroke (``modes``)."""

    locomotion: Any
    modes: tuple[dict[str, Any], ...]
    name: str = ""
    inner: ClassVar[str] = "locomotion"

    @property
    def flags(self) -> tuple[Flag, ...]:
        return tuple(self.locomotion.flags)

    def to_json(self) -> dict[str, Any]:
        """The command's JSON: the response's, with ``modes``."""
        return {**self.locomotion.to_json(), "modes": json_ready(list(self.modes))}


def response(robot: FrameRobot, freq: np.ndarray | None = None, waveform: str | None = None,
             method: str = "modal", n_modes: int = 4) -> ResponseAnswer:
    """The frame robot's response at ``freq`` (default: its file's grid), driven with ``waveform``
    (default: its file's), by modal superposition or the ``direct`` solve."""
    from softbot.analyses.frame_response import modal_contributions
    from softbot.analyses.frame_response import response as response_of

    grid = robot.frequencies() if freq is None else freq
    loc = response_of(robot, grid, waveform=waveform, method=method)
    return ResponseAnswer(locomotion=loc, modes=tuple(modal_contributions(robot, n=n_modes)), name=robot.name)


__all__ = ["ResponseAnswer", "modes", "rayleigh", "response"]
