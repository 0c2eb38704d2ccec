"""``softbot chain``: 3-D shape of a chain of blocks (angles, centroids, tip) versus voltage."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING, Any

from softbot.errors import InputError
from softbot.interfaces.cli.block import instability_note
from softbot.interfaces.cli.blockopts import add_voltage_option
from softbot.interfaces.cli.common import (
    BLOCK_SET_HELP,
    add_device_option,
    add_output_options,
    add_set_option,
    check_png_path,
    parse_sets,
    print_result,
    select_device,
)
from softbot.robotfile.document import load_robot_file

if TYPE_CHECKING:
    from softbot.robotfile.chain import ChainInputs


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("chain", help="3-D shape of a chain of blocks given by look-up-table IDs, base to tip",
                       description="A chain from a robot file (kind = \"chain\", e.g. examples/finger_chain.toml) "
                       "or from --ids; flags given beside a file override its fields.")
    p.add_argument("robot", nargs="?", default=None, metavar="ROBOT.toml", help="a chain robot file (optional)")
    p.add_argument("--ids", default=None, help="design IDs from base to tip, e.g. 63,35,4 (required without a file)")
    p.add_argument("--phi", default=None, help="direction angles per block (or one for all), e.g. 0,90,0deg")
    add_voltage_option(p, default=None)
    p.add_argument("--load", default=None,
                   help="tip load as a mass (3g) or force (0.03N), >= 0 (it hangs; signed: --force); default 0g")
    p.add_argument("--force", default=None, help="tip force vector Fx,Fy,Fz in the base frame, e.g. 0,0,-0.05N")
    add_set_option(p, BLOCK_SET_HELP)
    add_output_options(p)
    add_device_option(p)
    from softbot.interfaces.cli.block_creep import add_creep_options

    add_creep_options(p, run_in_time)  # --film: run_in_time is the command's run (analyses.chain_creep)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """``softbot chain``: the chain up its ``--voltage`` ramp (with ``--film``, ``run_in_time`` runs)."""
    select_device(args.device)
    check_png_path(args.plot)
    from softbot.interfaces.cli.block_creep import refuse_history

    refuse_history(args)
    c = _read(args, None)
    from softbot.studies.kinds.chain import chain  # the compute layers, once the input is accepted

    answer = chain(c)
    _show(args, c, answer)
    return 0


def run_in_time(args: argparse.Namespace) -> int:
    """``softbot chain ... --film PARAMS.toml``: the chain with its creeping films along the voltage history."""
    select_device(args.device)
    check_png_path(args.plot)
    from softbot.interfaces.cli.block_creep import history_texts, show_chain_creep

    c = _read(args, history_texts(args))
    from softbot.studies.kinds.chain import creeping_chain  # the compute layers, once the input is accepted

    answer = creeping_chain(c, args.film, initial=args.film_state)
    show_chain_creep(args, answer, c)
    return 0


def _read(args: argparse.Namespace, history: dict[str, Any] | None) -> ChainInputs:
    """The chain the file and flags give (``robotfile.chain.read_chain``), with ``history`` (--film's)."""
    from softbot.robotfile.chain import read_chain

    flags = {"ids": args.ids, "phi": args.phi, "voltage": args.voltage, "load": args.load, "force": args.force,
             "sets": parse_sets(args.set), "history": history}
    if args.robot is None:
        if args.ids is None:
            raise InputError("--ids", "required (design IDs from base to tip, e.g. 63,35,4) without a robot file")
        doc = None
    else:
        doc = load_robot_file(args.robot)
    return read_chain(doc, flags)


def _show(args: argparse.Namespace, c: Any, a: Any) -> None:
    """The ramp's table (and ``--plot``) of the chain read as ``c``: kV, degrees and mm."""
    import numpy as np

    from softbot.components.dea_block import G

    r = a.bend
    label = c.label
    if args.plot:
        from softbot.interfaces.plots import plot_chain

        shown = f"force {args.force}" if args.force else f"load {args.load}" if args.load else \
            f"load {c.load / G * 1e3:.3g} g"  # as the user typed it
        plot_chain(args.plot, a.chain, r, title=f"chain {label}, {shown}", flags=a.flags)
    theta_deg = np.degrees(r.theta)
    rows = [[r.voltage[k] / 1e3, *theta_deg[k], np.sum(theta_deg[k]), *(r.tip_position[k] * 1e3), r.stable[k]]
            for k in range(len(r.voltage))]
    print_result(a, args.json, rows=rows, title=f"chain {label} (base to tip)",
                 headers=["voltage kV", *[f"theta{j + 1} deg" for j in range(len(c.values))], "total deg",
                          "tip x mm", "tip y mm", "tip z mm", "stable"],
                 notes=tuple(instability_note(r.instability_voltage)))
