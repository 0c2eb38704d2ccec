"""``softbot grasp``: grasp force of identical fingers made of chains of blocks (paper Section 4.3)."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

from softbot.interfaces.cli.common import (
    BLOCK_SET_HELP,
    add_output_options,
    add_set_option,
    check_png_path,
    parse_sets,
    print_result,
)
from softbot.robotfile.document import load_robot_file

if TYPE_CHECKING:
    from softbot.robotfile.chain import GripperInputs


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "grasp",
        help="grasp force of identical chain fingers on an object",
        description="Fingers hang from a palm, tilted inward by --base-angle, bases --base-gap apart; the "
        "voltage is ramped until the tips touch the object's faces, then the tips stick and the grasp "
        "force is solved at each higher voltage. Defaults: the paper's demonstration (two fingers of two "
        "ID-36 blocks, 8 g object).",
    )
    p.add_argument("robot", nargs="?", default=None, metavar="ROBOT.toml",
                   help="a chain robot file with [gripper] and [object] tables (optional; e.g. examples/gripper.toml)")
    p.add_argument("--ids", default=None, help="design IDs of one finger, base to tip (default 36,36)")
    p.add_argument("--fingers", type=int, default=None, help="number of fingers N_f sharing the weight (default 2)")
    p.add_argument("--object-mass", default=None, help="object mass (default 8g)")
    p.add_argument("--object-width", default=None, help="object width between the faces (default 20mm)")
    p.add_argument("--friction", default=None, help="fingertip-object friction coefficient (default 0.5)")
    p.add_argument("--base-angle", default=None, help="inward tilt of the finger bases (default 45deg)")
    p.add_argument("--base-gap", default=None, help="distance between finger bases, or auto (face at mid-stroke)")
    p.add_argument("--voltage", default=None, help="voltage ramp (default 0:2.8:0.05kV)")
    add_set_option(p, BLOCK_SET_HELP)
    add_output_options(p)
    p.set_defaults(func=run)


def read_inputs(args: argparse.Namespace) -> GripperInputs:
    """The gripper's inputs from the file (if given) and the flags, which override it."""
    from softbot.robotfile.chain import read_gripper

    flags = {"ids": args.ids, "fingers": args.fingers, "object_mass": args.object_mass,
             "object_width": args.object_width, "friction": args.friction, "base_angle": args.base_angle,
             "base_gap": args.base_gap, "voltage": args.voltage, "sets": parse_sets(args.set)}
    doc = None if args.robot is None else load_robot_file(args.robot)
    return read_gripper(doc, flags)


def run(args: argparse.Namespace) -> int:
    check_png_path(args.plot)
    inputs = read_inputs(args)
    import numpy as np  # the compute layers, once the input is accepted

    from softbot.studies.kinds.gripper import grasp

    a = grasp(inputs)
    g, r = a.gripper, a.grasp
    if args.plot:
        from softbot.interfaces.plots import plot_grasp

        plot_grasp(args.plot, g, r, flags=a.flags)
    step = max(1, len(r.voltage) // 15)
    rows = [[r.voltage[k] / 1e3, *np.degrees(r.theta[k]), r.tip[k, 0] * 1e3, r.in_contact[k], r.normal_force[k]]
            for k in range(0, len(r.voltage), step)]
    tv = "never" if r.touch_voltage is None else f"{r.touch_voltage / 1e3:.4g} kV"
    force = f"{r.grasp_force:.4g} N" if np.isfinite(r.grasp_force) else "not found (no converged contact solve)"
    notes = (f"fingertips touch at {tv}; grasp force {force} per finger at {r.voltage[-1] / 1e3:g} kV;"
             f" required {r.required_force:.4g} N ({g.object_mass * 1e3:g} g, {g.n_fingers} fingers,"
             f" mu={g.friction:g}) -> {'holds' if r.reaches_required else 'does NOT hold'}",)
    print_result(a, args.json, rows=rows, title="grasp (one finger; the others mirror it)",
                 headers=["voltage kV", *[f"theta{j + 1} deg" for j in range(r.theta.shape[1])], "tip X mm",
                          "contact", "grasp force N"], notes=notes)
    return 0
