"""The bristle robot (Calabrese et al. 2019) on its pads, through softbot's walking engine.

``examples/bristle_robot.toml`` carries the walking description (the DEA as a force pair between D and
D′, the pads at A and A′ as feet, an on/off drive of 0.25 N); this module runs the studies the docs
report, in SI:

* ``speed_curve(waveform, amplitude, freqs)`` — the walking engine's mean forward speed against the
  drive frequency (one vmap);
* ``with_friction(robot, mu)`` — the robot with every foot on one friction pair (static fwd, static
  bwd, kinetic fwd, kinetic bwd);
* ``anisotropy_sensitivity(ratios)`` — the speed against μ_backward/μ_forward with μ_backward held at
  the representative steel value (the one property the paper states, in words, is the ratio);
* ``on_pads_modes()`` — the frame's symmetric fundamental under the paper's static scheme (rollers at
  D, D′) beside the schemes the pads give (point feet at A, A′ sliding or sticking, and the whole pad
  footprint A–B held flat): what the walking engine resonates at.

Nothing here is fitted: the friction pairs are the REPRESENTATIVE entries of
``softbot/data/friction/bristle_pads.toml``; the measured 4.7 cm/s at 23 Hz is only compared with.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Mapping
from dataclasses import replace
from typing import Any

import numpy as np

from softbot.analyses import gait
from softbot.frictiondata import get_friction
from softbot.models.walker import WalkingRobot
from softbot.studies.engines.memo import Memo, once
from softbot.studies.papers.examples import load_example

STEEL = "steel_bristle_pad_representative"
RESIN = "resin_bristle_pad_representative"
REVERSED = "reversed_bristle_pad_representative"
KINETIC_RATIO = 0.8  # kinetic / static of the representative pairs
MEASURED = (23.0, 0.047)  # Hz, m/s: the unloaded robot's measured speed peak (sec. 3)
AMPLITUDE = 0.25  # N: the paper's drive force (sec. 2.5)

# Engine settings of the studies. The file keeps 3 free-free elastic modes (22.9-23.2, 90, 191 Hz) plus
# the static corrections at the feet and the drive: 4 and 8 modes change the speed by < 1 % at 10-28 Hz
# (docs). The time step resolves the highest retained mode at the lowest frequency of a run
# (steps_for: omega_max h <= MODE_STEP, inside frame.toml's modes_unresolved bound of 0.5; the engine's
# own default, gait.default_steps, is the same rule at 0.4 with the file's 600 as a floor); the cycles
# are the engine's: a settling transient from the modes' damping (gait.settle_cycles), then the file's
# 100 measured cycles; the table curve's peak is rerun at half the step (gait.peak_checked).
MODE_STEP = 0.45
CYCLES: int | None = None  # the engine's: settle_cycles + measure_cycles
MEASURE: int | None = None  # the file's measure_cycles (100)


def steps_for(p: gait.Prepared, f_min: float, mode_step: float = MODE_STEP) -> int:
    """Steps per cycle (a multiple of 50) that keep omega_max h <= ``mode_step`` down to ``f_min`` [Hz]."""
    w = float(np.max(p.reduced.full_omega)) if p.reduced.full_omega.size else 0.0
    w = max(w, float(np.max(gait.contact_frequencies(p), initial=0.0)))  # a compliant contact's own period too
    return max(100, int(math.ceil(w / (mode_step * f_min) / 50.0) * 50))


POINT_FEET = ("P", "P2")  # the file's feet: each side's two pads as one point contact at their centre P
PAD_EDGES = ("A", "B", "A2", "B2")  # the pad's footprint along A-B as two contacts (it can rock)


def robot(friction: str | None = None, waveform: str | None = None,
          feet: tuple[str, ...] | None = None, doc: dict[str, Any] | None = None) -> WalkingRobot:
    """The walking robot of the example file (or of ``doc``), optionally on another friction entry,
    waveform or set of foot nodes (``PAD_EDGES``: contacts at both ends of A-B, the steel pad's 9 mm
    footprint)."""
    from softbot.studies.kinds.walk_answers import load

    doc = copy.deepcopy(load_example("bristle_robot.toml") if doc is None else doc)
    if feet is not None:
        doc["feet"] = [{"node": n, "friction": doc["feet"][0]["friction"]} for n in feet]
    if friction is not None:
        for f in doc["feet"]:
            f["friction"] = friction
    if waveform is not None:
        doc["walk"]["waveform"] = waveform
    return load(doc)


def pair(name: str) -> tuple[float, float, float, float]:
    p = get_friction(name)
    vals = (p.mu_static_forward, p.mu_static_backward, p.mu_kinetic_forward, p.mu_kinetic_backward)
    if any(v is None for v in vals):
        raise ValueError(f"{name} lacks coefficients")
    return tuple(float(v) for v in vals if v is not None)  # type: ignore[return-value]


def with_friction(r: WalkingRobot, mu: tuple[float, float, float, float]) -> WalkingRobot:
    """Every foot of ``r`` on the pair ``mu`` = (static fwd, static bwd, kinetic fwd, kinetic bwd)."""
    feet = tuple(replace(f, mu=tuple(float(x) for x in mu), friction_name="custom") for f in r.feet)
    return replace(r, feet=feet)


def ratio_pair(ratio: float, backward: float | None = None) -> tuple[float, float, float, float]:
    """A pair with μ_forward = μ_backward / ratio (static), kinetic = 0.8 × static; ``backward``
    (the gripping direction) defaults to the representative steel value 0.90, so ratio 1 is an
    isotropic pad of the same grip (low isotropic friction lets the body fly: see the docs)."""
    sb = pair(STEEL)[1] if backward is None else backward
    sf = sb / ratio
    return (sf, sb, KINETIC_RATIO * sf, KINETIC_RATIO * sb)


def speeds(r: WalkingRobot, freqs: Any, amplitude: float = AMPLITUDE, steps: int | None = None,
           cycles: int | None = CYCLES, measure: int | None = MEASURE, check_peak: bool = False) -> list[gait.Gait]:
    """Gaits of ``r`` at each drive frequency [Hz] (amplitude in N), one vmap; ``steps``, ``cycles`` and
    ``measure`` by default the engine's (see above); ``check_peak``: the fastest gait rerun at half the
    time step (its ``dt_sensitivity``; ``not_converged`` over 10 %)."""
    f = np.atleast_1d(np.asarray(freqs, float))
    p = gait.prepare(r)
    n = steps_for(p, float(f.min())) if steps is None else steps
    gs = gait.walk_batch(p, f, np.full(len(f), float(amplitude)), steps_per_cycle=n, cycles=cycles,
                         measure_cycles=measure)
    if check_peak:
        gs = list(gait.peak_checked(gait.SpeedCurve(tuple(gs)), p, cycles=cycles, measure_cycles=measure).gaits)
    return gs


def flag_summary(gs: list[gait.Gait]) -> dict[str, float]:
    """Each validity flag the gaits raise, with its largest value (empty: every run inside the model)."""
    out: dict[str, float] = {}
    for g in gs:
        for fl in g.flags:
            v = float(fl.value)
            if fl.name not in out or (v > out[fl.name]):  # a flag without a value (nan) stays nan
                out[fl.name] = v
    return out


def speed_curve(waveform: str = "onoff", amplitude: float = AMPLITUDE, freqs: Any = None,
                friction: str | None = None, feet: tuple[str, ...] | None = None, doc: dict[str, Any] | None = None,
                walking_robot: WalkingRobot | None = None, **kw: Any) -> dict[str, Any]:
    """Speed against drive frequency: ``freq_hz``, ``speed_m_s``, ``regime``, ``jumping``, the peak, and
    ``flags`` (flag name -> largest value over the curve; ``peak_flags`` those of the peak's run)."""
    f = np.arange(5.0, 30.0001, 0.5) if freqs is None else np.asarray(freqs, float)
    r = walking_robot if walking_robot is not None else robot(friction, waveform, feet, doc)
    gs = speeds(r, f, amplitude, **kw)
    v = np.array([g.speed for g in gs])
    i = int(np.argmax(np.abs(v)))
    return {
        "speed_sem_m_s": np.array([g.speed_sem for g in gs]), "dt_sensitivity": [g.dt_sensitivity for g in gs],
        "measured_cycles": gs[0].measured_cycles,
        "flags": flag_summary(gs), "peak_flags": flag_summary([gs[i]]), "peak_at_edge": i in (0, len(f) - 1),
        "steps_per_cycle": gs[0].steps_per_cycle, "speed_spread_m_s": np.array([g.speed_spread for g in gs]),
        "waveform": waveform, "amplitude_n": float(amplitude), "freq_hz": f, "speed_m_s": v,
        "regime": [g.regime for g in gs], "jumping": np.array([g.jumping for g in gs]),
        "flight_height_m": np.array([g.flight_height for g in gs]),
        "steady": np.array([g.steady for g in gs]),
        "peak_freq_hz": float(f[i]), "peak_speed_m_s": float(v[i]),
    }


def anisotropy_sensitivity(ratios: Any = (1.0, 1.1, 1.5, 2.0, 3.0, 5.0), freqs: Any = (10.0, 17.0, 23.0),
                           waveform: str = "onoff", amplitude: float = AMPLITUDE, **kw: Any) -> dict[str, Any]:
    """Speed [m/s] at each (ratio, frequency): μ_backward held at the steel value 0.90, μ_forward =
    0.90 / ratio (``ratio_pair``)."""
    base = robot(None, waveform)
    rs = np.asarray(ratios, float)
    out = np.zeros((len(rs), len(np.atleast_1d(freqs))))
    for i, ratio in enumerate(rs):
        out[i] = [g.speed for g in speeds(with_friction(base, ratio_pair(float(ratio))), freqs, amplitude, **kw)]
    return {"ratio": rs, "freq_hz": np.asarray(freqs, float), "speed_m_s": out, "waveform": waveform}


def on_pads_modes(doc: dict[str, Any] | None = None) -> dict[str, float]:
    """Symmetric fundamental [Hz] of the frame under each support scheme (no walking tables)."""
    from softbot.analyses.modes import modes
    from softbot.robotfile.frame_robot import load as load_frame

    doc = load_example("bristle_robot.toml") if doc is None else doc
    schemes = {
        ROLLERS_D: doc["supports"],
        ON_PADS: [{"node": "P", "fix": ["y"]}, {"node": "P2", "fix": ["y"]}, {"node": "F", "fix": ["x"]}],
        FLAT_PADS: [*({"node": n, "fix": ["y"]} for n in ("A", "B", "A2", "B2")), {"node": "F", "fix": ["x"]}],
    }
    out = {}
    for label, sup in schemes.items():
        d = {k: v for k, v in copy.deepcopy(doc).items() if k not in ("actuators", "feet", "walk")}
        d["supports"] = sup
        ms = modes(load_frame(d).model, n=4)
        sym = [f for f, s in zip(ms.frequencies_hz, ms.symmetry, strict=True) if s == "symmetric"]
        out[label] = float(sym[0]) if sym else float("nan")
    out[FREE] = float(gait.natural_frequencies_hz(gait.prepare(robot(doc=doc)))[0])
    return out


ROLLERS_D = "paper: rollers at D, D' (F held in x)"
ON_PADS = "on the pads: P, P' sliding (rollers; F held in x)"
FLAT_PADS = "pads held flat: A, B and A', B' sliding (F held in x)"
FREE = "free (in flight)"
PEAK_FREQS = np.arange(8.0, 32.0001, 0.5)  # Hz: the peak searches of the layout and payload curves


def peaks(robots: list[WalkingRobot], freqs: Any = PEAK_FREQS, amplitude: float = AMPLITUDE) -> list[dict[str, Any]]:
    """Each robot's speed peak over ``freqs`` (robots of one mode count, one vmap): ``peak_freq_hz``,
    ``peak_speed_m_s``, ``peak_at_edge``, ``flags`` (largest value of each over the curve)."""
    f = np.asarray(freqs, float)
    preps = [gait.prepare(r) for r in robots]
    n = max(steps_for(p, float(f.min())) for p in preps)
    out = []
    for gs in gait.walk_designs(preps, f, np.full(len(f), float(amplitude)), steps_per_cycle=n):
        v = np.array([g.speed for g in gs])
        i = int(np.argmax(v))
        out.append({"peak_freq_hz": float(f[i]), "peak_speed_m_s": float(v[i]), "peak_at_edge": i in (0, len(f) - 1),
                    "speed_m_s": v, "flags": flag_summary(gs), "peak_flags": flag_summary([gs[i]])})
    return out


PAD_OFFSETS = (-0.025, -0.015, -0.01, -0.005, 0.0, 0.005)  # m, x_P - x_D (> 0 inboard)


def pad_position_study(offsets: Any = PAD_OFFSETS) -> dict[str, Any]:
    """How the on-pads fundamental, the walking peak and its speed move with the pads' position
    relative to D, with the depth of B re-identified at each so that rollers at D still give 22.79 Hz
    (softbot.studies.papers.bristle_layout.layout_at_offset)."""
    from softbot.studies.papers import bristle_layout as bl

    lays = [bl.layout_at_offset(float(o)) for o in offsets]
    pk = peaks([robot(doc=lay["doc"]) for lay in lays])
    return {"pad_offset_m": np.asarray(offsets, float),
            "depth_m": np.array([lay["depth_m"] for lay in lays]),
            "L_BD_m": np.array([lay["L_BD_m"] for lay in lays]),
            "f_rollers_hz": np.array([lay["f_rollers_hz"] for lay in lays]),
            "f_pads_hz": np.array([lay["f_pads_hz"] for lay in lays]),
            "peak_freq_hz": np.array([p["peak_freq_hz"] for p in pk]),
            "peak_speed_m_s": np.array([p["peak_speed_m_s"] for p in pk]),
            "peak_at_edge": [p["peak_at_edge"] for p in pk], "flags": [p["flags"] for p in pk]}


PAYLOADS = (0.0, 2.5e-3, 5e-3, 7.5e-3, 9e-3, 12.5e-3, 15e-3, 20e-3)  # kg


def payload_study(payloads: Any = PAYLOADS) -> dict[str, Any]:
    """On-pads fundamental and walking peak against the payload at F (a prediction: nothing tuned)."""
    from softbot.studies.papers.examples import load_example as load

    docs = [load("bristle_robot.toml", payload=f"{1e3 * float(m)!r} g") for m in payloads]
    modes_ = [on_pads_modes(d) for d in docs]
    pk = peaks([robot(doc=d) for d in docs])
    return {"payload_kg": np.asarray(payloads, float),
            "f_rollers_hz": np.array([m[ROLLERS_D] for m in modes_]),
            "f_pads_hz": np.array([m[ON_PADS] for m in modes_]),
            "peak_freq_hz": np.array([p["peak_freq_hz"] for p in pk]),
            "peak_speed_m_s": np.array([p["peak_speed_m_s"] for p in pk]),
            "peak_at_edge": [p["peak_at_edge"] for p in pk], "flags": [p["flags"] for p in pk]}


def computed(memo: Memo | None = None) -> Mapping[str, Any]:
    """Every number the docs, demo and reproduction table report (51-point vmaps over 5-30 Hz, 0.5 Hz apart,
    the pad-position and payload peak searches; a minute or two on 2 cores). Frozen; kept in ``memo``
    (softbot.studies.engines.memo) where one is given, keyed by the example file's contents."""
    return once(memo, ("bristle_walk computed", repr(load_example("bristle_robot.toml"))), _computed)


def _computed() -> dict[str, Any]:
    from softbot.studies.papers import bristle_layout as bl

    res: dict[str, Any] = {}
    res["layout"] = bl.identify()
    res["onoff"] = speed_curve("onoff", AMPLITUDE, check_peak=True)
    res["sine"] = speed_curve("sine", AMPLITUDE / 2)  # the unipolar sine of the same range: 0.125 N (1 + sin)
    res["resin"] = speed_curve("onoff", AMPLITUDE, friction=RESIN)
    res["reversed"] = speed_curve("onoff", AMPLITUDE, friction=REVERSED)
    # the drive that gives the 1 mm static stroke of Eq. 17's normalisation (softbot's frame: 0.212 N)
    from softbot.analyses.frame_response import response as frame_response
    from softbot.robotfile.frame_robot import load as load_frame

    fr = load_frame(load_example("bristle_robot.toml"))
    res["stroke_force_n"] = frame_response(fr, np.array([5.0])).force_n
    res["onoff_stroke"] = speed_curve("onoff", res["stroke_force_n"])
    res["pad_edges"] = speed_curve("onoff", AMPLITUDE, feet=PAD_EDGES)
    res["sensitivity"] = anisotropy_sensitivity()
    res["modes"] = on_pads_modes()
    res["pad_position"] = pad_position_study()
    res["payload"] = payload_study()
    return res
