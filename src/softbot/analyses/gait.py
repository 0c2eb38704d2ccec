"""Gaits of walking robots: a ``WalkingRobot`` (softbot.models.walker) through the modal reduction
(softbot.analyses.modal_reduction) and the walking engine (softbot.analyses.walking).

``walk(robot, frequency=..., amplitude=...)`` returns a ``Gait``:

* ``speed`` — the centre of mass's mean forward speed over the measured cycles [m/s], and
  ``speed_spread``, the standard deviation of the single cycles' speeds (zero for a periodic gait;
  a chaotic hopping gait scatters);
* per foot, Fig. 9's step per cycle: ``step_positive`` (forward travel within a cycle),
  ``step_negative`` (backward travel) and ``step_mean`` = positive − negative (net per cycle) [m];
* ``flight_fraction`` per foot (time off the ground), ``body_flight_fraction`` (all feet off at
  once), ``longest_body_flight`` in periods, its ballistic height ``flight_height`` = g t²/8, and
  ``jumping`` = a flight at least ``walk.jump_height`` high (default 0.1 mm: a hop a person sees on a
  palm-sized robot) — visible jumping, not a foot that leaves the ground within a step;
* ``regime``: "stuck" (no slip, no motion), "stick-slip", "sliding" (feet slip > 95 % of their
  contact time), "hopping" (feet leave the ground, the body does not fly) or "jumping";
* ``energy_residual``: (ΔE − W_drive + losses) / W_drive over the measured cycles;
* ``steady``: the running mean speed is settled: after half the measured cycles and after all of
  them it agrees to 10 % (``cycle_sensitivity``; softbot.analyses.gait_stats states the criterion);
* the statistics that make a gait number hold (softbot.analyses.gait_stats): ``measured_cycles``
  (100 by default), ``speed_sem`` (the mean's standard error, batch means), ``cycle_speeds``,
  ``cycle_sensitivity`` and, where the walk was run with ``check_dt``, ``dt_sensitivity`` (the mean's
  change when the time step is halved) and ``speed_fine``; ``not_converged`` flags a sensitivity
  over 10 %;
* ``contact_residual``: the largest contact-law residual of any step [m/s] (a stuck foot's slip
  speed, a landing foot's penetration rate), for the solver's honesty.
* ``flags``: the walk against its envelopes (``_flags``: the piezo drive, the stance's grip, the
  time step against the modes and the contact) and against small deflection (``deflection_flags``:
  the stance's sag and the elastic stroke over the measured cycles, the rigid travel apart), plus
  ``not_converged``.

The time step: by default ``steps_per_cycle`` is the robot file's, raised where the highest retained
mode (or a compliant contact) needs more so that ω_max h <= ``STEP_LIMIT`` (0.4, inside
``modes_unresolved``'s 0.5): ``default_steps``. The trajectories (``trajectories=True``) and the
small-deflection check cover the last ``FULL_CYCLES`` measured cycles (all 50 saves per cycle of the
whole state); the speeds, steps and flights all measured cycles.

The initial state is the static equilibrium under gravity with every foot held (a KKT solve), so
the transient is the drive's alone. ``walk_batch`` runs many (frequency, amplitude) pairs of one
robot under one ``vmap``; ``walk_designs`` many robots with the same mode count.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from softbot.analyses import gait_stats as gs
from softbot.analyses import walking as wk
from softbot.analyses.gait_drawing import drawing, frame_motion
from softbot.analyses.gait_measure import deflection, deflection_flags
from softbot.analyses.gait_results import Gait, SpeedCurve, peak_at_edge_flag
from softbot.analyses.gait_run import (
    BATCH,
    FULL_CYCLES,
    _compiled,
    _run_items,
    checked,
    cores,
    half_step,
    with_time_step_check,
)
from softbot.analyses.gait_steps import (
    MAX_SETTLE,
    SAVES,
    SETTLE,
    STEP_LIMIT,
    _solver,
    check_walk_size,
    contact_frequencies,
    default_steps,
    measured_cycles,
    settle_cycles,
)
from softbot.analyses.gait_system import Prepared, batch_system, damping_at, natural_frequencies_hz, prepare, system
from softbot.models.walker import WalkingRobot

# the names callers import from here (the parts live in gait_results, gait_system, gait_steps, gait_measure,
# gait_run, gait_drawing); _solver, _run_items and _compiled are read by the server, the tests and the docs
__all__ = [
    "BATCH", "FULL_CYCLES", "MAX_SETTLE", "SAVES", "SETTLE", "STEP_LIMIT", "Gait", "Prepared", "SpeedCurve",
    "_compiled", "_run_items", "_solver", "batch_system", "check_walk_size", "checked", "contact_frequencies",
    "cores", "damping_at", "default_steps", "deflection", "deflection_flags", "drawing", "frame_motion", "gs",
    "half_step", "measured_cycles", "natural_frequencies_hz", "peak_at_edge_flag", "peak_checked", "prepare",
    "settle_cycles", "speed_at_half_step", "speeds_at_half_step", "system", "walk", "walk_batch", "walk_designs",
    "with_time_step_check",
]


def peak_checked(curve: SpeedCurve, p: Prepared, cycles: int | None = None,
                 measure_cycles: int | None = None) -> SpeedCurve:
    """``curve`` (of robot ``p``) with its peak gait rerun at half the time step: the dt-sensitivity
    of the number a speed curve reports (the other frequencies keep ``dt_sensitivity`` NaN)."""
    if not curve.gaits:
        return curve
    k = curve.peak
    g = curve.gaits[k]
    gaits = list(curve.gaits)
    gaits[k] = checked(g, speed_at_half_step(p, g.frequency_hz, g.amplitude, g.steps_per_cycle, cycles,
                                             measure_cycles, transient=g.transient_cycles))
    return SpeedCurve(tuple(gaits))


def speed_at_half_step(p: Prepared, frequency: float, amplitude: float, steps_per_cycle: int,
                       cycles: int | None = None, measure_cycles: int | None = None,
                       transient: int | None = None) -> float:
    """The mean speed of the gait at (frequency, amplitude) run with ``2 * steps_per_cycle`` steps
    (``transient``: the cycles before the measured ones, default ``settle_cycles`` at ``frequency``;
    ``cycles``, if given, the whole run)."""
    r = p.robot
    n_meas = r.settings.measure_cycles if measure_cycles is None else measure_cycles
    n_cyc = (cycles if cycles is not None else
             (transient if transient is not None else settle_cycles(p, frequency)) + n_meas)
    return speeds_at_half_step([(p, float(frequency), float(amplitude))], steps_per_cycle, n_cyc, n_meas)[0]


def speeds_at_half_step(items: list[tuple[Prepared, float, float]], steps_per_cycle: int, cycles: int,
                        measure_cycles: int) -> list[float]:
    """``speed_at_half_step`` of several (robot, frequency, amplitude) items with one run length, in
    one batch: a peak search's peaks (one per design of a ``sweep --peak-over`` batch) checked
    together, where one by one each single-gait run paid the loop's whole per-step overhead."""
    solver = wk.MoreauJean(steps_per_cycle=2 * int(steps_per_cycle))
    return [g.speed for g in _run_items(list(items), solver, cycles, measure_cycles, False)]


def _pairs(frequencies: np.ndarray, amplitudes: np.ndarray) -> list[tuple[float, float]]:
    freqs = np.atleast_1d(np.asarray(frequencies, float))
    amps = np.broadcast_to(np.atleast_1d(np.asarray(amplitudes, float)), freqs.shape)
    return [(float(f), float(a)) for f, a in zip(freqs, amps, strict=True)]


def walk_batch(p: Prepared, frequencies: np.ndarray, amplitudes: np.ndarray, steps_per_cycle: int | None = None,
               cycles: int | None = None, measure_cycles: int | None = None, trajectories: bool = False,
               solver: wk.MoreauJean | None = None, check_dt: bool = False) -> list[Gait]:
    """Gaits of one robot at each (frequency, amplitude) pair (one vmap); ``check_dt``: each rerun
    with half the time step (``dt_sensitivity``)."""
    r = p.robot
    pairs = _pairs(frequencies, amplitudes)
    freqs = np.array([f for f, _ in pairs])
    n_meas = r.settings.measure_cycles if measure_cycles is None else measure_cycles
    n_cyc = settle_cycles(p, freqs) + n_meas if cycles is None else cycles
    items = [(p, f, a) for f, a in pairs]
    sol = solver or _solver([p], freqs, steps_per_cycle)
    return _run_items(items, sol, n_cyc, n_meas, trajectories, check_dt)


def walk_designs(preps: list[Prepared], frequencies: np.ndarray, amplitudes: np.ndarray,
                 steps_per_cycle: int | None = None, solver: wk.MoreauJean | None = None,
                 check_dt: bool = False) -> list[list[Gait]]:
    """Gaits of several robots (same mode count and engine settings), each at every (frequency,
    amplitude) pair, in one vmap: ``out[d][k]`` for design d, pair k. ``frequencies`` (and
    ``amplitudes``) may be 2-D, one row per design (each design's own window, same length)."""
    if not preps:
        return []
    r0 = preps[0].robot
    n0 = preps[0].K.shape[0]
    for p in preps:
        if p.K.shape[0] != n0 or p.robot.settings.cycles != r0.settings.cycles or \
                p.robot.settings.measure_cycles != r0.settings.measure_cycles:
            raise ValueError("walk_designs needs designs with the same mode count and cycle settings")
    F = np.asarray(frequencies, float)
    F = np.broadcast_to(F, (len(preps), F.shape[-1])) if F.ndim == 2 else np.broadcast_to(F, (len(preps), F.size))
    A = np.asarray(amplitudes, float)
    A = np.broadcast_to(A if A.ndim == 2 else np.broadcast_to(A, F.shape[1:]), F.shape)
    per = [_pairs(F[d], A[d]) for d in range(len(preps))]
    items = [(p, f, a) for p, pairs in zip(preps, per, strict=True) for f, a in pairs]
    sol = solver or _solver(preps, F, steps_per_cycle)
    n_meas = r0.settings.measure_cycles
    gaits = _run_items(items, sol, settle_cycles(preps, F) + n_meas, n_meas, False, check_dt)
    n = F.shape[1]
    return [gaits[d * n:(d + 1) * n] for d in range(len(preps))]


def walk(robot: WalkingRobot, frequency: float | None = None, amplitude: float | None = None,
         trajectories: bool = False, prepared: Prepared | None = None, **kw: Any) -> Gait:
    p = prepared or prepare(robot)
    f = robot.frequency if frequency is None else frequency
    a = robot.amplitude if amplitude is None else amplitude
    return walk_batch(p, np.array([f]), np.array([a]), trajectories=trajectories, **kw)[0]
