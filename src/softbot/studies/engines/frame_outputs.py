"""The frame's sweep evaluators for ``softbot.studies.engines.sweep``: ``Modes`` (the frame's first modes and
Rayleigh's quotient; a payload axis alone takes its batched path) and ``Response`` (stroke and speed
along the drive frequency, the inner axis). ``payload_sweep`` and ``speed_sweep`` are the paper's
Fig. 18 and Fig. 16 as axis specifications of the one sweep.

What a point of a frame or walking robot records by default is its kind's outputs
(``softbot.studies.kinds.registry``: ``frame``, ``walker``), computed from ``softbot.studies.kinds.frame_answers``,
where these evaluators read the modes and Rayleigh's quotient too.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from softbot.analyses.frame_response import response
from softbot.robotfile.document import resolve_name, with_values
from softbot.robotfile.frame_robot import load
from softbot.studies.engines.sweep import Axis, SweepResult, run_sweep, si_axis, si_values, word_axis
from softbot.studies.kinds.frame_answers import f_rayleigh_hz, frequencies_hz
from softbot.studies.kinds.registry import KINDS, kind_of

_UNITS = KINDS["frame"].units


def sweep_outputs(doc: dict[str, Any]) -> dict[str, float | bool]:
    """One point's default outputs of a frame or walking robot (its kind's, ``softbot.studies.kinds.registry``)."""
    return kind_of(doc).evaluate(doc)


def _modes_outputs(model: Any, n_modes: int) -> dict[str, float | bool]:
    f, symmetric = frequencies_hz(model, n_modes)
    out: dict[str, float | bool] = {f"f{j + 1}_hz": float(f[j]) for j in range(n_modes)}
    out["mode1_symmetric"] = symmetric
    return out


@dataclass(frozen=True)
class Modes:
    """The frame's first ``n_modes`` frequencies (``f1_hz``...), mode 1's symmetry, and Rayleigh's
    quotient (``f_rayleigh_hz``) where the file has a ``[rayleigh]`` table."""

    n_modes: int = 2
    method: str = "frame FEM modes; Rayleigh's quotient of the [rayleigh] model"

    def units(self, names: list[str]) -> dict[str, str]:
        return _UNITS(names)

    def point(self, doc: dict[str, Any]) -> dict[str, float | bool]:
        robot = load(doc)
        out = _modes_outputs(robot.model, self.n_modes)
        if robot.rayleigh is not None:
            out["f_rayleigh_hz"] = f_rayleigh_hz(robot)
        return out

    def batch(self, doc: dict[str, Any], axes: list[Axis],
              points: list[tuple[int, ...]]) -> dict[tuple[int, ...], Any]:
        """A payload axis alone: the lumped payload enters only M, linearly, so the robot is built
        twice and M(m) = M0 + m dM (the stiffness is checked to be unchanged; rebuilding each point
        gives the same frequencies to 1e-9, tests/test_frame_sweeps.py)."""
        from softbot.models.rayleigh_arch import frequency_vs_payload

        if len(axes) != 1 or axes[0].path != resolve_name(doc, "payload"):
            return {}
        robot = load(with_values(doc, {"payload": "0 g"}))
        m0, m1 = robot.model, load(with_values(doc, {"payload": "1 g"})).model
        if not np.allclose(m1.Kr, m0.Kr, rtol=0, atol=0):
            return {}  # the payload changes the stiffness: each point is rebuilt
        dM, dMs, dMf = (m1.Mr - m0.Mr) / 1e-3, (m1.Mrs - m0.Mrs) / 1e-3, (m1.M - m0.M) / 1e-3
        kg = si_values(axes[0])
        f_r = frequency_vs_payload(robot.rayleigh_model(), kg) if robot.rayleigh is not None else None
        out: dict[tuple[int, ...], Any] = {}
        for (i,) in points:
            m = kg[i]
            model = dataclasses.replace(m0, Mr=m0.Mr + m * dM, Mrs=(m0.Mrs + m * dMs).tocsc(), M=m0.M + m * dMf)
            try:
                out[(i,)] = _modes_outputs(model, self.n_modes)
                if f_r is not None:
                    out[(i,)]["f_rayleigh_hz"] = float(f_r[i])
            except Exception as exc:
                out[(i,)] = exc
        return out


@dataclass(frozen=True)
class Response:
    """Stroke per cycle (``displacement_m``) and speed v = δx f (``speed_m_s``) along the drive
    frequencies ``freq_hz`` (the inner axis), with the peak, its place and the drive force; the
    waveform is the document's ``drive.waveform``."""

    freq_hz: np.ndarray
    method: str = "v = δx f (Eq. 17), δx from the harmonic response, drive set by the static stroke"

    def units(self, names: list[str]) -> dict[str, str]:
        return {**_UNITS(names), "displacement_m": "m", "speed_m_s": "m/s"}

    def point(self, doc: dict[str, Any]) -> dict[str, Any]:
        loc = response(load(doc), self.freq_hz)
        disp = np.asarray(loc.displacement_m, dtype=float)
        return {"displacement_m": disp, "speed_m_s": disp * self.freq_hz, "peak_freq_hz": loc.peak_freq_hz,
                "peak_at_edge": bool(loc.peak_at_edge), "drive_force_n": loc.force_n}


def payload_sweep(doc: dict[str, Any], payloads: np.ndarray, n_modes: int = 2) -> SweepResult:
    """Fundamental frequencies (FEM, Rayleigh) against payload (kg): an axis over ``payload``."""
    res = run_sweep(doc, [si_axis(doc, "payload", payloads, "g")], outputs=Modes(n_modes))
    if "f_rayleigh_hz" in res.outputs:
        res.attrs["rayleigh_transverse"] = load(doc).rayleigh_model().transverse
    return res


def speed_sweep(doc: dict[str, Any], payloads: list[float], freq: np.ndarray | None = None,
                waveforms: tuple[str, ...] = ("sine", "square")) -> SweepResult:
    """Stroke and speed against drive frequency (inner axis) per payload (kg) and waveform."""
    fr = load(doc).frequencies() if freq is None else np.asarray(freq, float)
    axes = [si_axis(doc, "payload", payloads, "g"), word_axis(doc, "drive.waveform", waveforms)]
    inner = Axis(name="freq_hz", path="analysis.freq", values=fr, unit="Hz", texts=tuple(fr.tolist()))
    return run_sweep(doc, axes, outputs=Response(fr), inner=inner)
