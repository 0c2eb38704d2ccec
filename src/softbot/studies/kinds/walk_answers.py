"""Walking robots (the kind ``walker``: a frame file with a ``[walk]`` table) in studies: one robot
document -> its gait (``walk``: what ``softbot walk`` prints), and the gait outputs ``sweep`` records
(``WalkAnswers``; also over an inner frequency or amplitude axis, batched under one vmap, with the
peak picked per outer point).

``batched_outputs(doc, path, values)`` evaluates a list of drive frequencies or amplitudes at once
(the field ``path`` must be the one ``walk.frequency`` / ``walk.amplitude`` names). The outputs
themselves, with their units, are listed once in ``softbot.studies.kinds.registry.WALK_OUTPUTS``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

from softbot.analyses import gait
from softbot.analyses.gait import Gait, SpeedCurve
from softbot.errors import InputError
from softbot.models.walker import WalkingRobot
from softbot.robotfile.walker import WalkOptions, WalkRequest, check_frequencies, load_walking_robot, read_walk
from softbot.robotfile.walker import free_document as free_document  # callers import it from here

load = load_walking_robot  # the name callers use (crawler_studies, demo_crawler, benchmarks)


def outputs_of(g: gait.Gait) -> dict[str, float | bool]:
    return {
        "speed_mm_s": 1e3 * g.speed,
        "speed_spread_mm_s": 1e3 * g.speed_spread,
        "speed_sem_mm_s": 1e3 * g.speed_sem,
        "cycle_sensitivity": g.cycle_sensitivity,
        "dt_sensitivity": g.dt_sensitivity,
        "step_um": 1e6 * float(np.mean(g.step_mean)),
        "step_positive_um": 1e6 * float(np.mean(g.step_positive)),
        "step_negative_um": 1e6 * float(np.mean(g.step_negative)),
        "flight_fraction": float(np.max(g.flight_fraction)),
        "flight_height_um": 1e6 * g.flight_height,
        "jumping": g.jumping,
        "steady": g.steady,
        "above_coercive_field": any(f.name == "above_coercive_field" for f in g.flags),
        # the frame's own small-deflection bound over the walk's motion (a sweep keeps no flag list)
        "deflection_not_small": any(f.name == "deflection_not_small" for f in g.flags),
        "modes_unresolved": any(f.name == "modes_unresolved" for f in g.flags),
        "not_converged": g.not_converged,
        "steps_per_cycle": float(g.steps_per_cycle),
        "transient_cycles": float(g.transient_cycles),
    }


def walk_outputs(doc: dict[str, Any]) -> dict[str, float | bool]:
    """One point: the gait at the file's drive, with its time-step check."""
    robot = load(doc)
    return outputs_of(gait.walk(robot, check_dt=True))


class WalkAnswers:
    """A walking robot's gait at its file's drive, run when an output first asks; with supports in
    the file, the frame's own answers too (``FrameAnswers``: a free walker has no static or modal
    analysis of its own, so those outputs are None)."""

    def __init__(self, doc: dict[str, Any], n_modes: int = 2):
        self.doc = doc
        self.n_modes = n_modes

    @cached_property
    def _gait_outputs(self) -> dict[str, float | bool]:
        return walk_outputs(self.doc)

    def gait_outputs(self) -> dict[str, float | bool]:
        return self._gait_outputs

    @cached_property
    def frame(self) -> Any:
        from softbot.robotfile.frame_robot import load as load_frame
        from softbot.studies.kinds.frame_answers import FrameAnswers

        return FrameAnswers(load_frame(self.doc), self.n_modes) if self.doc.get("supports") else None

    def __getattr__(self, name: str) -> Any:
        """The frame's answers (``frequencies_hz``, ``response``...), or None without supports."""
        if name.startswith("_") or name in ("doc", "n_modes"):
            raise AttributeError(name)
        frame = self.frame
        if frame is None:
            return lambda *args: None
        return getattr(frame, name)


@dataclass(frozen=True)
class Walked:
    """The gait of one drive (``gait``) or the speed curve over several (``curve``, its peak checked
    with half the time step), with the robot's mass and free-frame modes, and what the animation draws."""

    robot: Any
    prepared: Any
    gait: Gait | None
    curve: SpeedCurve | None
    free_modes_hz: np.ndarray

    @property
    def result(self) -> Any:
        return self.gait if self.gait is not None else self.curve

    def drawing(self) -> dict[str, Any]:
        assert self.gait is not None
        return _drawing(self.prepared, self.gait)


_drawing = gait.drawing  # the module's, under a name the dataclass's ``gait`` field does not hide


def walk(robot: WalkingRobot, options: WalkOptions) -> Walked:
    """The walking robot at its drive or over ``options.frequencies``: one gait (rerun with half the
    time step) or a speed curve whose peak is checked the same way (frequencies outside the frame's
    envelope refused first)."""
    check_frequencies(options.frequencies)
    p = gait.prepare(robot)
    measure = gait.measured_cycles(robot, options.cycles)
    f_list = np.array([robot.frequency]) if options.frequencies is None else np.asarray(options.frequencies)
    one = len(f_list) == 1
    gaits = gait.walk_batch(p, f_list, np.full(len(f_list), options.amplitude),
                            steps_per_cycle=options.steps_per_cycle, cycles=options.cycles, measure_cycles=measure,
                            trajectories=options.trajectories and one, check_dt=one)
    freqs_hz = gait.natural_frequencies_hz(p)
    if one:
        return Walked(robot, p, gaits[0], None, freqs_hz)
    curve = gait.peak_checked(gait.SpeedCurve(tuple(gaits)), p, options.cycles, measure)
    return Walked(robot, p, None, curve, freqs_hz)


def walk_file(path: str, sets: dict[str, str], request: WalkRequest) -> Walked:
    """``softbot walk``: the walking robot file at ``path`` (``sets`` applied), driven as ``request`` asks."""
    robot, options = read_walk(path, sets, request)
    return walk(robot, options)


def peak_outputs(doc: dict[str, Any], path: str, value: float, out: dict[str, Any]) -> dict[str, Any]:
    """The outputs ``out`` of a peak search's peak (at ``value`` of the drive field ``path``) with the
    peak's time-step check: that gait rerun with half the search's time step (``sweep --peak-over``)."""
    return peaks_outputs([doc], path, [value], [out])[0]


def peaks_outputs(docs: list[dict[str, Any]], path: str, values: list[float],
                  outs: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """``peak_outputs`` of several designs' peaks; the peaks that share a run length (steps per cycle,
    transient and measured cycles: one ``batched_points`` batch) are rerun together, in one batch."""
    robots = [load(d) for d in docs]
    preps = [gait.prepare(r) for r in robots]
    items: list[tuple[gait.Prepared, float, float]] = []
    for doc, r, p, v in zip(docs, robots, preps, values, strict=True):
        which = _drive_field(doc, path)
        items.append((p, float(v), r.amplitude) if which == "frequency" else (p, r.frequency, float(v)))
    groups: dict[tuple[int, int, int], list[int]] = {}
    for i, (r, out) in enumerate(zip(robots, outs, strict=True)):
        key = (int(out["steps_per_cycle"]), int(out["transient_cycles"]), r.settings.measure_cycles)
        groups.setdefault(key, []).append(i)
    fine: dict[int, float] = {}
    for (steps, transient, n_meas), idx in groups.items():
        speeds = gait.speeds_at_half_step([items[i] for i in idx], steps, transient + n_meas, n_meas)
        fine.update(zip(idx, speeds, strict=True))
    results = []
    for i, (r, out) in enumerate(zip(robots, outs, strict=True)):
        res = dict(out)
        dt = gait.gs.dt_sensitivity(1e-3 * float(out["speed_mm_s"]), fine[i], items[i][1])
        res["dt_sensitivity"] = dt
        cs = float(out.get("cycle_sensitivity", 0.0))
        res["not_converged"] = gait.gs.not_converged(cs, dt, r.settings.measure_cycles) is not None
        results.append(res)
    return results


def _drive_field(doc: dict[str, Any], path: str) -> str:
    walk = doc.get("walk", {})
    params = doc.get("parameters", {})
    for key in ("frequency", "amplitude"):
        ref = walk.get(key)
        named = isinstance(ref, str) and ref.strip() in params and path == f"parameters.{str(ref).strip()}"
        if path == f"walk.{key}" or named:
            return key
    raise InputError("--peak-over",
                     f"{path} is not the drive's frequency or amplitude (walk.frequency, walk.amplitude)")


def batched_outputs(doc: dict[str, Any], path: str, si_values: np.ndarray) -> list[dict[str, float | bool]]:
    """Outputs at each value of the drive frequency or amplitude (field ``path``), one vmap."""
    return batched_points([doc], path, si_values)[0]


def batched_points(docs: list[dict[str, Any]], path: str,
                   si_values: np.ndarray) -> list[list[dict[str, float | bool]]]:
    """``batched_outputs`` for several documents (designs) at once: one vmap over designs x values.

    Designs that cannot share a batch (reduced models of another size, other cycle or step counts, drive
    waveform or contact law, or another value of the drive quantity that is not swept) run in
    batches of their own."""
    which = _drive_field(docs[0], path)
    robots = [load(d) for d in docs]
    preps = [gait.prepare(r) for r in robots]
    vals = np.asarray(si_values, float)
    if which == "frequency" and np.any(vals <= 0):
        raise InputError("--peak-over", "frequencies must be positive")
    groups: dict[tuple[Any, ...], list[int]] = {}
    for i, (r, p) in enumerate(zip(robots, preps, strict=True)):
        s = r.settings
        fixed = r.amplitude if which == "frequency" else r.frequency
        key = (p.K.shape[0], s.cycles, s.measure_cycles, s.steps_per_cycle, r.waveform, type(s.contact), fixed)
        groups.setdefault(key, []).append(i)
    out: dict[int, list[dict[str, float | bool]]] = {}
    for idx in groups.values():
        r0 = robots[idx[0]]
        if which == "frequency":
            f, a = vals, np.full(len(vals), r0.amplitude)
        else:
            f, a = np.full(len(vals), r0.frequency), vals
        for i, gs in zip(idx, gait.walk_designs([preps[i] for i in idx], f, a), strict=True):
            out[i] = [outputs_of(g) for g in gs]
    return [out[i] for i in range(len(docs))]
