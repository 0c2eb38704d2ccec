"""Reproduction of the spike-crawler paper's stated numbers (Wang et al., Micromachines 2021, 12, 1577)
on the walking engine (softbot.analyses.walking, frame + patch + feet; studies in
softbot.studies.papers.crawler_studies, the prototype and its identified input in
softbot.studies.papers.crawler_identify).

The robot is the prototype Table 1 states (202 x 20 x 30 mm: 60 mm / 30 deg legs) with its body
thickness *identified* from one stated fact (it is driven at its resonance, 240 Hz, where its speed
peaks); everything else is a prediction. Only stated numbers appear; the withheld ones are never
used. Tolerances are the ones the project set for this robot (speed +-35 %, threshold +-20 V,
fastest voltage within 80-200 V with jumping only above it, spike order exact).

A row gives a verdict only from gaits inside the engine's validity: where a gait behind the row
carries a validity flag (``not_converged``, ``modes_unresolved``, ``deflection_not_small``,
``above_coercive_field``, ``peak_at_edge``, ...) the row's ``within`` is None and its note says
"outside the model" with the flag and its value.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable

import numpy as np

from softbot.analyses import gait
from softbot.frictiondata import get_friction
from softbot.results import Flag
from softbot.studies.engines.memo import Memo
from softbot.studies.papers import crawler_identify as ci
from softbot.studies.papers import crawler_studies as cs
from softbot.studies.papers.reproduce import Row

PAPER_SPEED = 178.68  # mm/s at 120 V, 240 Hz (abstract, Table 1, Sec. 4)
PAPER_STEP = 60.0  # um "resolution" (Sec. 4)
FIG9 = (89.13, 29.4, 59.73)  # positive, negative, mean step (um; printed as "mm/s")
# flags that put a number outside the model (stance_slips is the stance's one-time slide: physics)
OUTSIDE = ("not_converged", "modes_unresolved", "contact_unresolved", "deflection_not_small", "rotation_not_small",
           "above_coercive_field", "peak_at_edge", "peak_ambiguous")


def outside(gaits: Iterable[gait.Gait]) -> str:
    """'' when every gait is inside the engine's validity, else the flags with their values."""
    seen: dict[str, float] = {}
    for g in gaits:
        for f in g.flags:
            if f.name in OUTSIDE:
                seen[f.name] = max(seen.get(f.name, f.value), f.value)
    return "; ".join(f"{k} = {v:.3g}" for k, v in seen.items())


def _row(quantity: str, paper: float | None, value: float | None, unit: str, tol: str, ok: bool | None,
         note: str, gaits: Iterable[gait.Gait], uncertainty: float | None = None,
         alternatives: tuple[float, ...] = ()) -> Row:
    out = outside(gaits)
    if out:
        return Row(quantity, paper, value, unit, tol, None, f"outside the model ({out}): no verdict. " + note,
                   uncertainty=uncertainty, alternatives=alternatives)
    return Row(quantity, paper, value, unit, tol, ok, note, uncertainty=uncertainty, alternatives=alternatives)


def run(memo: Memo | None = None) -> list[Row]:
    """The rows; ``memo`` (softbot.studies.engines.memo) shares the studies with the report's crawler section."""
    memo = memo or Memo()
    return prototype_rows(memo) + design_rows(memo)


def _body(memo: Memo | None) -> tuple[float, str]:
    t_mm = ci.identified_thickness(memo)
    return t_mm, f"{t_mm:.4f} mm"


def prototype_rows(memo: Memo | None = None) -> list[Row]:
    """The rows of the prototype itself: its identified body, speed peak, speed, voltage study and step
    (the numeric rows; a third of the reproduction's time)."""
    memo = memo or Memo()
    t_mm, body = _body(memo)
    L, a = ci.PROTOTYPE
    rows: list[Row] = []
    x, y = ci.overall_size_mm(L, a)
    rows.append(Row(
        "identified: body thickness (free symmetric mode at the stated 240 Hz resonance)", None, t_mm, "mm",
        "identified", None,
        f"identified from one stated fact (the prototype is driven at its resonance, 240 Hz); the printed 0.2 mm "
        f"cannot stand. Prototype {L} mm / {a} deg from Table 1's size ({x:.1f} x {y:.1f} mm against 202 x 30 mm). "
        "Effective damping: not identifiable from the 40 V threshold in this model (threshold row); the loss "
        "factor is the file's inferred 0.04",
    ))
    robot = cs.load(ci.prototype_doc(memo))
    p = gait.prepare(robot)
    curve = gait.peak_checked(gait.SpeedCurve(tuple(gait.walk_batch(p, cs.PEAK_FREQS,
                                                                      np.full(len(cs.PEAK_FREQS), 120.0)))), p)
    pk = curve.gaits[curve.peak]
    ties = [curve.gaits[i] for i in curve.tied_peaks]
    rows.append(_row(
        "speed peak of the prototype at 120 V (the identification's fact)", 240.0, pk.frequency_hz, "Hz", "±10 Hz",
        abs(pk.frequency_hz - 240.0) <= 10.0,
        f"{1e3 * pk.speed:.4g} ± {1e3 * pk.speed_sem:.2g} mm/s there; window {cs.PEAK_FREQS[0]:g}-"
        f"{cs.PEAK_FREQS[-1]:g} Hz every {cs.PEAK_FREQS[1] - cs.PEAK_FREQS[0]:g} Hz"
        + ("; no peak in window" if curve.peak_at_edge else "")
        + "".join(f"; the peak at {g.frequency_hz:g} Hz ({1e3 * g.speed:.4g} ± {1e3 * g.speed_sem:.2g} mm/s) ties with "
                  "it within two standard errors: which is the fastest is not determined" for g in ties),
        [pk, _carrying(pk, [f for f in curve.flags if f.name in ("peak_at_edge", "peak_ambiguous")])],
        alternatives=tuple(g.frequency_hz for g in ties),
    ))
    g240 = gait.walk(robot, frequency=240.0, amplitude=120.0, prepared=p, check_dt=True)
    v240 = 1e3 * g240.speed
    rows.append(_row(
        "speed of the prototype at 120 V, 240 Hz", PAPER_SPEED, v240, "mm/s", "±35 %",
        abs(v240 - PAPER_SPEED) <= 0.35 * PAPER_SPEED,
        f"± {1e3 * g240.speed_sem:.2g} mm/s (standard error over {g240.measured_cycles} cycles; cycle spread "
        f"{1e3 * g240.speed_spread:.2g}); {g240.regime}; half time step {g240.dt_sensitivity:.1%}, "
        f"10 vs {g240.measured_cycles} cycles {g240.cycle_sensitivity:.1%}",
        [g240], 1e3 * g240.speed_sem,
    ))
    rows += _voltage_rows(L, a, body, memo)
    rows.append(Row(
        "the paper's speed as a step per cycle (178.68 mm/s / 240 Hz)", PAPER_STEP, PAPER_SPEED / 240.0 * 1e3, "um",
        "consistency", False,
        "unreconciled, not proven contradictory: 178.68 mm/s at 240 Hz is 744.5 um per cycle, 12.4x the 60 um the "
        "paper calls its resolution (the smallest step) and Fig. 9's 59.73 um mean step, whose drive is not stated",
    ))
    return rows


def _voltage_rows(L: int, a: int, body: str, memo: Memo) -> list[Row]:
    """The prototype's voltage study at 240 Hz: the threshold, the fastest walk's voltage and Fig. 9's step."""
    rows: list[Row] = []
    vs = cs.voltage_study(L, a, 240.0, body, memo)
    volts, speed, jump, steps = vs["volts"], 1e3 * vs["speed"], vs["jumping"], vs["step"]
    thr = cs.threshold_voltage(volts, steps)
    k_thr = None if thr is None else list(volts).index(thr)
    k30 = int(np.argmin(np.abs(volts - 30.0))) if 30.0 in volts else None
    rows.append(_row(
        "threshold voltage (prototype, 240 Hz)", 40.0, thr, "V", "±20 V",
        None if thr is None else abs(thr - 40.0) <= 20.0,
        "lowest voltage of the 20 V grid with more than 1 um of travel per cycle"
        + ("" if k_thr is None else f"; {1e6 * steps[k_thr]:.3g} um per cycle there")
        + ("" if k30 is None else f"; {1e6 * steps[k30]:.3g} um at 30 V")
        + ". The damping meant to be identified from it moves it little: below the threshold the feet stick "
        "and the feet-held mode lies below 240 Hz (crawler_identify)",
        [] if k_thr is None else [vs["gaits"][k_thr]],
    ))
    kmax = int(np.argmax(speed))
    v_fast = float(volts[kmax])
    first_jump = float(volts[int(np.argmax(jump))]) if np.any(jump) else None
    ok = 80.0 <= v_fast <= 200.0 and (first_jump is None or first_jump > v_fast)
    rows.append(_row(
        "voltage of the fastest walk (prototype, 240 Hz)", 120.0, v_fast, "V", "80-200 V, jumping only above it", ok,
        f"speed {speed[kmax]:.3g} mm/s at {v_fast:g} V; jumping (flight > walk.jump_height) from "
        + (f"{first_jump:g} V" if first_jump is not None else "no voltage up to 400 V")
        + "; speeds " + ", ".join(f"{v:g} V {s:.3g}" for v, s in zip(volts[::2], speed[::2], strict=True)),
        [vs["gaits"][kmax]],
    ))
    k120 = list(volts).index(120.0)
    g120 = vs["gaits"][k120]
    pos, neg, mean = (1e6 * float(np.mean(x)) for x in (g120.step_positive, g120.step_negative, g120.step_mean))
    rows.append(_row(
        "mean step per cycle, Fig. 9 (prototype, 120 V, 240 Hz)", FIG9[2], mean, "um", "±35 %",
        abs(mean - FIG9[2]) <= 0.35 * FIG9[2],
        f"positive/negative step {pos:.3g}/{neg:.3g} um (paper {FIG9[0]}/{FIG9[1]}, printed as mm/s); the drive "
        "behind Fig. 9 is not stated",
        [g120], 1e6 * g120.speed_sem / 240.0,  # the mean step is the mean speed times the period
    ))
    return rows


def design_rows(memo: Memo | None = None) -> list[Row]:
    """The rows that vary the design around the prototype: the spike angle and the 16-design leg study."""
    memo = memo or Memo()
    _, body = _body(memo)
    L, a = ci.PROTOTYPE
    rows: list[Row] = []
    sp = cs.spike_study(L, a, 240.0, 120.0, body, memo)
    order = [int(s) for s in np.array(cs.SPIKES_DEG)[np.argsort(-sp["speed"])]]
    rows.append(_row(
        "spike-angle order (fastest first)", None, None, "", "exact", order == [30, 40, 50, 60],
        f"softbot: {order} with {', '.join(f'{1e3 * v:.3g}' for v in sp['speed'])} mm/s at 30/40/50/60 deg "
        f"(prototype, 240 Hz, 120 V); paper: [30, 40, 50, 60]. Deviations backward-forward: "
        + ", ".join(f"{_dev(s):.4g}" for s in cs.SPIKES_DEG),
        sp["gaits"],
    ))
    legs = cs.leg_study(120.0, body, memo)
    grid = legs["speed"]
    falls = [bool(np.all(np.diff(grid[k]) < 0)) for k in range(len(cs.LEGS_MM))]
    edges = [_carrying(g, [gait.peak_at_edge_flag(g.frequency_hz, "Hz")])
             for g, e in zip(legs["peak_gaits"], legs["at_edge"].ravel(), strict=True) if e]
    rows.append(_row(
        "leg-angle trend: speed falls as the angle grows (per leg length)", None, float(sum(falls)), "of 4",
        "all 4", all(falls),
        f"each design at its own peak in {cs.PEAK_FREQS[0]:g}-{cs.PEAK_FREQS[-1]:g} Hz, body {body}; mm/s (rows "
        "40-70 mm, columns 30-75 deg): " + "; ".join(", ".join(f"{1e3 * v:.3g}" for v in r) for r in grid)
        + "; peaks at " + "; ".join(", ".join(f"{f:.0f}" for f in r) for r in legs["peak_freq"]) + " Hz",
        [*legs["peak_gaits"], *edges],
    ))
    return rows


def _carrying(g: gait.Gait, flags: Iterable[Flag]) -> gait.Gait:
    """A stand-in gait carrying a search's own ``flags`` (``peak_at_edge``: the row's number is no peak in
    the window; ``peak_ambiguous``: another peak ties with it), for ``outside``."""
    return dataclasses.replace(g, flags=tuple(flags))


def _dev(spike: int) -> float:
    f = get_friction(f"spikes_{spike}deg")
    return float((f.mu_static_backward or 0.0) - (f.mu_static_forward or 0.0))
