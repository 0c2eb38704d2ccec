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
    print_flags,
    print_json,
    print_table,
)


def _description() -> str:
    from softbot.studies.calibrate import FITTABLE

    return (
        "CSV header: 'D [mm],L [mm],lambda1,voltage [kV],load [g],theta [deg]' (any pint unit in "
        "the brackets; load may be a mass or a force), optionally further block-parameter columns such as "
        f"lambda2. Fittable: {', '.join(FITTABLE)}."
    )


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("calibrate", help="fit block parameters to a CSV of measured bending angles")
    describe_later(p, _description)
    p.add_argument("data", metavar="DATA.csv")
    p.add_argument("--fit", required=True, help="parameters to fit, e.g. E_NiTi,A_lambda1,A_lambda2")
    p.add_argument("--method", choices=["lsq", "pso"], default="lsq", help="least squares (default) or particle swarm")
    p.add_argument("--seed", type=int, default=0, help="PSO seed (default 0)")
    add_set_option(p, BLOCK_SET_HELP)
    add_output_options(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:

    from softbot.studies.calibrate import FITTABLE, calibrate
    from softbot.studies.measurements import read_measurements

    check_png_path(args.plot)
    names = [n.strip() for n in args.fit.split(",")]
    if any(not n for n in names):
        raise InputError("--fit", f"{args.fit!r} must be a comma-separated list of parameter names")
    for n in names:
        if n not in FITTABLE:
            raise InputError("--fit", f"cannot fit {n!r}; fittable: {', '.join(FITTABLE)}")
    fixed = overrides(args)
    meas = read_measurements(args.data)
    c = calibrate(meas, names, fixed, method=args.method, seed=args.seed)
    if args.plot:
        from softbot.interfaces.plots import plot_residuals

        plot_residuals(args.plot, meas, c)
    if args.json:
        print_json(c.to_json())
        return 0
    print_table(["parameter", "start (SI)", "fitted (SI)", "std. error (SI)"],
                [[k, c.start[k], c.fitted[k], c.stderr[k]] for k in c.names],
                title=f"calibration ({c.method}) on {len(meas)} points")
    if c.exactly_determined:
        print(f"solved, not fitted: largest residual {c.max_abs_error_deg:.3g} deg; "
              f"{'solved' if c.converged else 'NOT solved'}: {c.message}")
    else:
        print(f"mean absolute error {c.mape_percent:.3g} % (the paper reports 7.34 % on its data), "
              f"max {c.max_abs_error_deg:.3g} deg; {'converged' if c.converged else 'NOT converged'}: {c.message}")
    print_flags(c.flags)
    return 0
