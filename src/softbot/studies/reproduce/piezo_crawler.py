"""Reproduction of the spike-crawler paper's stated numbers (Wang et al., Micromachines 2021, 12, 1577).

Only stated numbers appear; the withheld ones (the fastest leg length and angle) are never used.
"The fastest prototype" is softbot's own fastest of the paper's 16 leg designs (Table 3) at the
stated drive (120 V, 240 Hz). The paper gives no uncertainties; the tolerances below are softbot's
judgement of what a lumped model with the inferred parameters (docs/piezo_crawler.md) should meet,
and each row says whether it does.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from softbot.frictiondata import get_friction
from softbot.models import crawler as cr
from softbot.robots import load_robot_file, with_values
from softbot.studies.reproduce import Row

EXAMPLE = Path(__file__).resolve().parents[4] / "examples" / "piezo_crawler.toml"
LEGS_MM = (40, 50, 60, 70)
ANGLES_DEG = (30, 45, 60, 75)
VOLTS = np.arange(0.0, 401.0, 10.0)


def example_doc() -> dict[str, Any]:
    if EXAMPLE.is_file():
        return load_robot_file(EXAMPLE)
    raise FileNotFoundError(f"the paper's robot file {EXAMPLE} is missing")


@lru_cache(maxsize=1)
def study() -> dict[str, Any]:
    doc = example_doc()
    grid = np.zeros((len(LEGS_MM), len(ANGLES_DEG)))
    res_grid = np.zeros_like(grid)
    for i, L1 in enumerate(LEGS_MM):
        for j, a in enumerate(ANGLES_DEG):
            c = cr.load(with_values(doc, {"leg_length": f"{L1} mm", "leg_angle": f"{a} deg",
                                          "frequency": "240 Hz", "voltage": "120 V"}))
            grid[i, j] = cr.walk(c).speed_mm_s
            res_grid[i, j] = c.resonance_hz
    bi, bj = (int(k) for k in np.unravel_index(int(np.argmax(grid)), grid.shape))
    best_doc = with_values(doc, {"leg_length": f"{LEGS_MM[bi]} mm", "leg_angle": f"{ANGLES_DEG[bj]} deg",
                                 "frequency": "240 Hz", "voltage": "120 V"})
    best = cr.load(best_doc)
    at120 = cr.walk(best)
    volts = cr.walk_many(best, np.full(len(VOLTS), 240.0), VOLTS)
    speeds = np.array([r.speed_mm_s for r in volts])
    lifts = np.array([r.lift_off for r in volts])
    return {
        "grid": grid, "resonance_grid": res_grid, "best": (LEGS_MM[bi], ANGLES_DEG[bj]), "best_walk": at120,
        "best_crawler": best, "volts": VOLTS, "volt_speeds": speeds, "volt_lift": lifts,
    }


def run() -> list[Row]:
    s = study()
    rows: list[Row] = []
    L1, ang = s["best"]
    w = s["best_walk"]
    design = f"softbot's fastest of the 16 designs at 120 V, 240 Hz: leg {L1} mm, {ang} deg"
    rows.append(Row("speed, fastest prototype, 120 V 240 Hz", 178.68, w.speed_mm_s, "mm/s", "±50 %",
                    abs(w.speed_mm_s - 178.68) <= 0.5 * 178.68,
                    f"{design}. The paper's 178.68 mm/s at 240 Hz means 744 um per cycle, 12x its own "
                    "60 um resolution; the two statements cannot both hold at 240 Hz."))
    rows.append(Row("step (resolution), fastest prototype", 60.0, w.step_um, "um", "±50 %",
                    abs(w.step_um - 60.0) <= 30.0, f"{design}; paper: mean step 59.73 um (Fig. 9)"))
    rows.append(Row("first resonance of the fastest prototype", 240.0, s["best_crawler"].resonance_hz, "Hz",
                    "±50 %", abs(s["best_crawler"].resonance_hz - 240.0) <= 120.0,
                    "working mode (frame bending, feet spreading, feet on the ground): "
                    + ("the frame FEM's; " if s["best_crawler"].fem_modes_hz else "lumped model's; ")
                    + "the paper drives at 240 Hz 'on resonance'"))
    speeds, volts, lifts = s["volt_speeds"], s["volts"], s["volt_lift"]
    ref = speeds[int(np.argmin(np.abs(volts - 120.0)))]
    moving = volts[speeds > 0.01 * max(ref, 1e-12)]
    thr = float(moving[0]) if len(moving) else None
    rows.append(Row("threshold voltage (no motion below)", 40.0, thr, "V", "±20 V",
                    None if thr is None else abs(thr - 40.0) <= 20.0,
                    "lowest voltage (10 V steps) with speed above 1 % of the 120 V speed, 240 Hz"))
    peak_v = float(volts[int(np.argmax(speeds))])
    rows.append(Row("voltage of the fastest walk (0-400 V)", 120.0, peak_v, "V", "±40 V",
                    abs(peak_v - 120.0) <= 40.0,
                    "the paper sees the speed fall above 120 V as the robot jumps and its collisions "
                    "waste energy; "
                    + ("softbot's speed keeps rising to 400 V although its feet hop (plastic touch-down)"
                       if peak_v >= float(volts[-1]) else f"softbot's speed peaks at {peak_v:g} V")))
    first_lift = volts[lifts]
    fl = float(first_lift[0]) if len(first_lift) else None
    rows.append(Row("lowest voltage with lift-off (jumping)", 120.0, fl, "V", "±40 V",
                    None if fl is None else abs(fl - 120.0) <= 40.0,
                    "the paper: 'the robot began to jump' as the voltage rose past 120 V"))
    for angle, diff in ((30, 1.4251), (40, 0.8135), (50, 0.6268), (60, 0.1667)):
        pair = get_friction(f"spikes_{angle}deg")
        d = float(pair.mu_static_backward or 0.0) - float(pair.mu_static_forward or 0.0)
        rows.append(Row(f"friction difference, spike {angle} deg", diff, d, "-", "±5e-4",
                        abs(d - diff) <= 5e-4, "data file against the differences the paper states"))
    grid = s["grid"]
    res_speeds = _resonance_angle_trend()
    falls = bool(all(np.all(np.diff(row) < 0) for row in res_speeds))
    rows.append(Row("speed falls as leg angle grows (each length, at resonance)", None, None, "-", "trend",
                    falls, "speeds [mm/s] by length 40..70 mm x angle 30..75 deg: "
                    + "; ".join(", ".join(f"{v:.3g}" for v in row) for row in res_speeds)))
    rows.append(Row("speed falls as leg angle grows (each length, at 240 Hz)", None, None, "-", "trend",
                    bool(all(np.all(np.diff(row) < 0) for row in grid)),
                    "speeds [mm/s]: " + "; ".join(", ".join(f"{v:.3g}" for v in row) for row in grid)))
    return [
        Row(r.quantity, None if r.paper is None else float(r.paper),
            None if r.softbot is None else float(r.softbot), r.unit, r.tolerance,
            None if r.within is None else bool(r.within), r.note)
        for r in rows
    ]


@lru_cache(maxsize=1)
def _resonance_angle_trend() -> tuple[tuple[float, ...], ...]:
    doc = example_doc()
    out = []
    for L1 in LEGS_MM:
        row = []
        for a in ANGLES_DEG:
            c = cr.load(with_values(doc, {"leg_length": f"{L1} mm", "leg_angle": f"{a} deg",
                                          "frequency": "resonance", "voltage": "120 V"}))
            row.append(cr.walk(c).speed_mm_s)
        out.append(tuple(row))
    return tuple(out)
