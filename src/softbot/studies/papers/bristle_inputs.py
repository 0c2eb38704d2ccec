"""What the bristle robot's walking numbers depend on: the headline numbers (speed peak, peak speed,
speed at 23 Hz) with each inferred input moved on its own, everything else at the file's values.

The inputs are the ones the paper does not state as numbers: the damping (the DEA's Kelvin-Voigt
constant A of Eq. 19, read with rate = omega, and the polystyrene's loss factor, stated as 0.04 but
from a handbook), the kinetic/static friction ratio of the representative pairs, the contact law
(restitution, and a compliant contact standing for the bristles), the pads' position relative to D
(softbot.studies.papers.bristle_walk.pad_position_study) and the drive's waveform and amplitude. The
variants are sensitivities, not fits: none is chosen by its speed.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from dataclasses import replace
from typing import Any

import numpy as np

from softbot.laws.contact import CompliantLaw
from softbot.laws.waveforms import Sine
from softbot.models.walker import WalkingRobot
from softbot.studies.engines.memo import Memo, once
from softbot.studies.papers import bristle_walk as bw
from softbot.studies.papers.examples import load_example

FREQS = np.arange(14.0, 30.0001, 1.0)  # Hz: the band around the resonance, 1 Hz apart


def _doc(**changes: Any) -> dict[str, Any]:
    d = copy.deepcopy(load_example("bristle_robot.toml"))
    for k, v in changes.items():
        if k == "loss_factor":
            for sec in d["sections"].values():
                sec["loss_factor"] = float(v)
        else:
            d["parameters"][k] = v
    return d


def _kinetic(r: WalkingRobot, ratio: float) -> WalkingRobot:
    sf, sb, _, _ = bw.pair(bw.STEEL)
    return bw.with_friction(r, (sf, sb, ratio * sf, ratio * sb))


def _compliant(r: WalkingRobot, k: float) -> WalkingRobot:
    s = r.settings
    return replace(r, settings=replace(s, contact=CompliantLaw(stiffness=float(k),
                                                               restitution=s.contact.restitution)))


def variants() -> list[tuple[str, str, WalkingRobot]]:
    """(input, value, robot) for every variant; the file's robot first."""
    base = bw.robot()
    out = [("file", "as the file", base)]
    out += [("DEA damping A (Eq. 19)", f"{f:g} x 2.94", bw.robot(doc=_doc(tau_A=f"{2.94 * f!r} s**-0.12")))
            for f in (0.5, 2.0)]
    out += [("polystyrene loss factor", f"{eta:g}", bw.robot(doc=_doc(loss_factor=eta))) for eta in (0.02, 0.08)]
    out += [("mu_k / mu_s", f"{k:g}", _kinetic(base, k)) for k in (0.6, 1.0)]
    bouncing = replace(base.settings, contact=replace(base.settings.contact, restitution=0.5))
    out += [("restitution", "0.5", replace(base, settings=bouncing))]
    out += [("contact", f"compliant {k:g} N/m", _compliant(base, k)) for k in (1e3, 1e4)]
    out += [("drive", "sine 0.125 N (1 + sin)", bw.robot(waveform="sine"))]
    return out


def sensitivity(memo: Memo | None = None) -> tuple[Mapping[str, Any], ...]:
    """One row per variant: ``input``, ``value``, ``peak_freq_hz``, ``peak_speed_m_s``, ``speed_23_m_s``,
    ``flags`` (largest value of each over the curve), ``peak_at_edge``; the pad-position rows from
    ``bristle_walk.pad_position_study`` (their own 8-32 Hz search) and the 0.212 N drive appended.
    Frozen; kept in ``memo`` (softbot.studies.engines.memo, shared with ``bristle_walk.computed``)."""
    return once(memo, ("bristle_inputs sensitivity", repr(load_example("bristle_robot.toml"))),
                lambda: _sensitivity(memo))


def _sensitivity(memo: Memo | None) -> list[dict[str, Any]]:
    vs = variants()
    groups: dict[tuple[Any, type], list[int]] = {}
    for i, (_, _, r) in enumerate(vs):
        groups.setdefault((r.waveform, type(r.settings.contact)), []).append(i)
    amp = {i: (bw.AMPLITUDE / 2 if vs[i][2].waveform == Sine() else bw.AMPLITUDE) for i in range(len(vs))}
    res: dict[int, dict[str, Any]] = {}
    for idx in groups.values():
        for a in sorted({amp[i] for i in idx}):
            sel = [i for i in idx if amp[i] == a]
            for i, pk in zip(sel, bw.peaks([vs[i][2] for i in sel], FREQS, a), strict=True):
                res[i] = pk
    k23 = int(np.argmin(np.abs(FREQS - 23.0)))
    rows = [{"input": vs[i][0], "value": vs[i][1], "peak_freq_hz": res[i]["peak_freq_hz"],
             "peak_speed_m_s": res[i]["peak_speed_m_s"], "speed_23_m_s": float(res[i]["speed_m_s"][k23]),
             "flags": res[i]["flags"], "peak_at_edge": res[i]["peak_at_edge"]} for i in range(len(vs))]
    w = bw.computed(memo)
    st = w["onoff_stroke"]
    j23 = int(np.argmin(np.abs(st["freq_hz"] - 23.0)))
    rows.append({"input": "drive", "value": f"on/off {st['amplitude_n']:.3f} N (1 mm static stroke)",
                 "peak_freq_hz": st["peak_freq_hz"], "peak_speed_m_s": st["peak_speed_m_s"],
                 "speed_23_m_s": float(st["speed_m_s"][j23]), "flags": st["flags"], "peak_at_edge": st["peak_at_edge"]})
    pp = w["pad_position"]
    for k, off in enumerate(pp["pad_offset_m"]):
        if abs(off) < 1e-9:
            continue
        rows.append({"input": "pad position x_P - x_D", "value": f"{1e3 * off:+g} mm",
                     "peak_freq_hz": float(pp["peak_freq_hz"][k]), "peak_speed_m_s": float(pp["peak_speed_m_s"][k]),
                     "speed_23_m_s": float("nan"), "flags": pp["flags"][k], "peak_at_edge": pp["peak_at_edge"][k]})
    return rows
