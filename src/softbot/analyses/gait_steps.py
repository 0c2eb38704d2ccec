"""How long and how fine a walk runs: the default time step against the fastest retained motion
(``default_steps``), the transient before the measured cycles (``settle_cycles``), how many cycles are
measured, and the refusal of a walk too long to run (``check_walk_size``)."""

from __future__ import annotations

import math

import numpy as np

from softbot import validity
from softbot.analyses import walking as wk
from softbot.analyses.gait_system import Prepared, damping_at
from softbot.models.walker import WalkingRobot

SAVES = 50  # saves per drive cycle: the step counts are multiples of it


def measured_cycles(robot: WalkingRobot, cycles: int | None) -> int | None:
    """How many of ``cycles`` simulated drive cycles are measured: the last third, at most the robot
    file's ``measure_cycles`` (None: the file's own cycles and measure)."""
    if cycles is None:
        return None
    return min(robot.settings.measure_cycles, max(cycles // 3, 1))


STEP_LIMIT = 0.4  # omega_max h of the default time step: inside modes_unresolved's 0.5, with a margin


def _omega_max(p: Prepared) -> float:
    """The fastest motion the time step must resolve: the highest retained elastic mode, and a
    compliant contact's own frequency (the static-correction modes are handled quasi-statically by
    the trapezoidal rule and do not count)."""
    w = float(np.max(p.reduced.full_omega, initial=0.0))
    return max(w, float(np.max(contact_frequencies(p), initial=0.0)))


def contact_frequencies(p: Prepared) -> np.ndarray:
    """Each foot's own contact frequency [rad/s]: sqrt(k_c / G_nn) of a compliant law (modal M = I,
    G_nn = 1 / |Wn_i|²); none for the rigid impact law."""
    if not isinstance(p.contact, wk.CompliantLaw):
        return np.zeros(0)
    G_nn = 1.0 / np.einsum("ij,ij->i", p.Wn, p.Wn)
    return np.sqrt(np.asarray(p.contact.stiffness) / G_nn)


def default_steps(preps: list[Prepared] | Prepared, frequency: float | np.ndarray) -> int:
    """The default steps per drive cycle: the robot file's ``steps_per_cycle``, raised so that the
    highest retained mode is resolved (omega_max h <= STEP_LIMIT) at the lowest of ``frequency``,
    rounded up to a multiple of the 50 saves per cycle."""
    ps = [preps] if isinstance(preps, Prepared) else list(preps)
    f_min = float(np.min(np.atleast_1d(frequency)))
    n = max(p.robot.settings.steps_per_cycle for p in ps)
    w = max(_omega_max(p) for p in ps)
    if f_min > 0 and w > 0:
        n = max(n, int(math.ceil(w / (STEP_LIMIT * f_min))))
    return int(math.ceil(n / 50) * 50)


SETTLE = 3.0  # decay times of the slowest elastic mode the transient lasts at least (e^-3: 5 % left)


MAX_SETTLE = 100  # cycles: beyond this (a lightly damped frame) the running-mean check is the judge


def settle_cycles(preps: list[Prepared] | Prepared, frequency: float | np.ndarray) -> int:
    """The default transient before the measured cycles: the robot file's ``cycles - measure_cycles``,
    lengthened to ``SETTLE`` decay times 1/(ζ_k ω_k) of the slowest-decaying retained elastic mode
    (its damping from the loss factors and the dashpots at the drive) at the highest of
    ``frequency``: the drive's transient from the stance has then died to e^-3 (5 %). Whether the
    gait has settled is then checked by the running mean (softbot.analyses.gait_stats)."""
    ps = [preps] if isinstance(preps, Prepared) else list(preps)
    freqs = np.atleast_1d(np.asarray(frequency, float))
    n = max(p.robot.settings.cycles - p.robot.settings.measure_cycles for p in ps)
    tau = 0.0
    for p in ps:
        el = np.array([k == "elastic" for k in p.reduced.kind])
        if not el.any():
            continue
        for f in (float(np.min(freqs)), float(np.max(freqs))):
            c = np.diag(damping_at(p, f))[el]
            rate = 0.5 * c  # modal decay rate ζω (M = I)
            tau = max(tau, float(np.max(np.where(rate > 0, 1.0 / np.maximum(rate, 1e-300), np.inf))))
    if math.isfinite(tau) and tau > 0:
        n = max(n, min(MAX_SETTLE, int(math.ceil(SETTLE * tau * float(np.max(freqs))))))
    return n


def _solver(preps: list[Prepared], freqs: np.ndarray, steps: int | None) -> wk.MoreauJean:
    n = default_steps(preps, freqs) if steps is None else int(math.ceil(steps / 50) * 50)
    return wk.MoreauJean(steps_per_cycle=n)


def check_walk_size(cycles: int, steps_per_cycle: int, check_dt: bool = False) -> None:
    """Refuse, before compiling, a walk too long to run in a few minutes (frame.toml's walk_too_long:
    cycles x steps per cycle, the half-step rerun of ``check_dt`` counted at its share)."""
    steps = float(cycles) * steps_per_cycle * (3 if check_dt else 1)
    validity.FRAME.check({"walk_steps": steps}, {"walk_steps": "walk.cycles"})
