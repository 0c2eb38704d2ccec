"""The robot kind ``frame``: a frame file (softbot.models.frame_spec) plus its drive.

Besides the frame itself a robot file has::

    [drive]
    between = ["D", "D2"]        # a force pair pushing the two nodes apart (an actuator such as a DEA)
    # node = "D", direction = "x"  # or a single nodal force
    static_stroke = "1 mm"       # drive amplitude chosen so the static displacement at `measure` is this
    measure = { node = "D", direction = "x" }
    waveform = "sine"            # or "square" (odd harmonics of the on/off drive)
    harmonics = 25

    [analysis]
    freq = "5:30:0.1 Hz"         # default sweep of `softbot response`
    n_modes = 20                 # modes in the harmonic solver's Ritz basis

``sweep_outputs(doc)`` returns ``f1_hz``, ``f2_hz``, ``mode1_symmetric``, ``peak_freq_hz``,
``peak_speed_m_s``, ``drive_force_n`` for one parameter set.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict

from softbot.errors import InputError
from softbot.models.frame import FrameModel
from softbot.models.frame_spec import FrameSpec, Q, Quantities, builder_from_doc, validate
from softbot.units import parse_range


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class MeasureSpec(_Strict):
    node: str
    direction: Literal["x", "y", "rotation"]


class DriveSpec(_Strict):
    between: list[str] | None = None
    node: str | None = None
    direction: Literal["x", "y", "rotation"] | None = None
    static_stroke: Q | None = None
    force: Q | None = None
    measure: MeasureSpec
    waveform: Literal["sine", "square"] = "sine"
    harmonics: int = 25


class AnalysisSpec(_Strict):
    freq: str = "5:30:0.1 Hz"
    n_modes: int = 20


class RobotExtras(BaseModel):
    model_config = ConfigDict(extra="ignore")
    drive: DriveSpec | None = None
    analysis: AnalysisSpec = AnalysisSpec()


@dataclass(frozen=True)
class FrameRobot:
    spec: FrameSpec
    model: FrameModel
    drive: DriveSpec | None
    analysis: AnalysisSpec
    q: Quantities

    def drive_pattern(self) -> np.ndarray:
        """Load vector of a unit drive (N): the actuator's force pair or nodal force."""
        d = self._need_drive()
        m = self.model
        if d.between is not None:
            if len(d.between) != 2:
                raise InputError("drive.between", "must name two nodes")
            a, b = (m.node_index(n) for n in d.between)
            e = m.xy[b] - m.xy[a]
            e = e / np.linalg.norm(e)
            f = np.zeros(m.n_dof)
            f[3 * a : 3 * a + 2] -= e
            f[3 * b : 3 * b + 2] += e
            return f
        if d.node is None or d.direction is None:
            raise InputError("drive", "give between = [a, b] or node and direction")
        return m.load({(d.node, d.direction): 1.0})

    def measure_dof(self) -> int:
        d = self._need_drive()
        return self.model.dof(d.measure.node, d.measure.direction)

    def static_stroke(self) -> float | None:
        d = self._need_drive()
        if d.static_stroke is None:
            return None
        s = self.q(d.static_stroke, "length", "drive.static_stroke")
        if not s > 0:
            raise InputError("drive.static_stroke", "must be positive")
        return s

    def frequencies(self, text: str | None = None) -> np.ndarray:
        freq = parse_range(text or self.analysis.freq, "frequency", "--freq" if text else "analysis.freq")
        if freq.size == 0 or np.any(freq <= 0):
            raise InputError("--freq" if text else "analysis.freq", "frequencies must be positive")
        return freq

    def _need_drive(self) -> DriveSpec:
        if self.drive is None:
            raise InputError("drive", "this robot file has no [drive] table (needed for a response)")
        return self.drive


def load(doc: dict[str, Any]) -> FrameRobot:
    fb, spec, q = builder_from_doc(doc)
    extras: RobotExtras = validate(RobotExtras, {k: v for k, v in doc.items() if k in ("drive", "analysis")})
    if extras.drive is not None:
        if extras.drive.harmonics < 1:
            raise InputError("drive.harmonics", "must be at least 1")
        if extras.drive.static_stroke is None and extras.drive.force is None:
            raise InputError("drive", "give static_stroke (drive set from the static displacement) or force")
    if extras.analysis.n_modes < 1:
        raise InputError("analysis.n_modes", "must be at least 1")
    return FrameRobot(spec=spec, model=fb.build(), drive=extras.drive, analysis=extras.analysis, q=q)


def response(robot: FrameRobot, freq: np.ndarray, waveform: str | None = None, method: str = "modal"):  # type: ignore[no-untyped-def]
    """Locomotion result (softbot.analyses.harmonic.Locomotion) of a frame robot over ``freq``."""
    from softbot.analyses.harmonic import locomotion, static

    d = robot._need_drive()
    pattern = robot.drive_pattern()
    dof = robot.measure_dof()
    stroke = robot.static_stroke()
    if stroke is None:
        F = robot.q(d.force, "force", "drive.force")
        stroke = abs(float(static(robot.model, F * pattern).u[dof]))
    return locomotion(
        robot.model,
        freq,
        pattern,
        dof,
        stroke,
        drive=waveform or d.waveform,
        method=method,
        n_modes=robot.analysis.n_modes,
        n_harmonics=d.harmonics,
    )


def sweep_outputs(doc: dict[str, Any]) -> dict[str, float | bool]:
    from softbot.analyses.modes import modes

    robot = load(doc)
    ms = modes(robot.model, n=2)
    out: dict[str, float | bool] = {
        "f1_hz": float(ms.frequencies_hz[0]),
        "f2_hz": float(ms.frequencies_hz[1]) if len(ms.frequencies_hz) > 1 else float("nan"),
        "mode1_symmetric": ms.symmetry[0] == "symmetric",
    }
    if robot.drive is not None:
        loc = response(robot, robot.frequencies())
        out.update(
            peak_freq_hz=loc.peak_freq_hz, peak_speed_m_s=loc.peak_speed_m_s, drive_force_n=loc.force_n
        )
    return out
