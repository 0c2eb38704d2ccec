"""``softbot sweep ROBOT.toml --over NAME=RANGE [...] [--set ...] [--out FILE.nc|.csv|.zarr] [--plot P.png]``."""

from __future__ import annotations

import argparse
import sys
from typing import TYPE_CHECKING, Any

from softbot.errors import InputError
from softbot.interfaces.cli.common import (
    FRAME_SET_HELP,
    add_cluster_options,
    add_device_option,
    add_output_options,
    add_set_option,
    check_png_path,
    parse_sets,
    print_result,
    select_device,
)
from softbot.robotfile.document import load_robot_file, with_values

if TYPE_CHECKING:
    from softbot.interfaces.sweep_store import SweepStore
    from softbot.interfaces.zarr_store import ZarrStore


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("sweep", help="N-D parameter sweep over any numeric field of a robot file")
    p.add_argument("robot", metavar="ROBOT.toml",
                   help="the robot file (frame or chain), e.g. examples/piezo_crawler.toml")
    p.add_argument(
        "--over", action="append", default=[], metavar="NAME=RANGE",
        help="an axis: start:stop:step or a,b,c with a unit (e.g. leg_length=40:70:10mm); repeatable",
    )
    p.add_argument(
        "--peak-over", metavar="NAME=RANGE",
        help="an inner axis searched at every point for the largest --peak-of (e.g. frequency=110:700:10Hz: "
             "each design driven at its own speed peak); walking robots evaluate it in one batch",
    )
    p.add_argument("--peak-of", default="speed_mm_s",
                   help="the output whose peak --peak-over finds (default speed_mm_s)")
    p.add_argument("--out", metavar="FILE.nc|FILE.csv|FILE.zarr",
                   help="write the labelled result (CSV: one axis only; Zarr: a chunked store that fills as "
                        "the points finish and is itself the resumable store)")
    p.add_argument("--output", help="which output to plot (default: the first two)")
    p.add_argument("--resume", action="store_true",
                   help="continue an interrupted sweep to the same --out: finished points (kept in FILE.parts/ "
                        "as they are computed, or in FILE.zarr itself) are not computed again")
    p.add_argument("--chunk", type=int, default=256, metavar="N",
                   help="points computed and kept together (default 256): an interruption loses at most one chunk "
                        "(a resumed .zarr keeps the chunk it was started with)")
    add_cluster_options(p)
    add_device_option(p)
    add_set_option(p, FRAME_SET_HELP)
    add_output_options(p)
    p.set_defaults(func=run, own_progress=True)


def check_out(out: str | None, resume: bool, chunk: int, n_axes: int) -> None:
    """``--out``, ``--resume`` and ``--chunk`` of a command whose result is a sweep, refused in one line."""
    if out is not None and not out.lower().rstrip("/").endswith((".nc", ".csv", ".zarr")):
        raise InputError("--out", f"{out!r} must end in .nc (NetCDF), .csv (one axis) or .zarr (Zarr store)")
    if out is not None and out.lower().endswith(".csv") and n_axes != 1:
        raise InputError("--out", "a CSV file holds one axis; use FILE.nc for an N-D sweep")
    if resume and out is None:
        raise InputError("--resume", "needs --out: the interrupted run's points are kept beside its output")
    if chunk < 1:
        raise InputError("--chunk", f"must be at least 1, got {chunk}")


def _is_zarr(out: str) -> bool:
    return out.lower().rstrip("/").endswith(".zarr")


def open_store(command: str, out: str | None, spec: dict[str, Any], resume: bool, axes: list[Any],
               chunk: int) -> tuple[SweepStore | ZarrStore | None, int]:
    """The resumable store of a sweep written to ``out`` (None without ``out``) and the chunk size to run
    with (a resumed Zarr store keeps its own): ``FILE.parts/`` beside a .nc or .csv, the store itself for
    .zarr. Says ``resuming: ...`` on a resumed run."""
    if out is None:
        return None, chunk
    import math

    from softbot.interfaces.sweep_store import SweepStore, resuming

    store: SweepStore | ZarrStore | None
    if _is_zarr(out):  # the output is the store (imports zarr)
        from softbot.interfaces.zarr_store import ZarrStore

        zs = ZarrStore.claim(out, spec, resume=resume)
        zs.prepare(axes, chunk)
        store, chunk = zs, zs.chunk
    else:
        store = SweepStore.claim(out, spec, resume=resume)
    if resume and store is not None:
        resuming(command, len(store.finished()), math.prod(len(a.values) for a in axes), "points")
    return store, chunk


def write_out(out: str | None, store: SweepStore | ZarrStore | None, result: Any) -> None:
    """The finished sweep ``result`` to ``out`` (.zarr: into its store; .csv; .nc), the parts store removed."""
    if out is None:
        return
    from softbot.interfaces import writers
    from softbot.interfaces.sweep_store import SweepStore

    if _is_zarr(out):
        from softbot.interfaces.zarr_store import ZarrStore

        assert isinstance(store, ZarrStore)
        store.finish(result)  # the grid into the store, the running parts out
    elif out.lower().endswith(".csv"):
        writers.write_sweep_csv(result, out)
    else:
        writers.write_netcdf(result, out)
    if isinstance(store, SweepStore):
        store.remove()  # the output holds every point now


def run(args: argparse.Namespace) -> int:
    check_png_path(args.plot)
    if not args.over:
        raise InputError("--over", "give at least one axis, e.g. --over leg_length=40:70:10mm")
    check_out(args.out, args.resume, args.chunk, len(args.over))
    doc = with_values(load_robot_file(args.robot), parse_sets(args.set))
    from softbot.studies.kinds.registry import check_kind
    check_kind(doc)  # an unknown kind is refused before any work
    select_device(args.device)
    from softbot.interfaces.dask_sweep import check_cluster_options, cluster
    from softbot.studies.engines import sweep as sw

    check_cluster_options(args.workers, args.scheduler)  # before a store is made: a refusal leaves nothing

    axes = [sw.parse_axis(doc, item) for item in args.over]
    peak = sw.parse_axis(doc, args.peak_over) if args.peak_over else None
    if args.output is not None:  # refused before any work, not after the sweep
        args.output = output_name(doc, args.output, peak)
    spec = {"robot": doc, "over": args.over, "peak_over": args.peak_over, "peak_of": args.peak_of}
    store, chunk = open_store("sweep", args.out, spec, args.resume, axes, args.chunk)
    try:
        with cluster(args.workers, args.scheduler) as executor:
            result = sw.run_sweep(doc, axes, progress=progress_bar(quiet=args.quiet), peak=peak, peak_of=args.peak_of,
                                  store=store, chunk=chunk, executor=executor)
    except KeyboardInterrupt:
        from softbot.interfaces.sweep_store import interrupted

        return interrupted("sweep", len(store.finished()) if store is not None else 0, "points", store)
    if args.output is not None and args.output not in result.outputs:  # one this robot has none of (theta5_deg of
        # a 3-block chain, f_rayleigh_hz without a [rayleigh] table): known once its points are computed
        raise InputError("--output", f"no output {args.output!r}; outputs: {', '.join(result.outputs)}")
    from softbot.interfaces import writers

    write_out(args.out, store, result)
    if args.plot:
        writers.plot_sweep(result, args.plot, args.output)
    if args.json:
        print_result(result)
    else:
        names = list(result.outputs)
        rows = []
        import itertools

        import numpy as np

        for idx in itertools.product(*(range(len(a.values)) for a in axes)):
            row: list[object] = [f"{a.values[i]:g}" for a, i in zip(axes, idx, strict=True)]
            for k in names:
                v = result.outputs[k][idx]
                row.append(None if np.isnan(v) else (bool(v > 0.5) if k in result.bool_outputs else float(v)))
            row.append(str(result.reasons[idx]) or "")
            rows.append(row)
        def head(k: str) -> str:
            u = result.unit(k)
            return f"{k} [{u}]" if u else k

        heads = [f"{a.name} [{a.unit}]" if a.unit else a.name for a in axes] + [head(k) for k in names] + [
            "failed because"]
        nfail = int(result.failed.sum())
        notes = ((f"{nfail} of {result.failed.size} points failed (reasons above)",) if nfail else ()) + (
            (f"wrote {args.out}",) if args.out else ())
        print_result(result, as_json=False, headers=heads, rows=rows, title=f"sweep: {result.robot}", notes=notes)
    return 0


def output_name(doc: dict[str, Any], name: str, peak: Any = None) -> str:
    """The sweep's name for ``--output`` ``name``: the robot kind's own (for an alias such as ``f1`` or
    ``walk.speed_mm_s``), or what a ``--peak-over`` search adds (``peak_<axis>``, ``peak_at_edge``);
    InputError naming ``--output`` where a sweep point records no such output (one the robot lacks, or
    one only fit and design ask for by name)."""
    from softbot.studies.kinds.registry import kind_of

    added = (f"peak_{peak.name}", "peak_at_edge") if peak is not None else ()
    if name in added:
        return name
    kind = kind_of(doc)
    recorded = ", ".join([o.name for o in kind.outputs if o.default] + list(added))
    try:
        out = kind.output(name)
    except InputError:
        raise InputError("--output", f"the {kind.name} robot has no output {name!r}; a sweep records: "
                                     f"{recorded}") from None
    if not out.default:
        raise InputError("--output", f"{name!r} is not recorded by a sweep point (fit and design ask for it by "
                                     f"name); a sweep records: {recorded}")
    return out.canonical(name)


def progress_bar(desc: str = "sweep", quiet: bool = False):  # type: ignore[no-untyped-def]
    """A ``run_sweep`` progress callback drawing a bar on stderr (stdout stays the answer's); silent with
    ``--quiet`` and when stderr is not a terminal (a log file gets no bar)."""
    from tqdm import tqdm

    if quiet or not sys.stderr.isatty():
        return lambda done, total: None

    bar: dict[str, tqdm] = {}

    def update(done: int, total: int) -> None:
        if "b" not in bar:  # a resumed run starts where the kept points end
            bar["b"] = tqdm(total=total, initial=done - 1, desc=desc, unit="pt", file=sys.stderr, leave=False)
        bar["b"].update(1)
        if done == total:
            bar["b"].close()

    return update
