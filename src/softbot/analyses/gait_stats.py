"""How far a gait number holds: its statistics over the measured drive cycles and its sensitivity to
the averaging length and to the time step (softbot.analyses.gait uses these on every gait).

A walking robot's speed is a mean over drive cycles of a motion that may be periodic (stick–slip:
every cycle alike) or chaotic (hopping: round-off decides the next landing, so another CPU gives
another trajectory). A number that holds is then a *statistic* of a settled motion:

* **settling**: the transient (the file's ``cycles - measure_cycles`` cycles from the stance) is
  taken to be over when the running mean of the measured cycles is stable: its values after the
  first ``SHORT`` (10) and after half the measured cycles agree with the mean of all of them to
  ``TOL`` (``cycle_sensitivity``, the larger change, relative to the speed's scale). A gait still
  drifting out of its transient fails it, and so does a chaotic one whose 10-cycle average scatters
  by more than 10 %: its mean over 100 cycles is then given with its standard error, flagged;
* **spread**: ``spread`` is the standard deviation of the single cycles' speeds (zero for a periodic
  gait); ``sem`` the standard error of the mean by batch means (``BLOCKS`` blocks of consecutive
  cycles, so that correlated cycles are not counted as independent): the mean's own uncertainty,
  what a rerun under other round-off moves it by (about 2 ``sem`` at most, 95 %);
* **time step**: ``dt_sensitivity`` is the relative change of the mean when the same gait is run
  with half the time step (``softbot.analyses.gait`` reruns it where asked: ``check_dt``).

A number whose cycle or time-step sensitivity exceeds ``TOL`` (10 %) carries the flag
``not_converged``. The scale of a relative change is the speed itself, but at least ``FLOOR_STEP``
(1 nm) per cycle, so that a robot that stands still (speed ~ 1e-15 m/s) is not "sensitive".
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from softbot.results import Flag

TOL = 0.10  # the issue's and the docs' stated tolerance on a gait number's sensitivity
MIN_CYCLES = 100  # measured cycles of a gait number (the robot files' default measure_cycles)
BLOCKS = 10  # batch means for the standard error
SHORT = 10  # the short average a measured mean is compared with (softbot's old default)
FLOOR_STEP = 1e-9  # m per cycle: below this a speed is "no net motion" for the relative changes


@dataclass(frozen=True)
class CycleStats:
    """Statistics of the single measured cycles' speeds (m/s)."""

    cycles: int
    mean: float
    spread: float  # standard deviation of the single cycles' speeds
    sem: float  # standard error of the mean (batch means)
    half_mean: float  # running mean after the first half of the measured cycles
    cycle_sensitivity: float  # largest |running mean after SHORT or half the cycles - mean| / scale


def scale(speed: float, frequency: float) -> float:
    """The scale of a relative change of a speed at drive ``frequency``: the speed, at least 1 nm/cycle."""
    return max(abs(speed), FLOOR_STEP * frequency)


def cycle_stats(per_cycle: np.ndarray, frequency: float) -> CycleStats:
    v = np.asarray(per_cycle, float)
    n = len(v)
    mean = float(np.mean(v)) if n else 0.0
    spread = float(np.std(v, ddof=1)) if n > 1 else 0.0
    if n >= 2 * BLOCKS:
        m = n // BLOCKS
        blocks = v[n - m * BLOCKS:].reshape(BLOCKS, m).mean(axis=1)
        sem = float(np.std(blocks, ddof=1) / math.sqrt(BLOCKS))
    else:
        sem = spread / math.sqrt(n) if n > 1 else 0.0
    half = max(n // 2, 1)
    half_mean = float(np.mean(v[:half])) if n else 0.0
    # the running mean after SHORT cycles (what softbot used to average over) and after half of them
    shorter = [float(np.mean(v[:k])) for k in {SHORT, half} if 1 <= k < n]
    # one measured cycle has no running mean to compare: its settling is unknown, never "settled"
    sens = max(abs(x - mean) for x in shorter) / scale(mean, frequency) if shorter else math.inf
    return CycleStats(cycles=n, mean=mean, spread=spread, sem=sem, half_mean=half_mean, cycle_sensitivity=sens)


def dt_sensitivity(speed: float, speed_fine: float, frequency: float) -> float:
    """Relative change of a mean speed when the time step is halved."""
    return abs(speed_fine - speed) / scale(speed, frequency)


def not_converged(cycle_sens: float, dt_sens: float, cycles: int) -> Flag | None:
    """The ``not_converged`` flag where a sensitivity exceeds ``TOL`` (``dt_sens`` NaN: not checked), or
    where fewer than two cycles were measured (``cycle_sens`` infinite: settling cannot be checked)."""
    if not math.isfinite(cycle_sens):
        return Flag("not_converged", cycles, 2,
                    f"{cycles} measured cycle: whether the gait has settled cannot be checked (a running mean "
                    "needs at least 2 measured cycles); run more cycles")
    worst = max(cycle_sens, dt_sens if math.isfinite(dt_sens) else 0.0)
    if worst <= TOL:
        return None
    dt_txt = f"{dt_sens:.0%}" if math.isfinite(dt_sens) else "not checked"
    short = min(SHORT, max(cycles // 2, 1))
    return Flag("not_converged", worst, TOL,
                f"the mean speed moves by {cycle_sens:.0%} between {short} (or {max(cycles // 2, 1)}) and {cycles} "
                f"measured cycles and by {dt_txt} when the time step is halved (limit {TOL:.0%}): an unsettled "
                "or chaotic gait whose mean is not a converged number; run more cycles or read it as a range")
