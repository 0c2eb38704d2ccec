"""Demo section: the resonant DEA bristle robot (Calabrese et al. 2019) — modes, Rayleigh, response,
speed, sweeps, friction pads, and the paper's numbers beside softbot's."""

from __future__ import annotations

import html
from pathlib import Path

import numpy as np

from softbot.studies.demo import Section


def run(out_dir: str | Path) -> Section:
    from softbot.frictiondata import friction_names, get_friction
    from softbot.interfaces.plots_frame import plot_modes, plot_response
    from softbot.models.frame_robot import modal_contributions
    from softbot.studies import frame_sweeps
    from softbot.studies.reproduce.bristle_robot import computed, load_doc
    from softbot.studies.reproduce.bristle_robot import run as rows

    out = Path(out_dir)
    c = computed()
    robot, ms = c["robot"], c["modes"]
    plot_modes(str(out / "bristle_modes.png"), robot.model, ms, title="bristle robot, m = 0: frame FEM modes")
    contrib = modal_contributions(robot, n=4)
    plot_response(
        str(out / "bristle_response.png"),
        c["loc"],
        contrib,
        rayleigh_hz=c["rayleigh"].frequency_hz,
        measured=(23.0, 0.047),
        title="bristle robot, m = 0: Eqs. 17-20 as stated (sine drive)",
    )
    doc = load_doc()
    pay = frame_sweeps.payload_sweep(doc, np.arange(0.0, 20.0001e-3, 0.1e-3))  # Δm = 0.1 g as the paper
    frame_sweeps.write_payload_sweep(pay, out, measured={0.0: 23.0})
    spd = frame_sweeps.speed_sweep(doc, [0.0, 9e-3])
    frame_sweeps.write_speed_sweep(spd, out, measured=(23.0, 0.047))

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
        for r in rows()
    ]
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
    modes_rows = [
        [str(m["mode"]), f"{m['frequency_hz']:.2f}", str(m["symmetry"]), f"{m['static_share']:+.3f}"]
        for m in contrib
    ]
    return Section(
        title="Resonant DEA bristle robot (Calabrese et al. 2019)",
        paragraphs=[
            html.escape(
                "A 2-D frame model of the robot (examples/bristle_robot.toml; inferences in "
                f"examples/bristle_robot.md): mode 1 at {ms.frequencies_hz[0]:.2f} Hz is {ms.symmetry[0]}, "
                f"mode 2 at {ms.frequencies_hz[1]:.2f} Hz is {ms.symmetry[1]}. The DEA's symmetric "
                f"force pair puts {contrib[0]['static_share']:.1%} of the stroke into mode 1 and nothing "
                "into the antisymmetric modes, which also leave the length D-D' unchanged: that is why "
                "only the first eigenfrequency matters for speed (the paper's Fig. 17 argument)."
            ),
            html.escape(
                "Rayleigh's quotient with the paper's six sub-systems and Eq. 6 as printed gives "
                f"{c['rayleigh'].frequency_hz:.2f} Hz (paper 24.29 Hz); with the transverse component it "
                f"gives {c['rayleigh_normal'].frequency_hz:.2f} Hz, an upper bound of the frame's "
                "fundamental."
            ),
            html.escape(
                "With the Kelvin-Voigt law of Eqs. 18-20 as stated, the DEA dashpot is stiffer than the "
                "structure (omega C_d ~ 750 N/m at 23 Hz) and the speed rises to the end of the 5-30 Hz "
                "range "
                f"({100 * c['loc'].peak_speed_m_s:.2f} cm/s at {c['loc'].peak_freq_hz:.1f} Hz) instead of "
                "peaking at 23 Hz: softbot reports this rather than tuning the damping "
                "(docs/bristle_robot.md)."
            ),
        ],
        images=[
            ("bristle_modes.png", "frame FEM mode shapes with their symmetry"),
            ("bristle_response.png", "stroke per cycle and speed v = δx f; dashed: modes, dotted: Rayleigh"),
            ("bristle_fig18_frequency_vs_payload.png", "fundamental frequency versus payload (cf. Fig. 18)"),
            ("bristle_fig16_speed.png", "speed versus drive frequency, m = 0 and 9 g, sine and square drive"),
        ],
        tables=[
            (["quantity", "paper", "softbot", "difference", "unit", "tolerance", "within"], table_rows),
            (["mode", "frequency (Hz)", "symmetry", "static share of the stroke"], modes_rows),
            (["pad", "bristle angle", "mass", "frictional anisotropy (as stated)", "locomotion"], pads),
        ],
    )


def _f(v: float | None) -> str:
    return "-" if v is None else f"{v:.4g}"
