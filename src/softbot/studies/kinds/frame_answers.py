"""What a frame robot's outputs are computed from (the outputs, with their units, are listed once in
``softbot.studies.kinds.registry.FRAME_OUTPUTS``): its modes, Rayleigh's quotient of its ``[rayleigh]`` model,
its static drive stiffness and its response to the drive, each analysis run once, when an output
first asks for it. ``sweep``, ``fit`` and the frame's sweep evaluators (``frame_outputs``) read the
frame's f1, f2, mode-1 symmetry and f_rayleigh here and nowhere else."""

from __future__ import annotations

from functools import cached_property
from typing import Any

import numpy as np

from softbot.errors import InputError


def frequencies_hz(model: Any, n_modes: int) -> tuple[np.ndarray, bool]:
    """The first ``n_modes`` natural frequencies (NaN where the frame has fewer) and whether mode 1
    is symmetric: the frame's modes, from this one place."""
    from softbot.analyses.modes import modes

    ms = modes(model, n=n_modes)
    f = np.full(n_modes, np.nan)
    f[: len(ms.frequencies_hz)] = ms.frequencies_hz
    return f, ms.symmetry[0] == "symmetric"


def f_rayleigh_hz(robot: Any, transverse: str | None = None) -> float:
    """Rayleigh's quotient of the robot's ``[rayleigh]`` model (its own transverse variant unless given)."""
    from softbot.models.rayleigh_arch import rayleigh

    return float(rayleigh(robot.rayleigh_model(transverse)).frequency_hz)


def static_parts(robot: Any) -> tuple[np.ndarray, np.ndarray, float]:
    """Reduced drive vector, reduced measure vector and the file's static stroke."""
    m = robot.model
    p = m.reduce_load(robot.drive_pattern())
    g_full = robot.measure_dof()
    if isinstance(g_full, int | np.integer):
        e = np.zeros(m.n_dof)
        e[int(g_full)] = 1.0
        g_full = e
    g = m.reduce_load(np.asarray(g_full, dtype=float))
    stroke = robot.static_stroke()
    if stroke is None:
        import scipy.linalg as sla

        stroke = abs(float(g @ sla.solve(m.Kr, robot.drive.force * p, assume_a="pos")))
    return p, g, float(stroke)


def vertex(f: np.ndarray, v: np.ndarray) -> tuple[float, float]:
    """The speed peak between grid points: the vertex of the parabola through the largest sample and
    its neighbours (at an end of the sweep, the end sample), so that targets on it vary smoothly."""
    i = int(np.argmax(v))
    if i == 0 or i == len(v) - 1:
        return float(f[i]), float(v[i])
    (f0, f1, f2), (y0, y1, y2) = f[i - 1 : i + 2], v[i - 1 : i + 2]
    den = (f0 - f1) * (f0 - f2) * (f1 - f2)
    a = (f2 * (y1 - y0) + f1 * (y0 - y2) + f0 * (y2 - y1)) / den
    b = (f2**2 * (y0 - y1) + f1**2 * (y2 - y0) + f0**2 * (y1 - y2)) / den
    c = y1 - a * f1**2 - b * f1
    if a >= 0:
        return float(f1), float(y1)
    fv = -b / (2 * a)
    return float(fv), float(a * fv**2 + b * fv + c)


class FrameAnswers:
    """One frame robot (``softbot.models.frame_robot.FrameRobot``) and its analyses, each run when an
    output first asks; an output the robot has no table for is None (no ``[rayleigh]``, no ``[drive]``)."""

    def __init__(self, robot: Any, n_modes: int = 2):
        self.robot = robot
        self.n_modes = max(1, int(n_modes))

    @cached_property
    def _modes(self) -> tuple[np.ndarray, bool]:
        f, sym = frequencies_hz(self.robot.model, self.n_modes)
        return f, sym

    def frequencies_hz(self) -> np.ndarray:
        return self._modes[0]

    def mode(self, j: int) -> float:
        f = self.frequencies_hz()
        if j > len(f) or not np.isfinite(f[j - 1]):
            raise InputError("--target", f"the frame has only {int(np.sum(np.isfinite(f)))} modes")
        return float(f[j - 1])

    def mode1_symmetric(self) -> bool:
        return bool(self._modes[1])

    def f_rayleigh(self, transverse: str | None = None) -> float | None:
        if self.robot.rayleigh is None and transverse is None:
            return None
        return f_rayleigh_hz(self.robot, transverse)

    @cached_property
    def _response(self) -> Any:
        from softbot.analyses.frame_response import response

        return None if self.robot.drive is None else response(self.robot, self.robot.freq)

    def response(self, name: str) -> Any:
        loc = self._response
        return None if loc is None else getattr(loc, name)

    def vertex(self) -> tuple[float, float]:
        self.robot.need_drive()
        loc = self._response
        return vertex(loc.freq_hz, loc.speed_m_s)

    @cached_property
    def _static(self) -> tuple[float, float] | None:
        """(drive force for the static stroke, drive stiffness), from the reduced stiffness."""
        import scipy.linalg as sla

        if self.robot.drive is None:
            return None
        pv, gv, stroke = static_parts(self.robot)
        delta = float(gv @ sla.solve(self.robot.model.Kr, pv, assume_a="pos"))
        if delta == 0:
            raise InputError("drive", "the drive does not move the measured DOF statically")
        k = 1.0 / abs(delta)
        return stroke * k, k

    def drive_force(self) -> float | None:
        s = self._static
        return None if s is None else s[0]

    def drive_stiffness(self) -> float | None:
        s = self._static
        return None if s is None else s[1]

    def modal_mass(self) -> float | None:
        k = self.drive_stiffness()
        if k is None:
            return None
        f1 = self.mode(1)
        return k / (2 * np.pi * f1) ** 2
