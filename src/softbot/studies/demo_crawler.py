"""Demo section: the piezoelectric spike crawler (Wang et al. 2021)."""

from __future__ import annotations

import html
from pathlib import Path

import numpy as np

from softbot.models import crawler as cr
from softbot.robots import with_values
from softbot.studies.demo import Section
from softbot.studies.reproduce import piezo_crawler as rep


def run(out_dir: Path) -> Section:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from softbot.interfaces.files import atomic_savefig

    out = Path(out_dir)
    doc = rep.example_doc()
    sec = Section(title="Piezoelectric spike crawler (Wang et al., Micromachines 2021)")
    c = cr.load(doc)
    sec.paragraphs.append(html.escape(
        f"Example robot (examples/piezo_crawler.toml): leg {c.spec.leg_length * 1e3:g} mm at "
        f"{np.degrees(c.spec.leg_angle):g} deg, spikes {np.degrees(c.spec.spike_angle):g} deg, "
        f"{c.total_mass * 1e3:.2f} g (inferred from the dimensions and densities). Lumped modes "
        f"with the feet on the ground: {', '.join(f'{f:.0f}' for f in c.modes_hz)} Hz; working mode "
        f"(feet spreading) {c.resonance_hz:.0f} Hz. Each point is a stick-slip simulation with exact "
        "stick/slip transitions, lift-off and plastic touch-down."
    ))

    # speed vs frequency around resonance, 60 and 120 V
    freqs = c.resonance_hz * np.linspace(0.3, 2.0, 35)
    fig, ax = plt.subplots(figsize=(6.5, 4))
    for U in (60.0, 120.0):
        rs = cr.walk_many(c, freqs, U)
        sp = np.array([r.speed_mm_s for r in rs])
        lift = np.array([r.lift_off for r in rs])
        ax.plot(freqs, sp, "o-", ms=3, label=f"{U:g} V")
        ax.plot(freqs[lift], sp[lift], "kx", ms=5)
    ax.axvline(c.resonance_hz, color="grey", ls=":", label="working mode (lumped)")
    ax.set_xlabel("drive frequency [Hz]")
    ax.set_ylabel("speed [mm/s]")
    ax.set_title("speed vs frequency (x: feet lift off)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    atomic_savefig(fig, out / "crawler_speed_frequency.png")
    plt.close(fig)
    sec.images.append(("crawler_speed_frequency.png", "Speed versus drive frequency around resonance"))

    # trajectories (Figs. 3d and 9)
    r = cr.walk(c, frequency=240.0, voltage=120.0, trajectories=True)
    tr = r.trajectories or {}
    fig, ax = plt.subplots(figsize=(6.5, 4))
    for key, label in (("right_x_um", "right foot"), ("left_x_um", "left foot"),
                       ("centre_of_mass_x_um", "centre of mass")):
        ax.plot(tr["t_ms"], tr[key], label=label)
    ax.set_xlabel("t [ms]")
    ax.set_ylabel("x [um]")
    ax.set_title(f"feet and centre of mass, 240 Hz 120 V: {r.step_um:.1f} um per cycle")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    atomic_savefig(fig, out / "crawler_trajectories.png")
    plt.close(fig)
    sec.images.append(("crawler_trajectories.png", "Foot and centre-of-mass trajectories (cf. Figs. 3d, 9)"))

    # leg length x angle at resonance (Figs. 6-7), voltage (Fig. 8)
    grid = np.array(rep._resonance_angle_trend())
    s = rep.study()
    fig, (a0, a1, a2) = plt.subplots(1, 3, figsize=(16, 4))
    src = "frame FEM" if c.fem_modes_hz else "lumped model"
    for j, ang in enumerate(rep.ANGLES_DEG):
        a0.plot(rep.LEGS_MM, s["resonance_grid"][:, j], "o-", label=f"{ang} deg")
    a0.set_xlabel("leg length [mm]")
    a0.set_ylabel(f"working mode [Hz] ({src})")
    a0.axhline(240.0, color="grey", ls=":", label="paper: 240 Hz")
    a0.legend(title="leg angle", fontsize=8)
    a0.grid(alpha=0.3)
    for j, ang in enumerate(rep.ANGLES_DEG):
        a1.plot(rep.LEGS_MM, grid[:, j], "o-", label=f"{ang} deg")
    a1.set_xlabel("leg length [mm]")
    a1.set_ylabel("speed at resonance, 120 V [mm/s]")
    a1.legend(title="leg angle", fontsize=8)
    a1.grid(alpha=0.3)
    a2.plot(s["volts"], s["volt_speeds"], "o-", ms=3)
    lift = s["volt_lift"]
    a2.plot(s["volts"][lift], s["volt_speeds"][lift], "kx", label="lift-off")
    L1, ang = s["best"]
    a2.set_xlabel("voltage amplitude [V]")
    a2.set_ylabel("speed at 240 Hz [mm/s]")
    a2.set_title(f"leg {L1} mm, {ang} deg (softbot's fastest at 240 Hz)", fontsize=9)
    a2.legend(fontsize=8)
    a2.grid(alpha=0.3)
    fig.tight_layout()
    atomic_savefig(fig, out / "crawler_legs_voltage.png")
    plt.close(fig)
    sec.images.append(("crawler_legs_voltage.png",
                       "Working-mode frequency (cf. Fig. 10c); leg length and angle (Figs. 6-7); voltage (Fig. 8)"))

    # spike angle (Fig. 4b)
    angles = (30, 40, 50, 60)
    speeds = [
        cr.walk(cr.load(with_values(doc, {"spike_angle": f"{a} deg", "frequency": "resonance"}))).speed_mm_s
        for a in angles
    ]
    fig, ax = plt.subplots(figsize=(5, 3.5))
    ax.bar([str(a) for a in angles], speeds)
    ax.set_xlabel("spike angle [deg]")
    ax.set_ylabel("speed at resonance, 120 V [mm/s]")
    atomic_savefig(fig, out / "crawler_spikes.png")
    plt.close(fig)
    sec.images.append(("crawler_spikes.png", "Speed versus spike angle (cf. Fig. 4b)"))

    rows = rep.run()
    sec.tables.append((
        ["quantity", "paper", "softbot", "unit", "tolerance", "within"],
        [[r.quantity, _f(r.paper), _f(r.softbot), r.unit, r.tolerance, _f(r.within)] for r in rows],
    ))
    return sec


def _f(v: object) -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)
