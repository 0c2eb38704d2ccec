"""Demo section: the resonant DEA bristle robot (Calabrese et al. 2019) — modes, Rayleigh, response,
speed, sweeps, friction pads, the robot walking on its pads (the walking engine beside Eq. 17's
v = δx f), and the paper's numbers beside softbot's; the numbers come from
``softbot.studies.papers.bristle_studies.report_numbers``."""

from __future__ import annotations

import html
from pathlib import Path
from typing import Any

import numpy as np

from softbot.frictiondata import friction_names, get_friction
from softbot.interfaces import writers
from softbot.interfaces.plots_bristle_walk import plot_layout_and_payload, plot_sensitivity, plot_walk_speed
from softbot.interfaces.plots_frame import plot_modes, plot_response
from softbot.interfaces.report.section import Section
from softbot.studies.papers import bristle_walk as bw
from softbot.studies.papers.bristle_studies import report_numbers
from softbot.studies.papers.reproduce.bristle_robot import PAPER_K_D, paper_modal_mass_per_half


def run(out_dir: str | Path) -> Section:
    out = Path(out_dir)
    nums = report_numbers()
    c = nums.computed
    robot, ms = c["robot"], c["modes"]
    plot_modes(str(out / "bristle_modes.png"), robot.model, ms, title="bristle robot, m = 0: frame FEM modes")
    contrib = nums.contributions
    plot_response(
        str(out / "bristle_response.png"),
        c["loc"],
        contrib,
        rayleigh_hz=c["rayleigh_normal"].frequency_hz,
        measured=(23.0, 0.047),
        title="bristle robot, m = 0: Eq. 17, DEA rate read as omega (sine drive)",
    )
    writers.write_payload_sweep(nums.payload, out, measured={0.0: 23.0})
    writers.write_speed_sweep(nums.speed, out, measured=(23.0, 0.047))
    walk_paragraphs, walk_rows = _walking(out, c, nums.walking)
    plot_layout_and_payload(str(out / "bristle_layout_payload.png"), nums.walking["pad_position"],
                            nums.walking["payload"], bw.MEASURED)
    plot_sensitivity(str(out / "bristle_sensitivity.png"), nums.inputs, bw.MEASURED)
    sens_rows = [[r["input"], r["value"], f"{r['peak_freq_hz']:g}", f"{1e3 * r['peak_speed_m_s']:.1f}",
                  "-" if r["speed_23_m_s"] != r["speed_23_m_s"] else f"{1e3 * r['speed_23_m_s']:.1f}",
                  _flags(r["flags"])] for r in nums.inputs]

    table_rows = [
        [
            r.quantity,
            _f(r.paper),
            _f(r.softbot),
            _f(r.difference),
            r.unit,
            r.tolerance,
            {True: "yes", False: "NO", None: "-"}[r.within],
        ]
        for r in nums.rows
    ]
    pads = _pad_rows()
    modes_rows = [
        [str(m["mode"]), f"{m['frequency_hz']:.2f}", str(m["symmetry"]), f"{m['static_share']:+.3f}"]
        for m in contrib
    ]
    return Section(
        title="Resonant DEA bristle robot (Calabrese et al. 2019)",
        paragraphs=_model_paragraphs(c, contrib) + walk_paragraphs,
        images=[
            ("bristle_modes.png", "frame FEM mode shapes with their symmetry"),
            ("bristle_response.png", "stroke per cycle and speed v = δx f; dashed: modes, dotted: Rayleigh"),
            ("bristle_fig18_frequency_vs_payload.png", "fundamental frequency versus payload (cf. Fig. 18)"),
            ("bristle_fig16_speed.png", "speed versus drive frequency, m = 0 and 9 g, sine and square drive"),
            ("bristle_walk_speed.png", "walking engine on the pads (representative friction) beside Eq. 17's v = δx f"),
            ("bristle_layout_payload.png", "on-pads fundamental, walking peak, peak speed vs pad position and payload"),
            ("bristle_sensitivity.png", "walking peak and peak speed with each inferred input moved on its own"),
        ],
        tables=[
            (["quantity", "paper", "softbot", "difference", "unit", "tolerance", "within"], table_rows),
            (["mode", "frequency (Hz)", "symmetry", "static share of the stroke"], modes_rows),
            (["pad", "bristle angle", "mass", "frictional anisotropy (as stated)", "locomotion"], pads),
            (["friction pair (walking)", "drive", "speed peak (Hz)", "peak speed (mm/s)", "speed at 23 Hz (mm/s)",
              "validity"], walk_rows),
            (["inferred input", "value", "speed peak (Hz)", "peak speed (mm/s)", "speed at 23 Hz (mm/s)", "validity"],
             sens_rows),
        ],
    )



def _model_paragraphs(c: dict[str, Any], contrib: list[dict[str, Any]]) -> list[str]:
    """The identified model, its stiffness and modal mass, Rayleigh's two readings and the DEA's damping."""
    ms, ident, ro, rf = c["modes"], c["identification"], c["rates"]["omega"], c["rates"]["f"]
    return [
        html.escape(
            "A 2-D frame model of the robot (examples/bristle_robot.toml; every choice and its evidence "
            "in examples/bristle_robot.md). The one length no stated number fixes, L_BD, is identified "
            f"from the paper's FEM frequency with softbot fit: L_BD = {1e3 * ident.fitted['L_BD']:.2f} ± "
            f"{1e3 * ident.stderr['L_BD']:.3f} mm gives f1 = {ms.frequencies_hz[0]:.2f} Hz — an "
            "identification, not a reproduction. Mode 1 is "
            f"{ms.symmetry[0]}, mode 2 at {ms.frequencies_hz[1]:.2f} Hz is {ms.symmetry[1]}; the DEA's "
            f"symmetric force pair puts {contrib[0]['static_share']:.1%} of the stroke into mode 1 and "
            "nothing into the antisymmetric modes (the paper's Fig. 17 argument)."
        ),
        html.escape(
            f"Stiffness at D: {c['stiffness_D']:.0f} N/m per end from the stated values alone, against the "
            f"{PAPER_K_D:.0f} N/m the paper's 0.25 N for 1 mm implies; modal mass referred to D: "
            f"{1e3 * c['modal_mass_half']:.1f} g per half against the paper's implied "
            f"{1e3 * paper_modal_mass_per_half():.1f} g. Both 15 % low, so their ratio is the paper's."
        ),
        html.escape(
            "Rayleigh's quotient with the paper's six sub-systems: with the normal component w.n (the "
            f"reference reading) {c['rayleigh_normal'].frequency_hz:.2f} Hz, an upper bound of the FEM "
            f"(EF strain energy {c['rayleigh_normal'].strain['EF']:.0f} >= Castigliano minimum "
            f"{c['rayleigh_normal'].castigliano_min:.0f} J/m^2 per dx^2); with Eq. 6 as printed "
            f"(w_y sin a - w_x cos a) {c['rayleigh_printed'].frequency_hz:.2f} Hz, no bound "
            f"({c['rayleigh_printed'].strain['EF']:.0f} < {c['rayleigh_printed'].castigliano_min:.0f}). "
            "The paper: 24.29 Hz."
        ),
        html.escape(
            "Damping of the DEA (Eqs. 18-20): with the stretch rate read as omega = 2 pi f the DEA's loss "
            f"factor is {ro['loss_factor_23hz']:.2f} at 23 Hz (the order of an acrylic elastomer's tan "
            f"delta) and the speed peaks at {c['loc'].peak_freq_hz:.1f} Hz, "
            f"{1e3 * c['loc'].peak_speed_m_s:.1f} mm/s (measured: 23 Hz, 47 mm/s). As printed (rate = f) "
            f"the loss factor is {rf['loss_factor_23hz']:.1f}, the resonance is overdamped and the speed "
            f"rises to {1e3 * rf['loc'].peak_speed_m_s:.1f} mm/s at the {rf['loc'].peak_freq_hz:.0f} Hz "
            "end of the range."
        ),
    ]


def _pad_rows() -> list[list[str]]:
    """The bristle pads of the friction data, as stated."""
    pads = []
    for name in friction_names():
        if "bristle_pad" not in name:
            continue
        e = dict(get_friction(name).extra)
        pads.append(
            [
                name,
                str(e.get("bristle_angle", "")),
                str(e.get("pad_mass", "")),
                str(e.get("anisotropy", "")),
                "yes" if e.get("locomotion") else "no",
            ]
        )
    return pads

def _walking(out: Path, c: dict[str, Any], w: dict[str, Any]) -> tuple[list[str], list[list[str]]]:
    """The walking engine's speed curves (softbot.studies.papers.bristle_walk) beside Eq. 17's δx f."""
    curves = {
        "walk: steel (repr.), on/off 0.25 N": w["onoff"],
        "walk: steel (repr.), sine 0.125 N (1 + sin)": w["sine"],
        "walk: steel, pads as two contacts A, B": w["pad_edges"],
        "walk: resin (repr., ratio 1.1)": w["resin"],
        "walk: reversed > 35 deg (repr.)": w["reversed"],
    }
    m = w["modes"]
    f_pads = m[bw.ON_PADS]
    lay = w["layout"]
    plot_walk_speed(
        str(out / "bristle_walk_speed.png"),
        curves,
        {"Eq. 17 v = dx f, sine": c["loc"], "Eq. 17 v = dx f, square": c["loc_square"]},
        bw.MEASURED,
        {"on the pads P, P'": f_pads, "paper's scheme (rollers at D)": m[bw.ROLLERS_D]},
        title="bristle robot, m = 0: walking engine (free frame on its pads) and Eq. 17",
    )
    rows = []
    for label, cv in curves.items():
        k = int(np.argmin(np.abs(cv["freq_hz"] - 23.0)))
        rows.append([label, f"{cv['waveform']} {cv['amplitude_n']:.3g} N", f"{cv['peak_freq_hz']:g}",
                     f"{1e3 * cv['peak_speed_m_s']:.1f}", f"{1e3 * cv['speed_m_s'][k]:.1f}", _flags(cv["flags"])])
    sens = w["sensitivity"]
    j = int(np.argmin(np.abs(sens["freq_hz"] - 23.0)))
    on = w["onoff"]
    paragraphs = [
        html.escape(
            "Layout (softbot.studies.papers.bristle_layout): L_BD and the angle of B-D are identified together from "
            "two stated conditions, rollers at D give 22.79 Hz and the robot on its pads has the same fundamental (the "
            f"paper's scheme: D horizontal, the appendices turning about D). Result: L_BD = {1e3 * lay.L_BD:.2f} mm, "
            f"B-D at {lay.phi_deg:.2f} deg, the pads' centre {1e3 * abs(lay.pad_offset):.2f} mm from under D; rollers "
            f"at D {lay.f_rollers:.3f} Hz, on the pads {lay.f_pads:.3f} Hz. The earlier reading (pads 24.7 mm "
            "outboard) stood on its pads at 16.97 Hz."
        ),
        html.escape(
            "Walking (softbot walk examples/bristle_robot.toml): the free frame on its pads at P and P', the DEA as "
            "an on/off force pair 0-0.25 N between D and D' (the square-wave voltage; the force goes with V^2), "
            "impact contacts and directional Coulomb friction with a REPRESENTATIVE steel pair (mu_s 0.30 "
            "forward, 0.90 backward, kinetic 0.8 x; not measured: the paper gives the coefficients only in "
            f"bar charts). Predicted peak {1e3 * on['peak_speed_m_s']:.1f} mm/s at {on['peak_freq_hz']:g} Hz "
            f"({1e3 * on['speed_m_s'][int(np.argmin(np.abs(on['freq_hz'] - 23.0)))]:.1f} mm/s at 23 Hz); measured "
            f"47 mm/s at 23 Hz. The peak sits at the robot's fundamental on its pads, {f_pads:.2f} Hz. "
            f"Validity: {_flags(on['flags']) or 'clean'} (every walking run is outside the small-deflection "
            "envelope: the stroke at resonance is larger than the strip's thickness)."
        ),
        html.escape(
            "Speed at 23 Hz against the anisotropy ratio mu_b/mu_f (mu_b = 0.90 held): "
            + ", ".join(f"{r:g}: {abs(1e3 * v) if abs(v) < 5e-5 else 1e3 * v:.1f} mm/s"
                        for r, v in zip(sens["ratio"], sens["speed_m_s"][:, j], strict=True))
            + ". Isotropic pads do not move the robot (symmetry); the representative resin pair (ratio 1.1) "
            f"moves it at most {1e3 * float(np.max(np.abs(w['resin']['speed_m_s']))):.1f} mm/s (at the resonance), "
            "the reversed pair (> 35 deg) walks it backwards."
        ),
    ]
    return paragraphs, rows


def _flags(flags: dict[str, float]) -> str:
    """'' for clean runs, else 'outside the model: name value, ...'."""
    if not flags:
        return ""
    return "outside the model: " + ", ".join(k if v != v else f"{k} {v:.2f}" for k, v in sorted(flags.items()))


def _f(v: float | None) -> str:
    return "-" if v is None else f"{v:.4g}"
