"""``softbot fit ROBOT.toml --free L_BD,L_AB --target "f1=22.79 Hz" --target "drive_force=0.25 N"``:
named parameters of a robot file (a frame, or a chain: ``chain.<name>`` targets) fitted to stated facts
(softbot.studies.engines.fit).

Outputs that can be targets: any output of the robot's kind (softbot.studies.kinds.registry; the names sweep and
design use), each read in SI whatever its own unit: a frame's f1_hz, f2_hz, ... (modes), drive_force_n,
drive_stiffness, modal_mass (static), f_rayleigh_hz, f_rayleigh_normal_hz, f_rayleigh_printed_hz
([rayleigh] model), peak_freq_vertex_hz, peak_speed_vertex_m_s (response); a walking robot's speed_mm_s,
step_um, ...; a chain's theta1_deg, ..., total_theta_deg, tip_x_mm, tip_y_mm, tip_z_mm at the end of its
ramp; a gripper's grasp_force_n, touch_voltage_kv. The names fit took before stay accepted: f1, drive_force,
f_rayleigh, peak_freq, peak_speed, walk.<name>, chain.<name> (chain.theta1, chain.tip_x, ...).
A target may carry an uncertainty,
"f1=22.79 Hz ± 0.1 Hz"; without one it is exact to the digits written.

JSON: ``fitted`` {name: {value, unit (SI), field, start}}, ``stderr`` {name: SI value or null when not
identifiable}, ``residuals`` {target: {target, sigma, model, residual, normalised}}, ``identifiable``
{rank, n_free, condition, singular_values, parameters, fixed, free}, ``jacobian``, ``converged``.
"""

from __future__ import annotations

import argparse
import math
import sys

from softbot.errors import InputError
from softbot.interfaces.cli.common import (
    FRAME_SET_HELP,
    add_set_option,
    parse_sets,
    print_result,
)
from softbot.robotfile.document import load_robot_file, with_values


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("fit", help="fit named parameters of a robot file (frame or chain) to stated outputs")
    p.add_argument("robot", metavar="ROBOT.toml",
                   help="a robot file (frame or chain), e.g. examples/bristle_robot.toml")
    p.add_argument("--free", required=True, help="parameters to fit, comma-separated (e.g. L_BD,L_AB)")
    p.add_argument("--target", action="append", default=[], metavar="OUTPUT=VALUE",
                   help="a stated fact, e.g. 'f1=22.79 Hz' or 'drive_force=0.25 N ± 0.01 N'; repeatable")
    p.add_argument("--jacobian", choices=["implicit", "fd"], default="implicit",
                   help="implicit: eigenvalue/adjoint derivatives (default); fd: central differences")
    p.add_argument("--max-evaluations", type=int, default=50, dest="max_nfev", metavar="N",
                   help="most model evaluations the least-squares solver may make (default 50)")
    p.add_argument("--out", metavar="FILE.json|FILE.nc", help="write the fit (JSON, or NetCDF for .nc)")
    p.add_argument("--resume", action="store_true",
                   help="continue an interrupted fit to the same --out: every model evaluation is kept in "
                        "FILE.parts/ as it is computed, and the resumed fit replays the optimizer from them")
    add_set_option(p, FRAME_SET_HELP)
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from softbot.studies.engines.fit import Memo, fit, parse_target

    names = [n.strip() for n in args.free.split(",")]
    if any(not n for n in names):
        raise InputError("--free", f"{args.free!r} must be a comma-separated list of parameter names")
    if not args.target:
        raise InputError("--target", "give at least one, e.g. --target 'f1=22.79 Hz'")
    if args.max_nfev < 1:
        raise InputError("--max-evaluations", "must be at least 1")
    if args.out is not None and not args.out.lower().endswith((".json", ".nc")):
        raise InputError("--out", f"{args.out!r} must end in .json or .nc (NetCDF)")
    if args.resume and args.out is None:
        raise InputError("--resume", "needs --out: the interrupted run's evaluations are kept beside its output")
    doc = with_values(load_robot_file(args.robot), parse_sets(args.set))
    from softbot.studies.kinds.registry import kind_of

    kind = kind_of(doc)
    targets = [parse_target(t, kind) for t in args.target]  # a name refused among this robot's outputs
    store = None
    if args.out is not None:
        from softbot.interfaces.sweep_store import SweepStore

        spec = {"command": "fit", "robot": doc, "free": names, "target": args.target, "jacobian": args.jacobian,
                "max_nfev": args.max_nfev}
        store = SweepStore.claim(args.out, spec, resume=args.resume)
    memo = Memo(store)
    if args.resume:
        sys.stderr.write(f"softbot fit: resuming: {len(memo)} evaluations kept; the fit is replayed from the "
                         "start, answering from them\n")
    try:
        r = fit(doc, names, targets, jacobian=args.jacobian, max_nfev=args.max_nfev, memo=memo)
    except KeyboardInterrupt:
        from softbot.interfaces.sweep_store import interrupted

        return interrupted("fit", len(memo), "evaluations", store)
    if store is not None:
        sys.stderr.write(f"softbot fit: evaluations: {memo.replayed} replayed, {memo.computed} computed\n")
    if args.out is not None:
        from softbot.interfaces.writers import write_result

        write_result(r, args.out)
        if store is not None:
            store.remove()  # the output holds the answer now
    if args.json:
        print_result(r)
        return 0
    idf = r.identifiable
    notes = [f"Jacobian rank {idf['rank']} of {idf['n_free']} (condition {idf['condition'] or float('nan'):.3g})"]
    for label, key in (("fixed by the targets", "fixed"), ("left free           ", "free")):
        notes += [f"  {label}: {_combo(c['ln_combination'])}  (singular value {c['singular_value']:.3g})"
                  for c in idf[key]]
    if args.out is not None:
        notes.append(f"wrote {args.out}")
    print_result(
        r, as_json=False, title=f"fit ({r.jacobian}); {r.message}", notes=tuple(notes),
        headers=["parameter", "start (SI)", "fitted (SI)", "std. error (SI)", "unit", "identifiable"],
        rows=[[n, r.start[n], r.fitted[n], r.stderr[n] if math.isfinite(r.stderr[n]) else None, u or "1",
               r.identifiable["parameters"][n] if r.identifiable.get("reached", True) else "no (target unreached)"]
              for n, u in zip(r.names, r.units, strict=True)],
        more=((["target", "stated (SI)", "sigma", "model", "residual / sigma"],
               [[k, v["target"], v["sigma"], v["model"], v["normalised"]] for k, v in r.residuals.items()]),),
    )
    return 0


def _combo(c: dict[str, float]) -> str:
    return " ".join(f"{v:+.3g}·ln {k}" for k, v in c.items())
