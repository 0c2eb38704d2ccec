"""What ``sweep`` and ``fit`` record for a robot file of kind ``frame``, walking or not.

The registry (``softbot.studies.kinds``) points the kind here, in the studies layer, because a
point's outputs come from analyses: the frame's own (modes, response: ``frame_sweep_outputs``) and,
for a file with a ``[walk]`` table, the gait (``softbot.studies.walking``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from softbot.analyses.frame_response import response
from softbot.analyses.modes import modes
from softbot.errors import InputError
from softbot.models.rayleigh_arch import rayleigh
from softbot.robotfile.frame_robot import load
from softbot.studies import walking


def sweep_outputs(doc: dict[str, Any]) -> dict[str, float | bool]:
    """One point's outputs: the gait of a walking robot; the frame's modes and response where the
    file has the supports its static and modal analyses need (a free walker has none)."""
    out: dict[str, float | bool] = {}
    if "walk" in doc:
        out.update(walking.walk_outputs(doc))
        if not doc.get("supports"):
            return out
    out.update(frame_sweep_outputs(doc))
    return out


def frame_sweep_outputs(doc: dict[str, Any]) -> dict[str, float | bool]:
    """The frame's own outputs for one parameter set: ``f1_hz``, ``f2_hz``, ``mode1_symmetric``,
    ``f_rayleigh_hz`` (with a ``[rayleigh]`` table) and, with a ``[drive]``, ``peak_freq_hz``,
    ``peak_speed_m_s``, ``peak_at_edge``, ``drive_force_n``."""
    robot = load(doc)
    ms = modes(robot.model, n=2)
    out: dict[str, float | bool] = {
        "f1_hz": float(ms.frequencies_hz[0]),
        "f2_hz": float(ms.frequencies_hz[1]) if len(ms.frequencies_hz) > 1 else float("nan"),
        "mode1_symmetric": ms.symmetry[0] == "symmetric",
    }
    if robot.rayleigh is not None:
        out["f_rayleigh_hz"] = rayleigh(robot.rayleigh).frequency_hz
    if robot.drive is not None:
        loc = response(robot, robot.freq)
        out.update(
            peak_freq_hz=loc.peak_freq_hz,
            peak_speed_m_s=loc.peak_speed_m_s,
            peak_at_edge=loc.peak_at_edge,
            drive_force_n=loc.force_n,
        )
    return out


def walk_outputs(doc: dict[str, Any]) -> dict[str, float | bool]:
    """The gait outputs alone (``fit``'s ``walk.<name>`` targets)."""
    if "walk" not in doc:
        raise InputError("walk", "this robot file has no walk outputs: it has no [walk] table")
    return walking.walk_outputs(doc)


def batched_outputs(doc: dict[str, Any], path: str, si_values: np.ndarray) -> list[dict[str, float | bool]]:
    """Outputs over an inner axis evaluated at once (walking robots: drive frequency or amplitude)."""
    if "walk" not in doc:
        raise InputError("--peak-over", "an inner axis needs a walking robot (a [walk] table)")
    return walking.batched_outputs(doc, path, si_values)


def batched_points(docs: list[dict[str, Any]], path: str,
                   si_values: np.ndarray) -> list[list[dict[str, float | bool]]]:
    """``batched_outputs`` of many documents in one batch (walking robots)."""
    if not all("walk" in d for d in docs):
        raise InputError("--peak-over", "an inner axis needs a walking robot (a [walk] table)")
    return walking.batched_points(docs, path, si_values)
