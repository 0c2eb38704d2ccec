"""``softbot modes ROBOT.toml [--method fem|rayleigh] [--n 5] [--set payload=9g]``: natural frequencies.

JSON: ``frequencies_hz`` (list), ``method``, ``symmetry`` (per mode), ``converged``; with
``--method rayleigh`` the robot's ``[rayleigh]`` reduced model gives one frequency (its sub-system
energies are listed too, with ``transverse``, ``castigliano_min_per_dx2`` and ``above_castigliano``:
the bound check of the EF strain energy against ½ YI/Γ), or, for a robot without one, Rayleigh's
quotient of the frame's static deflection under its drive (an upper bound of the FEM fundamental).
"""

from __future__ import annotations

import argparse

from softbot.errors import InputError
from softbot.interfaces.cli.common import (
    FRAME_SET_HELP,
    add_output_options,
    add_set_option,
    check_png_path,
    parse_sets,
    print_result,
)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("modes", help="natural frequencies and mode shapes of a frame robot")
    p.add_argument("robot", metavar="ROBOT.toml", help="a frame robot file, e.g. examples/bristle_robot.toml")
    p.add_argument("--method", choices=["fem", "rayleigh"], default="fem",
                   help="fem: the frame's finite-element modes (default); rayleigh: the file's reduced Rayleigh "
                        "model, or Rayleigh's quotient of the static deflection under the drive")
    p.add_argument("--n", type=int, default=5,
                   help="how many modes (fem; default 5); a free frame lists its 3 rigid-body modes besides")
    add_set_option(p, FRAME_SET_HELP)
    add_output_options(p)
    p.set_defaults(func=run)


def load_frame_robot(path: str, sets: list[str]):  # type: ignore[no-untyped-def]
    """The frame robot file at ``path`` with ``--set`` items applied (softbot.robotfile.frame_robot)."""
    from softbot.robotfile.frame_robot import read_frame_file

    return read_frame_file(path, parse_sets(sets))


def run(args: argparse.Namespace) -> int:
    check_png_path(args.plot)
    if args.n < 1:
        raise InputError("--n", "must be at least 1")
    robot = load_frame_robot(args.robot, args.set)
    if args.method == "rayleigh" and args.plot:
        raise InputError("--plot", "mode-shape plots need --method fem")
    from softbot.studies.kinds import frame_dynamics

    if args.method == "rayleigh":
        r = frame_dynamics.rayleigh(robot)
        if robot.rayleigh is None:  # Rayleigh's classical quotient of the static deflection
            print_result(r, as_json=args.json, headers=["quantity", "value"], title=f"modes: {robot.name}",
                         rows=[["f_n [Hz]", r.frequency_hz]])
            return 0
        verdict = "an upper bound" if r.above_castigliano else "NOT a bound"
        print_result(r, as_json=args.json, headers=["sub-system", "U / dx^2 (J/m^2)", "K* / dx^2 (kg)"],
                     rows=[[k, r.strain[k], r.kinetic[k]] for k in r.strain], title=f"modes: {robot.name}",
                     notes=(f"f_n = {r.frequency_hz:.4g} Hz   (dF/dx = {r.ratio:.4f}, dtheta/dx = {r.dtheta:.4g} 1/m)",
                            f"EF strain energy {r.strain['EF']:.4g} J/m^2 per dx^2 against the Castigliano minimum "
                            f"{r.castigliano_min:.4g}: {verdict}"))
        return 0
    res = frame_dynamics.modes(robot, n=args.n)
    rows: list[list[object]] = [[f"R{i + 1}", 0.0, "rigid-body (" + ("x", "y", "rotation")[i] + ")"]
                                for i in range(res.rigid_body_modes)]
    rows += [[i + 1, f, s] for i, (f, s) in enumerate(zip(res.frequencies_hz, res.symmetry, strict=True))]
    print_result(res, as_json=args.json, headers=["mode", "frequency [Hz]", "symmetry"], rows=rows,
                 title=f"modes: {robot.name}", notes=(f"eigen-residual {res.residual:.1e}",))
    if args.plot:
        from softbot.interfaces.plots_frame import plot_modes

        plot_modes(args.plot, robot.model, res, title=robot.name)
    return 0
