"""``softbot calibrate DATA.csv --fit NAME[,NAME...]``: fit block parameters to measured angles."""

from __future__ import annotations

import argparse

from softbot.errors import InputError
from softbot.interfaces.cli.blockopts import overrides
from softbot.interfaces.cli.common import (
    BLOCK_SET_HELP,
    add_output_options,
    add_set_option,
    check_png_path,
    describe_later,
    print_result,
)


def _description() -> str:
    from softbot.studies.engines.calibrate import FITTABLE

    return (
        "CSV header: 'D [mm],L [mm],lambda1,voltage [kV],load [g],theta [deg]' (any pint unit in "
        "the brackets; load may be a mass or a force), optionally further block-parameter columns such as "
        f"lambda2. Fittable: {', '.join(FITTABLE)}."
    )


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("calibrate", help="fit block parameters to a CSV of measured bending angles")
    describe_later(p, _description)
    p.add_argument("data", metavar="DATA.csv", help="measured angles, one row per measurement (header: see above)")
    p.add_argument("--fit", required=True, help="parameters to fit, e.g. E_NiTi,A_lambda1,A_lambda2")
    p.add_argument("--method", choices=["lsq", "pso"], default="lsq", help="least squares (default) or particle swarm")
    p.add_argument("--seed", type=int, default=0, help="PSO seed (default 0)")
    p.add_argument("--particles", type=int, default=24, help="PSO particles (default 24)")
    p.add_argument("--iterations", type=int, default=60, help="PSO iterations (default 60)")
    p.add_argument("--out", metavar="FILE.json|FILE.nc", help="write the calibration (JSON, or NetCDF for .nc)")
    p.add_argument("--resume", action="store_true",
                   help="--method pso: continue an interrupted run to the same --out from its last kept iteration "
                        "(the swarm's state is kept in FILE.parts/ after every iteration)")
    add_set_option(p, BLOCK_SET_HELP)
    add_output_options(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:

    from softbot.studies.engines.calibrate import FITTABLE, calibrate, check_request
    from softbot.studies.materials.measurements import read_measurements

    check_png_path(args.plot)
    names = [n.strip() for n in args.fit.split(",")]
    if any(not n for n in names):
        raise InputError("--fit", f"{args.fit!r} must be a comma-separated list of parameter names")
    for n in names:
        if n not in FITTABLE:
            raise InputError("--fit", f"cannot fit {n!r}; fittable: {', '.join(FITTABLE)}")
    if args.out is not None and not args.out.lower().endswith((".json", ".nc")):
        raise InputError("--out", f"{args.out!r} must end in .json or .nc (NetCDF)")
    if args.resume and (args.out is None or args.method != "pso"):
        raise InputError("--resume", "needs --method pso and --out: the swarm's state is kept beside its output")
    for opt, v in (("--particles", args.particles), ("--iterations", args.iterations)):
        if v < 1:
            raise InputError(opt, f"must be at least 1, got {v}")
    fixed = overrides(args)
    meas = read_measurements(args.data)
    check_request(meas, names, fixed)  # refused before a store is claimed (an impossible row, say)
    store = None
    if args.out is not None and args.method == "pso":
        from pathlib import Path

        from softbot.interfaces.sweep_store import SweepStore, resuming
        from softbot.studies.engines.calibrate import kept_swarm

        spec = {"command": "calibrate", "data": Path(args.data).read_text(), "fit": names, "parameters": fixed,
                "seed": args.seed, "particles": args.particles, "iterations": args.iterations}
        store = SweepStore.claim(args.out, spec, resume=args.resume)
        if args.resume:
            s = kept_swarm(store)
            k = s.iteration if s is not None else 0
            resuming("calibrate", k, args.iterations, "iterations")
    try:
        c = calibrate(meas, names, fixed, method=args.method, seed=args.seed, particles=args.particles,
                      pso_iters=args.iterations, store=store)
    except KeyboardInterrupt:
        from softbot.interfaces.sweep_store import interrupted
        from softbot.studies.engines.calibrate import kept_swarm

        s = kept_swarm(store)
        return interrupted("calibrate", s.iteration if s is not None else 0, "iterations", store)
    if args.out is not None:
        from softbot.interfaces.writers import write_result

        write_result(c, args.out)
        if store is not None:
            store.remove()  # the output holds the answer now
    if args.plot:
        from softbot.interfaces.plots import plot_residuals

        plot_residuals(args.plot, meas, c, c.flags)  # the flags as the plot's footer
    from softbot.components.block_defaults import BLOCK_PARAMETERS
    from softbot.units import SI_UNITS

    quality = (f"solved, not fitted: largest residual {c.max_abs_error_deg:.3g} deg; "
               f"{'solved' if c.converged else 'NOT solved'}; {c.message}") if c.exactly_determined else (
        f"mean absolute error {c.mape_percent:.3g} % (the paper reports 7.34 % on its data), "
        f"max {c.max_abs_error_deg:.3g} deg; {c.message}")
    print_result(c, as_json=args.json, headers=["parameter", "start", "fitted", "std. error", "unit"],
                 rows=[[k, c.start[k], c.fitted[k], c.stderr[k], SI_UNITS[BLOCK_PARAMETERS[k][0]] or "1"]
                       if k in BLOCK_PARAMETERS else [k, c.start[k], c.fitted[k], c.stderr[k], "1"] for k in c.names],
                 title=f"calibration ({c.method}) on {len(meas)} points",
                 notes=(quality, *((f"wrote {args.out}",) if args.out is not None else ())))
    return 0
