"""``softbot design chain`` / ``softbot design gripper``: inverse design of block robots (docs/design.md)."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from softbot.interfaces.cli import design_robot
from softbot.interfaces.cli.common import add_output_options, check_png_path, print_result
from softbot.interfaces.design_readers import CHAIN_DEFAULTS, GRIPPER_DEFAULTS

TARGET_HELP = ('tip target "X,Y,Z UNIT [@ VOLTAGE] [load LOAD] [dir DX,DY,DZ]" in the base frame (chain along +Z, '
               'phi=0 bends toward +X), e.g. "12,0,38mm @ 2kV load 3g"; without @ the voltage is free (searched over '
               '--voltage, then refined); repeatable (several voltages and loads)')


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("design", help="inverse design: chains that reach a tip target, grippers that hold an object",
                       description="Search block designs for a goal; every answer is verified by a forward solve.")
    class _Nested(type(p)):  # type: ignore[misc,valid-type]
        """A usage error names ``softbot design chain`` (not ``softbot chain``), in one line, exit 2."""

        def error(self, message: str) -> None:  # type: ignore[override]
            sys.stderr.write(f"softbot {' '.join(self.prog.split()[1:])}: error: {message}\n")
            raise SystemExit(2)

    dsub = p.add_subparsers(dest="design_command", required=True, parser_class=_Nested)
    C = CHAIN_DEFAULTS  # the reader's: an explorer field left empty takes the same
    c = dsub.add_parser(
        "chain", help="the top-k chains of m table blocks that put the tip on target",
        description="Exhaustive batched search over the coupled chain equilibria where the space allows "
        "(chains x targets x free voltages <= --max-chains), else a beam search with a rigorous lower bound "
        "and the gap stated (--prove: closed by branch and bound); "
        "free voltages (and --custom D, L, lambda1) refined by gradient through the equilibrium; every "
        "candidate verified by the forward path-following solve (unstable ones dropped, and said so).")
    c.add_argument("--target", action="append", default=None, help=TARGET_HELP)
    c.add_argument("--blocks", type=int, default=C["blocks"], help="number of blocks m (default 3)")
    c.add_argument("--from", dest="ids_from", default=None,
                   help="candidate design IDs, e.g. 1-84 (default), 1-21,36,63")
    c.add_argument("--phi", default=None,
                   help="direction angles each block may take, e.g. 0,90,180,270deg (all blocks), or one group per "
                   "block separated by ';' (0deg;90deg;0deg fixes them); default 0deg")
    c.add_argument("--voltage", default=None, help="voltages tried for targets without @ (default 0:2.8:0.1kV)")
    c.add_argument("--custom", action="store_true",
                   help="refine every block's D, L, lambda1 continuously within the table's range "
                   "(the validity envelope)")
    c.add_argument("--dir-scale", default=C["dir_scale"],
                   help="length per radian weighing a direction error against a position error (default 10mm)")
    c.add_argument("--top", type=int, default=C["top"], help="how many designs to report (default 5)")
    c.add_argument("--max-chains", type=int, default=C["max_chains"],
                   help="largest exhaustive search (chain equilibria); beyond it a beam search (default 2000000)")
    c.add_argument("--beam", type=int, default=C["beam"], help="beam width of the beam search (default 2000)")
    c.add_argument("--prove", action="store_true",
                   help="after a beam search with a gap, branch and bound with its best as incumbent: prune every "
                   "prefix whose rigorous bound is above it, solve every chain left (proves the optimum of the "
                   "search, or states the bound reached)")
    c.add_argument("--max-nodes", type=int, default=C["max_nodes"],
                   help="branch and bound stops when more prefixes than this survive a level (default 200000)")
    add_output_options(c)
    c.set_defaults(func=run_chain)
    D = GRIPPER_DEFAULTS  # the reader's: an explorer field left empty takes the same
    g = dsub.add_parser(
        "gripper", help="finger designs, finger count, base placement and voltage that hold an object with margin",
        description="A batched screen of every finger of --blocks blocks from --from at every base angle, then "
        "forward grasp solves of the best; only candidates whose forward solve holds the object with the "
        "asked safety factor are reported.")
    g.add_argument("--object-mass", default=D["object_mass"], help="object mass (default 8g)")
    g.add_argument("--object-width", default=D["object_width"], help="object width between the faces (default 20mm)")
    g.add_argument("--friction", default=D["friction"], help="fingertip-object friction coefficient (default 0.5)")
    g.add_argument("--safety", default=D["safety"], help="required safety factor on F_req = W/(N_f mu) (default 1.1)")
    g.add_argument("--blocks", type=int, default=D["blocks"], help="blocks per finger (default 2)")
    g.add_argument("--from", dest="ids_from", default=D["from"],
                   help="candidate design IDs (default 29-42: D = 0.44 mm, L = 10-12.5 mm)")
    g.add_argument("--fingers", default=D["fingers"], help="finger counts to try, e.g. 2,3 (default 2)")
    g.add_argument("--base-angle", default=D["base_angle"], help="base angles to try, e.g. 35:55:10deg (default 45deg)")
    g.add_argument("--base-gap", default=D["base_gap"], help="base gaps to try, e.g. 50,55mm, or auto (default)")
    g.add_argument("--voltage", default=D["voltage"], help="voltage ramp (default 0:2.8:0.05kV)")
    g.add_argument("--top", type=int, default=D["top"], help="how many designs to report (default 3)")
    g.add_argument("--verify", type=int, default=None, help="screened candidates solved forward (default 3 x --top)")
    add_output_options(g)
    g.set_defaults(func=run_gripper)
    r = dsub.add_parser(
        "robot", help="the design of any robot file that maximizes or minimizes one output "
        "(also written softbot design ROBOT.toml ...)",
        description="Batched global exploration of the free fields and choices through the one sweep, bounded "
        "local refinement from the best points, the optimum verified by a fresh evaluation, the landscape plotted.")
    design_robot.add_arguments(r)
    r.set_defaults(func=design_robot.run, own_progress=True)


def rewrite_argv(items: list[str]) -> list[str]:
    """``softbot design ROBOT.toml ...`` is ``softbot design robot ROBOT.toml ...``."""
    if len(items) > 1 and items[0] == "design" and items[1] not in ("chain", "gripper", "robot") \
            and not items[1].startswith("-"):
        return [items[0], "robot", *items[1:]]
    return items


def run_chain(args: argparse.Namespace) -> int:
    check_png_path(args.plot)
    from softbot.interfaces.design_readers import design_chain, read_design_chain

    # the reader the explorer's design page uses too (interfaces/design_readers.py)
    r = design_chain(read_design_chain({
        "target": args.target, "blocks": args.blocks, "from": args.ids_from, "phi": args.phi,
        "voltage": args.voltage, "custom": args.custom, "dir_scale": args.dir_scale, "top": args.top,
        "max_chains": args.max_chains, "beam": args.beam, "prove": args.prove, "max_nodes": args.max_nodes}))
    if args.plot:
        from softbot.interfaces.plots_design import plot_chain_designs

        plot_chain_designs(args.plot, r)
    _print_chain(r, args.json)
    return 0


def _print_chain(r: Any, as_json: bool) -> None:
    import numpy as np

    rows = []
    for k, d in enumerate(r.designs):
        blocks = ",".join(map(str, d.ids)) if not r.custom else "; ".join(
            f"{b['D'] * 1e3:.3f}/{b['L'] * 1e3:.2f}/{b['lambda1']:.3f}" for b in d.blocks)
        rows.append([k + 1, blocks, ",".join(f"{np.degrees(p):g}" for p in d.phi),
                     ",".join(f"{v / 1e3:.4g}" for v in d.voltages), d.error * 1e3, d.search_error * 1e3, d.stable])
    head = ["rank", "D/L/lambda1 (mm, mm, -)" if r.custom else "ids (base to tip)", "phi deg", "voltage kV",
            "error mm", "search error mm", "stable"]
    notes = []
    if r.search == "exhaustive":
        notes.append(f"searched all {r.space} chains ({r.evaluated} coupled equilibria) in {r.seconds:.3g} s")
    else:
        gap = "none pruned: the search was exhaustive" if r.pruned == 0 else (
            f"no chain of the space has a search error below {r.bound * 1e3:.4g} mm (rigorous bound), gap "
            f"{r.gap * 1e3:.4g} mm" + (": the best found is the optimum of the search" if r.gap == 0 else ""))
        notes.append(f"beam search over {r.space} chains ({r.evaluated} coupled equilibria, {r.pruned} prefixes "
                     f"pruned); {gap}; {r.seconds:.3g} s")
        c = r.certificate
        if c is not None:
            notes.append(f"branch and bound: {c.nodes} prefixes bounded, {c.solved} chains solved; " + (
                "proven" if c.proven else
                f"stopped at block {c.stopped_at} (more than --max-nodes prefixes alive): the bound is the one it "
                "reached"))
    notes.append("errors are those of the verified forward solve (sweep_chain from 0 V)")
    notes += [f"dropped {why}" for why in r.dropped]
    if not r.designs:
        notes.append("no design found with a stable forward solve")
    print_result(r, as_json=as_json, headers=head, rows=rows, notes=tuple(notes),
                 title=f"design chain: {len(r.targets)} target(s), {r.search} search")


def run_gripper(args: argparse.Namespace) -> int:
    check_png_path(args.plot)
    import numpy as np

    from softbot.interfaces.design_readers import design_gripper, read_design_gripper

    # the reader the explorer's gripper design page uses too (interfaces/design_readers.py)
    inputs = read_design_gripper({
        "object_mass": args.object_mass, "object_width": args.object_width, "friction": args.friction,
        "safety": args.safety, "blocks": args.blocks, "from": args.ids_from, "fingers": args.fingers,
        "base_angle": args.base_angle, "base_gap": args.base_gap, "voltage": args.voltage, "top": args.top,
        "verify": args.verify})
    mass, width, mu, safety = inputs.object_mass, inputs.object_width, inputs.friction, inputs.safety
    r = design_gripper(inputs)
    if args.plot:
        from softbot.interfaces.plots_design import plot_gripper_designs

        plot_gripper_designs(args.plot, r)
    rows = [[k + 1, ",".join(map(str, d.ids)), d.n_fingers, np.degrees(d.base_angle), d.base_gap * 1e3,
             d.voltage / 1e3, d.grasp_force, d.required_force, 100 * d.margin,
             ", ".join(f.name for f in d.flags) or "-"] for k, d in enumerate(r.designs)]
    notes = [f"screened {r.screened} fingers x base angles; {r.verified} forward grasp solves; {r.seconds:.3g} s",
             "each design's force is its forward grasp solve on the ramp ending at its voltage"]
    notes += [f"rejected {why}" for why in r.rejected]
    if not r.designs:
        notes.append("no candidate holds the object with the asked margin")
    # the flags: each kind once, at its worst over the designs shown (per design: --json)
    print_result(r, as_json=args.json, rows=rows, notes=tuple(notes),
                 headers=["rank", "ids", "fingers", "base angle [deg]", "base gap [mm]", "voltage [kV]",
                          "grasp force [N]", "required [N]", "margin [%]", "flags"],
                 title=f"design gripper: {mass * 1e3:g} g, {width * 1e3:g} mm, mu={mu:g}, safety {safety:g}")
    return 0
