"""Report section: the piezoelectric spike crawler (Wang et al. 2021) on the walking engine; the
numbers come from ``softbot.studies.papers.crawler_studies.report_numbers``."""

from __future__ import annotations

import html
from pathlib import Path
from typing import Any

from softbot.analyses import gait
from softbot.interfaces.report.section import Section
from softbot.studies.engines.memo import Memo
from softbot.studies.papers import crawler_studies as cs
from softbot.studies.papers.reproduce import piezo_crawler as rep


def run(out_dir: Path) -> Section:
    from softbot.interfaces.animate import gait_gif
    from softbot.interfaces.plots_walk import plot_speed_frequency

    out = Path(out_dir)
    sec = Section(title="Piezoelectric spike crawler (Wang et al., Micromachines 2021)")
    memo = Memo()  # the section's studies and the reproduction's rows share one run of each study
    nums = cs.report_numbers(memo)
    legs = nums.legs
    L, a = nums.fastest
    i, j = cs.LEGS_MM.index(L), cs.ANGLES_DEG.index(a)
    robot, p, free, held, sym = nums.robot, nums.prepared, nums.free_hz, nums.held_hz, nums.held_symmetry
    held_txt = ", ".join(f"{f:.0f} ({(k or '?')[0]})" for f, k in zip(held, sym, strict=True))
    sec.paragraphs.append(html.escape(
        f"A frame robot (examples/piezo_crawler.toml): the printed resin beam and legs as beam elements, the "
        f"PZT patch (d31 = -123 pC/N and 1/s11 = 81 GPa from PZT-4, which Table 2 identifies) as its bond's "
        f"force and moment pair, two spiked feet with the measured direction-dependent friction, gravity, and "
        f"unilateral contacts with plastic landing. The walking engine integrates the free frame's modal "
        f"reduction ({p.reduced.n} modes: 3 rigid, elastic, static corrections). The prototype Table 1 states "
        f"(202 x 20 x 30 mm) is {L} mm / {a} deg ({robot.model.total_mass * 1e3:.1f} g), its body thickness "
        f"identified from its stated 240 Hz resonance; its free-frame modes are "
        f"{', '.join(f'{f:.0f}' for f in free[:4])} Hz, with the feet held "
        f"{held_txt} Hz."
    ))

    curves = [(f"{L} mm / {a} deg, 120 V", legs["curves"][(i, j)])]
    curves.append((f"{L} mm / {a} deg, 40 V", nums.at_40v))
    plot_speed_frequency(str(out / "crawler_speed_frequency.png"), curves, "speed vs drive frequency",
                         marks=[(240.0, "paper: 240 Hz")])
    sec.images.append(("crawler_speed_frequency.png", "Speed versus drive frequency (walking engine)"))

    _legs_plot(out, legs)
    sec.images.append(("crawler_legs.png",
                       "Leg length and angle, each design at its own speed peak (cf. Figs. 6, 7, 10)"))

    _voltage_plot(out, nums.voltage, robot)
    sec.images.append(("crawler_voltage.png", "Speed versus voltage at 240 Hz (cf. Fig. 8)"))

    g = nums.gait_240
    gait_gif(str(out / "crawler_gait.gif"), **gait.drawing(p, g), title=f"{L} mm / {a} deg, 240 Hz, 120 V",
             max_frames=100)
    sec.images.append(("crawler_gait.gif", f"The gait at 240 Hz, 120 V: {1e3 * g.speed:.3g} mm/s, {g.regime} "
                                           "(deformation magnified)"))

    rows = rep.run(memo)
    sec.tables.append((
        ["quantity", "paper", "softbot", "unit", "tolerance", "within"],
        [[r.quantity, _f(r.paper), _f(r.softbot), r.unit, r.tolerance, _f(r.within)] for r in rows],
    ))
    sec.paragraphs.extend(html.escape(f"{r.quantity}: {r.note}") for r in rows if r.note)

    from softbot.interfaces.plots_walk import plot_crawler_sensitivity
    from softbot.studies.papers import crawler_inputs

    sens = crawler_inputs.sensitivity(memo=memo)
    plot_crawler_sensitivity(str(out / "crawler_sensitivity.png"), sens, (rep.PAPER_SPEED, 240.0, 40.0))
    sec.images.append(("crawler_sensitivity.png", "What the headline numbers depend on: each inferred input "
                                                  "moved on its own (softbot.studies.papers.crawler_inputs)"))
    sec.tables.append((
        ["input", "value", "speed peak [Hz]", "peak speed [mm/s]", "at 240 Hz [mm/s]", "threshold [V]",
         "flags at the peak", "flags at 240 Hz"],
        [[r["input"], r["value"], f"{r['peak_freq_hz']:.0f}" + (" (edge)" if r["peak_at_edge"] else ""),
          f"{r['peak_speed_mm_s']:.3g}", f"{r['speed_240_mm_s']:.3g}",
          "none" if r["threshold_v"] is None else f"{r['threshold_v']:g}", ", ".join(r["peak_flags"]) or "clean",
          ", ".join(r["flags_240"]) or "clean"]
         for r in sens],
    ))
    return sec



def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _legs_plot(out: Path, legs: dict[str, Any]) -> None:
    """Leg length and angle, each design at its own speed peak, and the peak's frequency."""
    from softbot.interfaces.files import atomic_savefig

    plt = _pyplot()
    fig, (a0, a1) = plt.subplots(1, 2, figsize=(12, 4))
    for jj, ang in enumerate(cs.ANGLES_DEG):
        a0.plot(cs.LEGS_MM, 1e3 * legs["speed"][:, jj], "o-", label=f"{ang} deg")
    a0.set_xlabel("leg length [mm]")
    a0.set_ylabel("speed at the design's own peak, 120 V [mm/s]")
    a0.legend(title="leg angle", fontsize=8)
    a0.grid(alpha=0.3)
    for jj, ang in enumerate(cs.ANGLES_DEG):
        a1.plot(cs.LEGS_MM, legs["peak_freq"][:, jj], "o-", label=f"speed peak, {ang} deg")
        a1.plot(cs.LEGS_MM, legs["held_working_hz"][:, jj], "x:", color=a1.lines[-1].get_color())
    a1.axhline(240.0, color="grey", ls=":")
    a1.set_xlabel("leg length [mm]")
    a1.set_ylabel("frequency [Hz] (x: first symmetric mode, feet held)")
    a1.legend(fontsize=7)
    a1.grid(alpha=0.3)
    fig.tight_layout()
    atomic_savefig(fig, out / "crawler_legs.png")
    plt.close(fig)


def _voltage_plot(out: Path, vs: dict[str, Any], robot: Any) -> None:
    """Speed, jumping and the feet's flight against the voltage at 240 Hz."""
    from softbot.interfaces.files import atomic_savefig

    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 4))
    ax.plot(vs["volts"], 1e3 * vs["speed"], "o-", ms=3, label="speed")
    jump = vs["jumping"]
    ax.plot(vs["volts"][jump], 1e3 * vs["speed"][jump], "r^", label="jumping")
    ax2 = ax.twinx()
    ax2.plot(vs["volts"], vs["flight"], "k:", label="foot flight fraction")
    ax2.set_ylabel("flight fraction of a foot")
    ax.axvline(robot.patch["coercive_field"] * robot.patch["thickness"] if robot.patch else 0.0, color="grey", ls="--")
    ax.set_xlabel("voltage amplitude [V] (dashed: coercive field reached)")
    ax.set_ylabel("speed at 240 Hz [mm/s]")
    ax.legend(fontsize=8, loc="upper left")
    ax.grid(alpha=0.3)
    atomic_savefig(fig, out / "crawler_voltage.png")
    plt.close(fig)

def _f(v: object) -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)
