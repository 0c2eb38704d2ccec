"""``softbot response ROBOT.toml --freq 5:30:0.1Hz [--set ...] [--drive sine|square]``: frequency response
and locomotion speed v = δx·f.

JSON: ``freq_hz``, ``displacement_m`` (stroke per cycle), ``speed_m_s``, ``peak`` {``freq_hz``,
``speed_m_s``, ``at_edge``}, ``method``, ``drive``, ``drive_force_n``, and ``modes`` (frequency, symmetry and
static share of the stroke of the lowest modes: the symmetric/antisymmetric argument of the paper).
"""

from __future__ import annotations

import argparse

from softbot.interfaces.cli.common import (
    FRAME_SET_HELP,
    add_output_options,
    add_set_option,
    check_png_path,
    print_result,
)
from softbot.interfaces.cli.modes import load_frame_robot


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("response", help="frequency response and locomotion speed of a frame robot")
    p.add_argument("robot", metavar="ROBOT.toml",
                   help="a frame robot file with a [drive], e.g. examples/bristle_robot.toml")
    p.add_argument("--freq", help="start:stop:step with unit, e.g. 5:30:0.1Hz (default: the file's)")
    p.add_argument("--drive", choices=["sine", "square"], help="waveform (default: the file's)")
    p.add_argument("--method", choices=["modal", "direct"], default="modal",
                   help="modal: superposition of the retained modes (default); direct: the full frame solved at "
                        "every frequency")
    p.add_argument("--out", "--csv", dest="csv", metavar="FILE.csv",
                   help="write the sweep as CSV (freq [Hz], stroke [m], speed [m/s]); --csv is the old spelling")
    add_set_option(p, FRAME_SET_HELP)
    add_output_options(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from softbot.errors import InputError
    from softbot.robotfile.frame_robot import frequency_range

    check_png_path(args.plot)
    if args.csv is not None and not args.csv.lower().endswith(".csv"):
        raise InputError("--out", f"{args.csv!r} must end in .csv")
    robot = load_frame_robot(args.robot, args.set)
    freq = None if args.freq is None else frequency_range(args.freq)
    from softbot.studies.kinds.frame_dynamics import response

    answer = response(robot, freq, waveform=args.drive, method=args.method)
    loc, contrib = answer.locomotion, answer.modes
    if args.csv:
        from softbot.interfaces.files import atomic_write_text

        lines = ["freq [Hz],displacement [m],speed [m/s]"] + [
            f"{f:.6g},{d:.9g},{v:.9g}"
            for f, d, v in zip(loc.freq_hz, loc.displacement_m, loc.speed_m_s, strict=True)
        ]
        atomic_write_text(args.csv, "\n".join(lines) + "\n")
    edge = "  (at the edge of the range: no peak inside it)" if loc.peak_at_edge else ""
    step = max(1, len(loc.freq_hz) // 15)
    notes = (f"drive {loc.drive}, amplitude {loc.force_n:.4g} N for the static stroke",
             f"peak speed {loc.peak_speed_m_s * 1e3:.4g} mm/s at {loc.peak_freq_hz:.4g} Hz{edge}",
             *(f"  mode {m['mode']}: {m['frequency_hz']:.4g} Hz, {m['symmetry']}, "
               f"static share of the stroke {m['static_share']:+.3f}" for m in contrib),
             *((f"wrote {args.csv}",) if args.csv else ()))
    print_result(answer, as_json=args.json, headers=["freq [Hz]", "stroke [um]", "speed [mm/s]"],
                 rows=[[f, d * 1e6, v * 1e3] for f, d, v in
                       list(zip(loc.freq_hz, loc.displacement_m, loc.speed_m_s, strict=True))[::step]],
                 title=f"response: {robot.name}" + (f" (every {step}th frequency)" if step > 1 else ""), notes=notes)
    if args.plot:
        from softbot.interfaces.plots_frame import plot_response

        plot_response(args.plot, loc, list(contrib), title=robot.name)
    return 0
