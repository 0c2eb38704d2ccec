"""``softbot walk ROBOT.toml [--freq F] [--voltage U] [--cycles N] [--trajectories]``: steady walking."""

from __future__ import annotations

import argparse
from typing import Any

from softbot.errors import InputError
from softbot.interfaces.cli.common import (
    add_output_options,
    add_set_option,
    check_png_path,
    parse_sets,
    print_json,
    print_table,
)
from softbot.robots import load_robot_file, with_values
from softbot.units import parse_quantity


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("walk", help="steady-state gait of a walking robot: speed, step, lift-off")
    p.add_argument("robot", metavar="ROBOT.toml")
    p.add_argument("--freq", help="drive frequency with unit (e.g. 240Hz), or 'resonance' / 'peak'")
    p.add_argument("--voltage", help="drive voltage amplitude with unit (e.g. 120V)")
    p.add_argument("--cycles", type=int, help="drive cycles to simulate (the last ones are measured)")
    p.add_argument("--trajectories", action="store_true", help="include foot and body trajectories")
    add_set_option(p)
    add_output_options(p)
    p.set_defaults(func=run)


def _walker(doc: dict[str, Any]) -> Any:
    from softbot.robots import kind_module

    module = kind_module(doc)
    if not hasattr(module, "walk"):
        raise InputError("kind", f"robot kind {doc.get('kind')!r} does not walk")
    return module


def run(args: argparse.Namespace) -> int:
    check_png_path(args.plot)
    doc = load_robot_file(args.robot)
    doc = with_values(doc, parse_sets(args.set))
    if args.cycles is not None:
        if args.cycles < 2 or args.cycles > 100_000:
            raise InputError("--cycles", f"must be a whole number from 2 to 100000, got {args.cycles}")
        measure = min(int(doc.get("dynamics", {}).get("measure_cycles", 10)), max(args.cycles // 3, 1))
        doc = with_values(doc, {"cycles": args.cycles, "measure_cycles": measure})
    freq: float | str | None = None
    if args.freq is not None:
        freq = args.freq.strip() if args.freq.strip() in ("resonance", "peak") else parse_quantity(
            args.freq, "frequency", "--freq"
        )
        if isinstance(freq, float) and freq <= 0:
            raise InputError("--freq", f"must be positive, got {args.freq!r}")
    voltage = None
    if args.voltage is not None:
        voltage = parse_quantity(args.voltage, "voltage", "--voltage")
        if voltage < 0:
            raise InputError("--voltage", f"is an amplitude and must be >= 0, got {args.voltage!r}")
    module = _walker(doc)
    model = module.load(doc)
    want = args.trajectories or bool(args.plot)
    res = module.walk(model, frequency=freq, voltage=voltage, trajectories=want)
    out = res.as_dict()
    out["robot"] = str(doc.get("name", args.robot))
    out["mass_g"] = model.total_mass * 1e3
    out["modes_hz"] = [float(f) for f in model.modes_hz]
    out["fem_modes_hz"] = None if model.fem_modes_hz is None else list(model.fem_modes_hz)
    out["mass_model"] = model.mass_model
    if not args.trajectories:
        out.pop("trajectories", None)
    if args.plot:
        _plot(res, args.plot, out["robot"])
    if args.json:
        print_json(out)
    else:
        rows = [[k, out[k]] for k in (
            "frequency_hz", "voltage_v", "speed_mm_s", "step_um", "lift_off", "airborne_fraction",
            "slip_fraction", "steady", "free_stroke_um", "resonance_hz", "mass_g", "cycles",
            "steps_per_cycle",
        )]
        print_table(["quantity", "value"], rows, title=f"walk: {out['robot']}")
        print(f"method: {out['method']}")
        print(f"masses: {out['mass_model']}")
        if out["fem_modes_hz"]:
            print("frame FEM symmetric modes, feet on the ground: "
                  + ", ".join(f"{f:.4g}" for f in out["fem_modes_hz"]) + " Hz")
        if not out["steady"]:
            print("note: the step varies between the last cycles (not a periodic gait; hopping or chaos)")
    return 0


def _plot(res: Any, path: str, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from softbot.interfaces.files import atomic_savefig

    tr = res.trajectories
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    for key, label in (("right_x_um", "right foot"), ("left_x_um", "left foot"),
                       ("centre_of_mass_x_um", "centre of mass")):
        a1.plot(tr["t_ms"], tr[key], label=label)
    a1.set_ylabel("horizontal position [um]")
    a1.legend(fontsize=8)
    a1.grid(alpha=0.3)
    for key, label in (("right_z_um", "right foot height"), ("body_z_um", "body height")):
        a2.plot(tr["t_ms"], tr[key], label=label)
    a2.set_xlabel("t [ms]")
    a2.set_ylabel("vertical [um]")
    a2.legend(fontsize=8)
    a2.grid(alpha=0.3)
    fig.suptitle(f"{title}: {res.frequency_hz:.4g} Hz, {res.voltage_v:.4g} V, {res.speed_mm_s:.3g} mm/s")
    fig.tight_layout()
    atomic_savefig(fig, path)
    plt.close(fig)


