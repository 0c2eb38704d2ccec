"""What the piezo crawler's headline numbers depend on: the speed peak at 120 V (its frequency and
speed), the speed at the stated 240 Hz and the threshold voltage there, for the prototype of Table 1
(60 mm / 30 deg, body identified from 240 Hz: softbot.studies.papers.crawler_identify) with each inferred input
moved on its own, everything else at the file's values.

The inputs are the ones the paper does not state as numbers (examples/piezo_crawler.toml names each
INFERRED): the resin's loss factor (0.04, a handbook range 0.02-0.06), the spikes' kinetic/static friction
ratio (1.0: only tilt-test coefficients are measured), the landing law (plastic impact; restitution 0.5;
a compliant contact standing for the printed spikes' give), the body thickness (identified 1.43 mm; the
2 mm reading of the printed 0.2 mm; 1.2 mm) and the drive's waveform (the paper's sine; a square wave of
the same amplitude). The variants are sensitivities, not fits: none is chosen by its speed.

Each variant's peak is searched over the reproduction's window (``crawler_studies.PEAK_FREQS``,
110-700 Hz every 10 Hz); the threshold is the lowest voltage of a 10 V grid from which the robot advances
more than 1 um per cycle (``crawler_studies.threshold_voltage``). Variants that share the engine's
settings (contact law, restitution, waveform, time step) are walked in one batch (``gait.walk_designs``).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from typing import Any

import numpy as np

from softbot.analyses import gait
from softbot.studies.engines.memo import Memo
from softbot.studies.papers import crawler_identify as ci
from softbot.studies.papers import crawler_studies as cs

VOLTS = np.arange(0.0, 81.0, 10.0)  # V: the threshold's grid (the paper: no motion below 40 V)
SPEED_V = 120.0  # V: the paper's drive for the speed and the peak
STATED_HZ = 240.0


@dataclass(frozen=True)
class Variant:
    input: str
    value: str
    doc: dict[str, Any]
    engine: str  # variants with one engine key share one batch (same contact law, waveform and step)


def _prototype(cycles: int | None, measure: int | None, memo: Memo | None) -> dict[str, Any]:
    d = copy.deepcopy(ci.prototype_doc(memo))
    if cycles is not None:
        d["walk"]["cycles"] = cycles
    if measure is not None:
        d["walk"]["measure_cycles"] = measure
    return d


def _with(base: dict[str, Any], parameters: dict[str, Any] | None = None, walk: dict[str, Any] | None = None,
          kinetic: float | None = None) -> dict[str, Any]:
    d = copy.deepcopy(base)
    d["parameters"].update(parameters or {})
    d["walk"].update(walk or {})
    if kinetic is not None:
        for foot in d["feet"]:
            foot["kinetic_ratio"] = kinetic
    return d


def variants(cycles: int | None = None, measure: int | None = None, memo: Memo | None = None) -> list[Variant]:
    """Every variant, the file's prototype first; ``cycles``/``measure`` override the file's averaging
    (the tests' short runs); ``memo`` keeps the body's identification (softbot.studies.engines.memo)."""
    base = _prototype(cycles, measure, memo)
    out = [Variant("file", "as the file (prototype, identified body)", base, "impact")]
    out += [Variant("resin loss factor", f"{eta:g}", _with(base, {"resin_loss_factor": eta}), "impact")
            for eta in (0.02, 0.08)]
    out += [Variant("mu_k / mu_s", "0.6", _with(base, kinetic=0.6), "impact")]
    out += [Variant("body thickness", t, _with(base, {"body_thickness": t}), "impact") for t in ("1.2 mm", "2 mm")]
    out += [Variant("restitution", "0.5", _with(base, walk={"restitution": 0.5}), "restitution 0.5")]
    out += [Variant("contact", f"compliant {k} N/m", _with(base, walk={"contact": "compliant",
                                                                        "contact_stiffness": f"{k} N/m"}),
                    f"compliant {k}") for k in ("1e5", "1e6")]
    out += [Variant("drive waveform", "square, same amplitude", _with(base, walk={"waveform": "square"}), "square")]
    return out


def _names(gs: list[gait.Gait]) -> list[str]:
    return sorted({f.name for g in gs for f in g.flags})


def sensitivity(freqs: np.ndarray | None = None, volts: np.ndarray | None = None, cycles: int | None = None,
                measure: int | None = None, inputs: tuple[str, ...] | None = None,
                memo: Memo | None = None) -> list[dict[str, Any]]:
    """One row per variant: ``input``, ``value``, ``peak_freq_hz``, ``peak_speed_mm_s``, ``peak_at_edge``,
    ``speed_240_mm_s`` (the curve's point nearest 240 Hz), ``threshold_v`` (None: no motion on the grid),
    ``peak_flags`` and ``flags_240`` (the validity flags of the peak's run and of the 240 Hz run: a number
    built on a flagged run is outside the model); ``inputs``: only the variants of these inputs."""
    f = cs.PEAK_FREQS if freqs is None else np.asarray(freqs, float)
    v = VOLTS if volts is None else np.asarray(volts, float)
    vs = [x for x in variants(cycles, measure, memo) if inputs is None or x.input in inputs]
    preps = [gait.prepare(cs.load(x.doc)) for x in vs]
    groups: dict[str, list[int]] = {}
    for i, x in enumerate(vs):
        groups.setdefault(x.engine, []).append(i)
    curves: dict[int, list[gait.Gait]] = {}
    at_volts: dict[int, list[gait.Gait]] = {}
    for idx in groups.values():
        ps = [preps[i] for i in idx]
        for i, gs in zip(idx, gait.walk_designs(ps, f, np.full(len(f), SPEED_V)), strict=True):
            curves[i] = gs
        for i, gs in zip(idx, gait.walk_designs(ps, np.full(len(v), STATED_HZ), v), strict=True):
            at_volts[i] = gs
    k240 = int(np.argmin(np.abs(f - STATED_HZ)))
    rows = []
    for i, x in enumerate(vs):
        speed = np.array([g.speed for g in curves[i]])
        k = int(np.argmax(speed))
        steps = np.array([float(np.mean(g.step_mean)) for g in at_volts[i]])
        rows.append({
            "input": x.input, "value": x.value, "peak_freq_hz": float(f[k]), "peak_speed_mm_s": 1e3 * float(speed[k]),
            "peak_at_edge": k in (0, len(f) - 1), "speed_240_mm_s": 1e3 * float(speed[k240]),
            "threshold_v": cs.threshold_voltage(v, steps), "peak_flags": _names([curves[i][k]]),
            "flags_240": _names([curves[i][k240]]),
        })
    return rows


def table_markdown(rows: list[dict[str, Any]]) -> str:
    """The rows as the docs' Markdown table (mm/s, Hz, V)."""
    lines = ["| input | value | speed peak [Hz] | peak speed [mm/s] | at 240 Hz [mm/s] | threshold [V] | "
             "flags at the peak | flags at 240 Hz |", "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        thr = "none ≤ 80" if r["threshold_v"] is None else f"{r['threshold_v']:g}"
        edge = " (window edge)" if r["peak_at_edge"] else ""
        lines.append(f"| {r['input']} | {r['value']} | {r['peak_freq_hz']:.0f}{edge} | {r['peak_speed_mm_s']:.3g} | "
                     f"{r['speed_240_mm_s']:.3g} | {thr} | {', '.join(r['peak_flags']) or 'clean'} | "
                     f"{', '.join(r['flags_240']) or 'clean'} |")
    return "\n".join(lines)
