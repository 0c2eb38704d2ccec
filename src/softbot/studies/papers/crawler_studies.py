"""The spike crawler's parameter studies as the paper ran them (Wang et al. 2021, Sec. 3), on the
walking engine: leg length x leg angle with each design driven at its own speed peak (Fig. 6-7),
voltage 0-400 V at 240 Hz (Fig. 8), spike angle (Fig. 4b), the foot's step (Fig. 9), and the
frame's resonances (Fig. 10).

Everything here is a prediction from stated facts and the documented inferences of
``examples/piezo_crawler.toml``; no value is fitted to a result of the paper. ``report_numbers``
gathers what the report's crawler section shows (``softbot.interfaces.report.crawler`` draws it).
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from softbot.analyses import gait
from softbot.analyses.modes import modes
from softbot.robotfile.document import with_values
from softbot.robotfile.frame import builder_from_doc
from softbot.studies.engines.memo import Memo, once
from softbot.studies.kinds.walk_answers import free_document, load
from softbot.studies.papers import crawler_identify as ci
from softbot.studies.papers.examples import load_example

LEGS_MM = ci.LEGS_MM
ANGLES_DEG = ci.ANGLES_DEG
SPIKES_DEG = (30, 40, 50, 60)
# the window searched for each design's speed peak: 0.5-2x of both the feet-held (223-262 Hz at 2 mm)
# and the free symmetric modes (240 Hz at the identified body, 344 Hz at 2 mm), every 10 Hz
PEAK_FREQS = np.arange(110.0, 701.0, 10.0)
VOLTS = np.arange(0.0, 401.0, 20.0)


def example_doc() -> dict[str, Any]:
    return load_example("piezo_crawler.toml")


def design_doc(leg_mm: float, angle_deg: float, **more: str) -> dict[str, Any]:
    more = {k: v for k, v in more.items() if v is not None}
    return with_values(example_doc(), {"leg_length": f"{leg_mm} mm", "leg_angle": f"{angle_deg} deg", **more})


def held_modes_hz(doc: dict[str, Any], n: int = 4) -> tuple[np.ndarray, tuple[str | None, ...]]:
    """Modes of the full frame with both feet held (x, y): the paper's COMSOL-style 'working mode'
    candidates; the free frame is what the engine walks with."""
    d = copy.deepcopy(free_document(doc))
    d["supports"] = [{"node": f["node"], "fix": ["x", "y"]} for f in d.get("feet", [])]
    fb, _, _ = builder_from_doc(d)
    ms = modes(fb.build(), n=n)
    return np.asarray(ms.frequencies_hz), ms.symmetry


def held_working_hz(doc: dict[str, Any]) -> float:
    f, sym = held_modes_hz(doc)
    s = [x for x, k in zip(f, sym, strict=True) if k == "symmetric"]
    return float(s[0]) if s else float("nan")


def leg_study(voltage: float = 120.0, body: str | None = None, memo: Memo | None = None) -> Mapping[str, Any]:
    """Each of the 16 leg designs at its own speed peak within PEAK_FREQS (one batch); ``body`` the
    body thickness (e.g. "1.43 mm"; None: the file's). Frozen; kept in ``memo`` where one is given."""
    return once(memo, ("crawler leg_study", voltage, body, ci._example_key()), lambda: _leg_study(voltage, body))


def _leg_study(voltage: float, body: str | None) -> dict[str, Any]:
    preps = [gait.prepare(load(design_doc(L, a, voltage=f"{voltage} V", body_thickness=body)))  # type: ignore[arg-type]
             for L in LEGS_MM for a in ANGLES_DEG]
    res = gait.walk_designs(preps, PEAK_FREQS, np.full(len(PEAK_FREQS), voltage))
    shape = (len(LEGS_MM), len(ANGLES_DEG))
    speed = np.zeros(shape)
    peak_f = np.zeros(shape)
    jumping = np.zeros(shape, bool)
    at240 = np.zeros(shape)
    curves: dict[tuple[int, int], list[gait.Gait]] = {}
    k240 = int(np.argmin(np.abs(PEAK_FREQS - 240.0)))
    for d, gs in enumerate(res):
        i, j = divmod(d, len(ANGLES_DEG))
        v = np.array([g.speed for g in gs])
        k = int(np.argmax(v))
        speed[i, j], peak_f[i, j], jumping[i, j] = v[k], gs[k].frequency_hz, gs[k].jumping
        at240[i, j] = v[k240]
        curves[(i, j)] = gs
    working = np.array([[held_working_hz(design_doc(L, a, body_thickness=body))  # type: ignore[arg-type]
                         for a in ANGLES_DEG] for L in LEGS_MM])
    peaks = [gs[int(np.argmax([g.speed for g in gs]))] for gs in res]
    bi, bj = (int(x) for x in np.unravel_index(int(np.argmax(speed)), shape))
    at_edge = np.array([k in (0, len(PEAK_FREQS) - 1) for k in (int(np.argmax([g.speed for g in gs])) for gs in res)])
    return {"speed": speed, "peak_freq": peak_f, "jumping": jumping, "speed_240": at240, "curves": curves,
            "held_working_hz": working, "fastest": (LEGS_MM[bi], ANGLES_DEG[bj]), "voltage": voltage,
            "peak_gaits": peaks, "at_edge": at_edge.reshape(shape)}


def voltage_study(leg_mm: float, angle_deg: float, frequency: float = 240.0, body: str | None = None,
                  memo: Memo | None = None) -> Mapping[str, Any]:
    """One design's speed, jumping, flight and step over VOLTS at ``frequency`` (frozen; kept in ``memo``)."""
    return once(memo, ("crawler voltage_study", leg_mm, angle_deg, frequency, body, ci._example_key()),
                lambda: _voltage_study(leg_mm, angle_deg, frequency, body))


def _voltage_study(leg_mm: float, angle_deg: float, frequency: float, body: str | None) -> dict[str, Any]:
    robot = load(design_doc(leg_mm, angle_deg, frequency=f"{frequency} Hz", body_thickness=body))  # type: ignore[arg-type]
    p = gait.prepare(robot)
    gs = gait.walk_batch(p, np.full(len(VOLTS), frequency), VOLTS)
    return {"volts": VOLTS, "gaits": gs, "speed": np.array([g.speed for g in gs]),
            "jumping": np.array([g.jumping for g in gs]),
            "flight": np.array([float(np.max(g.flight_fraction)) for g in gs]),
            "step": np.array([float(np.mean(g.step_mean)) for g in gs])}


def spike_study(leg_mm: float, angle_deg: float, frequency: float, voltage: float = 120.0,
                body: str | None = None, memo: Memo | None = None) -> Mapping[str, Any]:
    """One design's gait at each of SPIKES_DEG (frozen; kept in ``memo``)."""
    return once(memo, ("crawler spike_study", leg_mm, angle_deg, frequency, voltage, body, ci._example_key()),
                lambda: _spike_study(leg_mm, angle_deg, frequency, voltage, body))


def _spike_study(leg_mm: float, angle_deg: float, frequency: float, voltage: float, body: str | None) -> dict[str, Any]:
    gs = []
    for s in SPIKES_DEG:
        r = load(design_doc(leg_mm, angle_deg, spike_angle=f"{s} deg", body_thickness=body))  # type: ignore[arg-type]
        gs.append(gait.walk(r, frequency=frequency, amplitude=voltage, check_dt=True))
    return {"spikes": SPIKES_DEG, "gaits": gs, "speed": np.array([g.speed for g in gs])}


def threshold_voltage(volts: np.ndarray, steps: np.ndarray, resolution: float = 1e-6) -> float | None:
    """The lowest voltage of the grid from which the robot advances more than ``resolution`` per
    cycle (1 um: the paper's laser rangefinder resolves the 60 um step; 1 um is far below it)."""
    moving = np.abs(steps) > resolution
    if not np.any(moving):
        return None
    return float(volts[int(np.argmax(moving))])


@dataclass(frozen=True)
class CrawlerReport:
    legs: Mapping[str, Any]  # leg_study at 120 V
    fastest: tuple[int, int]  # (leg mm, angle deg) of the robot shown: the prototype of Table 1
    robot: Any  # that design, loaded
    prepared: Any  # gait.prepare of it
    free_hz: np.ndarray  # free-frame natural frequencies
    held_hz: np.ndarray  # modes with both feet held
    held_symmetry: tuple[str | None, ...]
    at_40v: list[gait.Gait]  # its speed curve over PEAK_FREQS at 40 V
    voltage: Mapping[str, Any]  # voltage_study at 240 Hz
    gait_240: gait.Gait  # its gait at 240 Hz, 120 V, with trajectories


def report_numbers(memo: Memo | None = None) -> CrawlerReport:
    """The crawler section's numbers, on the same code path as ``reproduce piezo-crawler``: the
    prototype of Table 1 (60 mm / 30 deg) with its identified body thickness
    (softbot.studies.papers.crawler_identify), its modes, speed curves, voltage study and gait at the
    paper's operating point (240 Hz, 120 V), and the leg study at the same body. ``memo``: shared with
    the reproduction (``reproduce.piezo_crawler.run``), each study runs once."""
    body = f"{ci.identified_thickness(memo):.4f} mm"
    legs = leg_study(120.0, body, memo)
    L, a = ci.PROTOTYPE
    robot = load(design_doc(L, a, body_thickness=body))
    p = gait.prepare(robot)
    held, sym = held_modes_hz(design_doc(L, a, body_thickness=body))
    return CrawlerReport(
        legs=legs, fastest=(L, a), robot=robot, prepared=p, free_hz=gait.natural_frequencies_hz(p), held_hz=held,
        held_symmetry=sym, at_40v=gait.walk_batch(p, PEAK_FREQS, np.full(len(PEAK_FREQS), 40.0)),
        voltage=voltage_study(L, a, 240.0, body, memo),
        gait_240=gait.walk(robot, frequency=240.0, amplitude=120.0, trajectories=True, prepared=p),
    )
