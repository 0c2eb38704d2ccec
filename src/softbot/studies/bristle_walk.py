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
from dataclasses import replace
from functools import lru_cache
from typing import Any

import numpy as np

from softbot.analyses import gait
from softbot.frictiondata import get_friction
from softbot.models.walker import WalkingRobot
from softbot.studies.examples import load_example

STEEL = "steel_bristle_pad_representative"
RESIN = "resin_bristle_pad_representative"
REVERSED = "reversed_bristle_pad_representative"
KINETIC_RATIO = 0.8  # kinetic / static of the representative pairs
MEASURED = (23.0, 0.047)  # Hz, m/s: the unloaded robot's measured speed peak (sec. 3)
AMPLITUDE = 0.25  # N: the paper's drive force (sec. 2.5)

# Engine settings of the studies (the file's are 400 steps, 40 cycles): checked against them in the
# tests (tests/test_bristle_walk.py); with the steel pair 200 steps per cycle change the speed by < 2 %
# at 17 and 23 Hz (800 steps: 71.3 and 50.6 mm/s). The near-isotropic pairs walk by a small difference
# of large slips and need FINE_STEPS: at 200 steps their speed is up to 1.8x the converged one
# (400 and 800 steps agree to 10 %).
STEPS = 200
FINE_STEPS = 400
CYCLES = 24
MEASURE = 8


POINT_FEET = ("A", "A2")  # the file's feet: each side's two pads as one point contact at A
PAD_EDGES = ("A", "B", "A2", "B2")  # the pad's footprint along A-B as two contacts (it can rock)


def robot(friction: str | None = None, waveform: str | None = None,
          feet: tuple[str, ...] | None = None) -> WalkingRobot:
    """The walking robot of the example file, optionally on another friction entry, waveform or set
    of foot nodes (``PAD_EDGES``: contacts at both ends of A-B, the steel pad's 9 mm footprint)."""
    from softbot.studies.walking import load

    doc = copy.deepcopy(load_example("bristle_robot.toml"))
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


def speeds(r: WalkingRobot, freqs: Any, amplitude: float = AMPLITUDE, steps: int = STEPS, cycles: int = CYCLES,
           measure: int = MEASURE) -> list[gait.Gait]:
    """Gaits of ``r`` at each drive frequency [Hz] (amplitude in N), one vmap."""
    f = np.atleast_1d(np.asarray(freqs, float))
    p = gait.prepare(r)
    return gait.walk_batch(p, f, np.full(len(f), float(amplitude)), steps_per_cycle=steps, cycles=cycles,
                           measure_cycles=measure)


def speed_curve(waveform: str = "onoff", amplitude: float = AMPLITUDE, freqs: Any = None,
                friction: str | None = None, feet: tuple[str, ...] | None = None, **kw: Any) -> dict[str, Any]:
    """Speed against drive frequency: ``freq_hz``, ``speed_m_s``, ``regime``, ``jumping``, the peak."""
    f = np.arange(5.0, 30.0001, 0.5) if freqs is None else np.asarray(freqs, float)
    gs = speeds(robot(friction, waveform, feet), f, amplitude, **kw)
    v = np.array([g.speed for g in gs])
    i = int(np.argmax(np.abs(v)))
    return {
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


def on_pads_modes() -> dict[str, float]:
    """Symmetric fundamental [Hz] of the frame under each support scheme (no walking tables)."""
    from softbot.analyses.modes import modes
    from softbot.robotfile.frame_robot import load as load_frame

    doc = load_example("bristle_robot.toml")
    schemes = {
        "paper: rollers at D, D' (F held in x)": doc["supports"],
        "point feet A, A' sliding (rollers; F held in x)": [
            {"node": "A", "fix": ["y"]}, {"node": "A2", "fix": ["y"]}, {"node": "F", "fix": ["x"]}],
        "pads held flat: A, B and A', B' sliding (F held in x)": [
            *({"node": n, "fix": ["y"]} for n in ("A", "B", "A2", "B2")), {"node": "F", "fix": ["x"]}],
    }
    out = {}
    for label, sup in schemes.items():
        d = {k: v for k, v in copy.deepcopy(doc).items() if k not in ("actuators", "feet", "walk")}
        d["supports"] = sup
        ms = modes(load_frame(d).model, n=4)
        sym = [f for f, s in zip(ms.frequencies_hz, ms.symmetry, strict=True) if s == "symmetric"]
        out[label] = float(sym[0]) if sym else float("nan")
    out["free (in flight)"] = float(gait.natural_frequencies_hz(gait.prepare(robot()))[0])
    return out


@lru_cache(maxsize=1)
def computed() -> dict[str, Any]:
    """Every number the docs, demo and reproduction table report (51-point vmaps over 5-30 Hz, 0.5 Hz apart;
    about 20 s on 2 cores, most of it compilation)."""
    res: dict[str, Any] = {}
    res["onoff"] = speed_curve("onoff", AMPLITUDE)
    res["sine"] = speed_curve("sine", AMPLITUDE / 2)  # the unipolar sine of the same range: 0.125 N (1 + sin)
    res["resin"] = speed_curve("onoff", AMPLITUDE, friction=RESIN, steps=FINE_STEPS)
    res["reversed"] = speed_curve("onoff", AMPLITUDE, friction=REVERSED, steps=FINE_STEPS)
    # the drive that gives the 1 mm static stroke of Eq. 17's normalisation (softbot's frame: 0.212 N)
    from softbot.analyses.frame_response import response as frame_response
    from softbot.robotfile.frame_robot import load as load_frame

    fr = load_frame(load_example("bristle_robot.toml"))
    res["stroke_force_n"] = frame_response(fr, np.array([5.0])).force_n
    res["onoff_stroke"] = speed_curve("onoff", res["stroke_force_n"])
    res["pad_edges"] = speed_curve("onoff", AMPLITUDE, feet=PAD_EDGES)
    res["sensitivity"] = anisotropy_sensitivity()
    res["modes"] = on_pads_modes()
    return res
