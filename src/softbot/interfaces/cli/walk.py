"""``softbot walk ROBOT.toml [--freq F|RANGE] [--voltage U | --amplitude A] [--cycles N]
[--trajectories] [--animate gait.gif]``: the gait of any walking robot (a frame robot file with
actuators, feet and a ``[walk]`` table), from softbot's walking engine."""

from __future__ import annotations

import argparse
from typing import Any

from softbot.errors import InputError
from softbot.interfaces.cli.common import (
    FRAME_SET_HELP,
    add_device_option,
    add_output_options,
    add_set_option,
    check_png_path,
    parse_sets,
    print_result,
    select_device,
)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("walk", help="gait of a walking robot: speed, step per cycle, flight, jumping")
    p.add_argument("robot", metavar="ROBOT.toml", help="a walking robot file, e.g. examples/piezo_crawler.toml")
    p.add_argument("--freq", help="drive frequency (240Hz), > 0, or a range (110:700:10Hz) for speed vs frequency")
    p.add_argument("--voltage", help="drive amplitude of a piezo patch (e.g. 120V); must be >= 0")
    p.add_argument("--amplitude", help="drive amplitude with its unit (V for a patch, N for a force pair)")
    p.add_argument("--cycles", type=int, help="drive cycles to simulate (the last third, at most the file's "
                   "measure_cycles, are measured)")
    p.add_argument("--steps", type=int, help="time steps per drive cycle (default: the file's steps_per_cycle)")
    p.add_argument("--trajectories", action="store_true", help="include foot and body trajectories (JSON)")
    p.add_argument("--animate", metavar="GAIT.gif", help="write an animated GIF of the gait (deformation magnified)")
    p.add_argument("--magnify", type=float, help="deformation magnification of the animation (default: automatic)")
    add_set_option(p, FRAME_SET_HELP)
    add_output_options(p)
    add_device_option(p)
    p.set_defaults(func=run)


def _check(args: argparse.Namespace) -> None:
    """The flags that need no robot, refused in one line before any work (``--cycles`` and ``--steps``
    are the walk request's: ``softbot.robotfile.walker.read_walk`` refuses them first)."""
    check_png_path(args.plot)
    if args.animate is not None and not args.animate.lower().endswith(".gif"):
        raise InputError("--animate", f"{args.animate!r} must end in .gif")
    if args.magnify is not None and not args.magnify > 0:
        raise InputError("--magnify", f"must be positive, got {args.magnify}")


def run(args: argparse.Namespace) -> int:
    select_device(args.device)
    _check(args)
    sets = parse_sets(args.set)
    from softbot.robotfile.walker import WalkRequest
    from softbot.studies.kinds.walk_answers import walk_file

    w = walk_file(args.robot, sets, WalkRequest(
        freq=args.freq, voltage=args.voltage, amplitude=args.amplitude, cycles=args.cycles, steps_per_cycle=args.steps,
        trajectories=args.trajectories or bool(args.plot) or bool(args.animate)))
    name = w.robot.name or args.robot
    if w.curve is not None:
        return _curve(args, name, w.curve)
    g = w.gait
    assert g is not None
    extra: dict[str, Any] = {"robot": name, "mass_g": w.robot.model.total_mass * 1e3,
                             "free_modes_hz": [float(f) for f in w.free_modes_hz]}
    if args.plot:
        _plot(g, args.plot, name)
    notes: tuple[str, ...] = ()
    if args.animate:
        from softbot.interfaces.animate import gait_gif

        extra["animation"] = anim = gait_gif(
            args.animate, **w.drawing(), magnify=args.magnify,
            title=f"{g.frequency_hz:.4g} Hz, {g.amplitude:.4g} {g.amplitude_unit}: {1e3 * g.speed:.3g} mm/s",
        )
        notes = (f"wrote {args.animate} ({anim['frames']} frames, deformation x{anim['magnify']:g})",)
    print_result(g, as_json=args.json, headers=["quantity", "value"], rows=_rows(g, extra, w.free_modes_hz),
                 title=f"walk: {name}", omit=() if args.trajectories else ("trajectories",), notes=notes, **extra)
    return 0


def _rows(g: Any, extra: dict[str, Any], freqs_hz: Any) -> list[list[Any]]:
    from softbot.analyses.gait_stats import TOL

    return [
        ["drive", f"{g.frequency_hz:.4g} Hz, {g.amplitude:.4g} {g.amplitude_unit}"],
        ["speed", f"{1e3 * g.speed:.4g} ± {1e3 * g.speed_sem:.2g} mm/s (mean over {g.measured_cycles} cycles "
                  f"± its standard error; cycle to cycle ±{1e3 * g.speed_spread:.2g})"],
        ["sensitivity to cycles / half time step",
         f"{_share(g.cycle_sensitivity)} / {_share(g.dt_sensitivity)} (limit {TOL:.0%}; "
         f"half step: {1e3 * g.speed_fine:.4g} mm/s)"],
        ["step per cycle (mean, per foot)", ", ".join(f"{1e6 * s:.3g}" for s in g.step_mean) + " um"],
        ["positive / negative step", ", ".join(f"{1e6 * a:.3g}/{1e6 * b:.3g}" for a, b in
                                               zip(g.step_positive, g.step_negative, strict=True)) + " um"],
        ["flight fraction (per foot)", ", ".join(f"{x:.2f}" for x in g.flight_fraction)],
        ["body in flight", f"{g.body_flight_fraction:.2f} of the time, longest {g.longest_body_flight:.2f} "
                           f"periods ({1e6 * g.flight_height:.3g} um high)"],
        ["jumping", g.jumping],
        ["regime", g.regime],
        ["steady", g.steady],
        ["energy balance residual", f"{g.energy_residual:.2%}"],
        ["mass", f"{extra['mass_g']:.3g} g"],
        ["free-frame modes", ", ".join(f"{f:.4g}" for f in freqs_hz[:6]) + " Hz"],
        ["time steps per cycle, modes", f"{g.steps_per_cycle}, {g.n_modes}"],
    ]


def _share(x: float) -> str:
    """A relative sensitivity, or why it has no value (one measured cycle; a time step not halved)."""
    import math

    return f"{x:.1%}" if math.isfinite(x) else "not checked"


def _curve(args: argparse.Namespace, name: str, curve: Any) -> int:
    import numpy as np

    if args.animate:
        raise InputError("--animate", "animate one frequency, not a range")
    gaits = curve.gaits
    if args.plot:
        from softbot.interfaces.plots_walk import plot_speed_frequency

        plot_speed_frequency(args.plot, [(f"{gaits[0].amplitude:g} {gaits[0].amplitude_unit}", gaits)], name)
    rows = [[f"{g.frequency_hz:.4g}", f"{1e3 * g.speed:.4g}", f"{1e3 * g.speed_sem:.2g}", f"{1e3 * g.speed_spread:.2g}",
             f"{1e6 * float(np.mean(g.step_mean)):.3g}", g.regime,
             ", ".join(f.name for f in g.flags) or "-"] for g in gaits]
    pk = curve.to_json()["peak"] if not args.json else {}
    notes = () if args.json else (
        f"peak: {pk['speed_mm_s']:.4g} ± {pk['speed_sem_mm_s']:.2g} mm/s at {pk['freq_hz']:.4g} Hz"
        + (" (at the end of the range: no peak in the window)" if pk["at_edge"] else "")
        + f"; half time step changes it by {pk['dt_sensitivity']:.1%}",)
    print_result(curve, as_json=args.json, robot=name, notes=notes,
                 headers=["f [Hz]", "speed [mm/s]", "± sem", "cycle spread", "step [um]", "regime", "flags"],
                 rows=rows, title=f"walk: {name} (means over {gaits[0].measured_cycles} cycles)")
    return 0


def _plot(g: Any, path: str, title: str) -> None:
    from softbot.interfaces.plots_walk import plot_trajectories

    plot_trajectories(path, g, title)
