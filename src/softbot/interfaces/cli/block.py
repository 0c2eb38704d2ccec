"""``softbot block``: bending angle of one building block versus voltage, under a tip load."""

from __future__ import annotations

import argparse
from typing import Any

from softbot.interfaces.cli.blockopts import add_voltage_option
from softbot.interfaces.cli.common import (
    BLOCK_SET_HELP,
    add_output_options,
    add_set_option,
    check_png_path,
    describe_later,
    parse_sets,
    print_result,
)


def _description() -> str:
    from softbot.components.block_defaults import BLOCK_PARAMETERS

    return "Parameters you may --set: " + "; ".join(
        f"{k} ({d}, {desc})" for k, (d, desc) in BLOCK_PARAMETERS.items()
    )


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("block", help="bending angle of one DEA/NiTi block vs voltage and load")
    describe_later(p, _description)
    p.add_argument("--D", required=True, help="NiTi rod diameter, e.g. 0.31mm")
    p.add_argument("--L", required=True, help="NiTi rod length, e.g. 10mm")
    p.add_argument("--lambda1", required=True, help="design pre-stretch (lambda2 = 2.5/lambda1 unless --set)")
    add_voltage_option(p)
    p.add_argument("--load", default="0g", help="tip load as a mass (3g) or force (0.03N), >= 0 (it hangs); default 0")
    add_set_option(p, BLOCK_SET_HELP)
    add_output_options(p)
    from softbot.interfaces.cli.block_creep import add_creep_options

    add_creep_options(p, run_in_time)  # --film: run_in_time is the command's run
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """``softbot block``: the block up its ``--voltage`` ramp (with ``--film``, ``run_in_time`` runs)."""
    check_png_path(args.plot)
    sets = parse_sets(args.set)
    from softbot.interfaces.cli.block_creep import refuse_history

    refuse_history(args)
    from softbot.robotfile.chain import read_block

    inputs = read_block(_given(args), sets, args.voltage, args.load)
    from softbot.studies.kinds.block import block  # the compute layers, once the input is accepted

    answer = block(inputs)
    _show(args, answer)
    return 0


def run_in_time(args: argparse.Namespace) -> int:
    """``softbot block ... --film PARAMS.toml``: the block with its creeping film along the voltage history."""
    check_png_path(args.plot)
    from softbot.interfaces.cli.block_creep import history_texts, show_creep
    from softbot.robotfile.chain import read_block

    inputs = read_block(_given(args), parse_sets(args.set), args.voltage, args.load, history_texts(args))
    from softbot.studies.kinds.block import creeping_block  # the compute layers, once the input is accepted

    answer = creeping_block(inputs, args.film, initial=args.film_state)
    show_creep(args, answer, inputs.history)
    return 0


def _given(args: argparse.Namespace) -> dict[str, str]:
    return {"D": args.D, "L": args.L, "lambda1": args.lambda1}


def _show(args: argparse.Namespace, answer: Any) -> None:
    """The ramp's table (and ``--plot``): kV, degrees and V/um, the film's flags per row."""
    import numpy as np

    r, values = answer.bend, answer.inputs.values
    if args.plot:
        from softbot.interfaces.plots import plot_angle_vs_voltage

        plot_angle_vs_voltage(
            args.plot,
            [(f"load {args.load}", r)],  # as the user typed it
            title=f"block D={values['D'] * 1e3:g} mm, L={values['L'] * 1e3:g} mm, lambda1={values['lambda1']:g}",
            flags=answer.flags,
        )
    rows = [
        [v / 1e3, t, c, s, e * 1e-6, b, sl]
        for v, t, c, s, e, b, sl in zip(
            r.voltage, np.degrees(r.theta), r.converged, r.stable, r.field, r.above_breakdown, r.slack, strict=True
        )
    ]
    print_result(answer, as_json=args.json, rows=rows, title=f"single block, load {args.load}",
                 notes=instability_note(r.instability_voltage),
                 headers=["voltage kV", "theta deg", "converged", "stable", "field V/um", "> breakdown", "slack"])


def instability_note(v_inst: float | None) -> tuple[str, ...]:
    """Where the ramp lost its equilibrium; a film above breakdown or slack is said once, by its flag
    line (above_breakdown, slack)."""
    if v_inst is None:
        return ()
    return (f"equilibrium lost at {v_inst / 1e3:.4g} kV (electromechanical instability or no equilibrium);"
            " no angle is given beyond it",)
