"""``softbot design ROBOT.toml --maximize OUTPUT | --minimize OUTPUT --free NAME=LOW:HIGH[,...]
[--choose NAME=a,b,c ...]``: the design of any robot file that makes one of its outputs best.

``add_arguments(p)`` and ``run(args)`` are what ``softbot design robot`` (``softbot design ROBOT.toml``)
dispatches to (``interfaces/cli/design.py``).
"""

from __future__ import annotations

import argparse

from softbot.errors import InputError
from softbot.interfaces.cli import common
from softbot.interfaces.cli.sweep import check_out, open_store, progress_bar, write_out
from softbot.robotfile.document import load_robot_file, with_values


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("robot", metavar="ROBOT.toml",
                   help="the robot file (TOML with units), e.g. examples/piezo_crawler.toml")
    goal = p.add_mutually_exclusive_group()
    goal.add_argument("--maximize", metavar="OUTPUT", help="the output to make largest (e.g. speed_mm_s)")
    goal.add_argument("--minimize", metavar="OUTPUT", help="the output to make smallest (e.g. f1_hz)")
    p.add_argument("--free", action="append", default=[], metavar="NAME=LOW:HIGH",
                   help="a field free in a range, with its unit (e.g. leg_length=40:70mm,leg_angle=30:75deg); "
                        "repeatable")
    p.add_argument("--choose", action="append", default=[], metavar="NAME=a,b,c",
                   help="a field chosen from a list of values (e.g. spike_angle=30,40,50,60deg); repeatable")
    p.add_argument("--peak-over", metavar="NAME=RANGE",
                   help="an inner axis searched at every design for the largest --peak-of (e.g. "
                        "frequency=110:700:10Hz: each crawler driven at its own speed peak), batched for walkers")
    p.add_argument("--peak-of", default="speed_mm_s", help="the output whose peak --peak-over finds")
    p.add_argument("--samples", type=int, default=9, metavar="N",
                   help="grid values per free range in the exploration (default 9)")
    p.add_argument("--starts", type=int, default=3, metavar="K",
                   help="local refinements, from the K best explored points (default 3)")
    p.add_argument("--max-evals", type=int, default=80, metavar="N",
                   help="point evaluations per refinement (default 80)")
    p.add_argument("--chunk", type=int, default=256, metavar="N", help="exploration points per chunk (default 256)")
    p.add_argument("--out", metavar="FILE.nc|FILE.zarr",
                   help="write the exploration's landscape (every output at every grid point); its points are "
                        "kept as they finish (FILE.parts/, or the Zarr store itself)")
    p.add_argument("--resume", action="store_true",
                   help="continue an interrupted design to the same --out: explored points are not computed again")
    common.add_cluster_options(p)
    common.add_device_option(p)
    common.add_set_option(p, common.FRAME_SET_HELP)
    common.add_output_options(p)


def run(args: argparse.Namespace) -> int:
    common.check_png_path(args.plot)
    objective = args.maximize or args.minimize
    if not objective:
        raise InputError("--maximize", "give the output to make best: --maximize OUTPUT or --minimize OUTPUT")
    if not args.free and not args.choose:
        raise InputError("--free", "give at least one free range (--free NAME=LOW:HIGH) or choice (--choose)")
    for name in ("samples", "starts", "max_evals", "chunk"):
        if getattr(args, name) < 1:
            raise InputError(f"--{name.replace('_', '-')}", f"must be at least 1, got {getattr(args, name)}")
    if args.out is not None and args.out.lower().endswith(".csv"):
        raise InputError("--out", f"{args.out!r}: the landscape is N-D; use FILE.nc or FILE.zarr")
    check_out(args.out, args.resume, args.chunk, 2)
    doc = with_values(load_robot_file(args.robot), common.parse_sets(args.set))
    from softbot.studies.kinds.registry import check_kind
    check_kind(doc)
    common.select_device(args.device)
    from softbot.interfaces.dask_sweep import check_cluster_options, cluster
    from softbot.studies.engines import design_robot as dr

    check_cluster_options(args.workers, args.scheduler)

    free = [dr.parse_free(doc, item) for text in args.free for item in dr.split_items(text)]
    choices = [dr.parse_choice(doc, item) for text in args.choose for item in dr.split_items(text)]
    peak = None
    if args.peak_over:
        from softbot.studies.engines.sweep import parse_axis

        try:
            peak = parse_axis(doc, args.peak_over)
        except InputError as exc:
            raise InputError(exc.field.replace("--over", "--peak-over"), exc.message) from None
    bar = progress_bar("exploring", quiet=args.quiet)
    spec = {"command": "design", "robot": doc, "free": args.free, "choose": args.choose, "samples": args.samples,
            "peak_over": args.peak_over, "peak_of": args.peak_of}
    axes = dr.exploration_axes(doc, free, choices, args.samples)
    store, chunk = open_store("design", args.out, spec, args.resume, axes, args.chunk)
    try:
        with cluster(args.workers, args.scheduler) as executor:
            result = dr.design(doc, objective, free, choices, maximize=args.maximize is not None,
                               samples=args.samples, starts=args.starts, max_evals=args.max_evals,
                               executor=executor, chunk=chunk, progress=None if args.json else bar,
                               peak=peak, peak_of=args.peak_of, store=store)
    except KeyboardInterrupt:
        from softbot.interfaces.sweep_store import interrupted

        return interrupted("design", len(store.finished()) if store is not None else 0, "points", store)
    except InputError:
        if store is not None:
            store.discard_if_empty()  # refused before it explored anything (an output the robot lacks)
        raise
    write_out(args.out, store, result.landscape)
    if args.plot:
        from softbot.interfaces.plots_design_robot import plot_design

        plot_design(result, args.plot)
    if args.json:
        common.print_result(result)
        return 0
    unit = result.landscape.unit(objective)
    rows: list[list[object]] = [[name, v, u] for name, (v, u) in result.optimum_shown().items()]
    rows.append([f"{objective} ({result.sense})", result.value, unit])
    notes = []
    for r in result.refinements:
        where = ", ".join(f"{f.name}={f.shown(x):.6g}{f.unit}" for f, x in zip(result.free, r.end, strict=True))
        notes.append(f"refined to {where or 'the choice'}: {objective} = {r.value:.6g} {unit} "
                     f"({r.evaluations} evaluations, {'converged' if r.converged else 'not converged: ' + r.message})")
    notes.append(f"{result.evaluations} evaluations; verified at the optimum by the kind's point evaluation")
    notes += [f"wrote {written}" for written in (args.out, args.plot) if written]
    common.print_result(result, as_json=False, headers=["field", "optimum", "unit"], rows=rows,
                        title=f"design: {result.robot}", notes=tuple(notes))
    return 0

