"""``softbot table``: the 84-design look-up table at any voltages and loads."""

from __future__ import annotations

import argparse

from softbot.errors import InputError
from softbot.interfaces.cli.blockopts import overrides, parse_loads, parse_voltages
from softbot.interfaces.cli.common import (
    BLOCK_SET_HELP,
    add_cluster_options,
    add_device_option,
    add_output_options,
    add_set_option,
    print_result,
    select_device,
)
from softbot.models.designs import design


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("table", help="the 84-design look-up table (IDs as in the paper)")
    p.add_argument("--voltage", default="0kV", help="voltage, list or ramp with unit (default 0kV)")
    p.add_argument("--load", default="0g", help="tip load(s) as masses (1,3,6g) or forces (N), each >= 0; default 0")
    p.add_argument("--out", metavar="FILE.csv", help="write every row to CSV (or .nc for NetCDF)")
    p.add_argument("--resume", action="store_true",
                   help="continue an interrupted table to the same --out: finished designs (kept in FILE.parts/ "
                        "as they are solved) are not solved again")
    p.add_argument("--chunk", type=int, default=12, metavar="N",
                   help="designs solved and kept together (default 12): an interruption loses at most one chunk")
    add_cluster_options(p)
    add_set_option(p, BLOCK_SET_HELP)
    add_output_options(p, plot=False)
    add_device_option(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    select_device(args.device)
    sets = overrides(args)
    import numpy as np  # the compute layers, once the input read without them is accepted

    from softbot.components.dea_block import G
    from softbot.robotfile.block_inputs import check_values
    from softbot.studies.engines.table import look_up_table

    for i in (1, 84):  # validate overrides against both ends of the grid
        D, L, lam = design(i)
        check_values({"D": D, "L": L, "lambda1": lam, **sets}, where=f"design {i}: ")
    if args.out and not args.out.lower().endswith((".csv", ".nc")):
        raise InputError("--out", f"{args.out!r} must end in .csv or .nc")
    if args.resume and args.out is None:
        raise InputError("--resume", "needs --out: the interrupted run's designs are kept beside its output")
    if args.chunk < 1:
        raise InputError("--chunk", f"must be at least 1, got {args.chunk}")
    from softbot.interfaces.dask_sweep import check_cluster_options, cluster  # (dask only for --workers/--scheduler)

    check_cluster_options(args.workers, args.scheduler)  # refused before a store is started
    voltages = parse_voltages(args.voltage)
    loads = parse_loads(args.load)
    store = None
    n = 84
    if args.out:
        from softbot.interfaces.sweep_store import SweepStore, resuming

        spec = {"command": "table", "voltage_v": voltages.tolist(), "load_n": loads.tolist(), "parameters": sets,
                "chunk": args.chunk}
        store = SweepStore.claim(args.out, spec, resume=args.resume)
        if args.resume and store is not None:  # (claim never gives None to --resume)
            resuming("table", len(store.finished()), n, "designs")
    try:
        with cluster(args.workers, args.scheduler) as executor:
            answer = look_up_table(voltages, loads, sets, store=store, chunk=args.chunk, executor=executor)
    except InputError:
        if store is not None and not args.resume and not store.finished():
            store.remove()  # (a scheduler out of reach): no empty store is left to be refused as an interrupted run
        raise
    except KeyboardInterrupt:
        from softbot.interfaces.sweep_store import interrupted

        return interrupted("table", len(store.finished()) if store is not None else 0, "designs", store)
    t = answer.table
    if args.out:
        from softbot.interfaces import writers

        if args.out.lower().endswith(".nc"):
            writers.write_netcdf(t, args.out)
        else:
            writers.write_table_csv(t, args.out)
        if store is not None:
            store.remove()  # the output holds every design now
    deg = np.degrees(t.theta)
    shown = sorted({0, len(t.voltage) - 1})  # the first and the last voltage
    headers = ["ID", "D mm", "L mm", "lambda1"] + [
        f"theta deg @ {t.voltage[k] / 1e3:g} kV, {t.load[j] / G * 1e3:.3g} g" for k in shown for j in range(len(t.load))
    ]
    rows = [[int(t.ids[i]), t.D[i] * 1e3, t.L[i] * 1e3, t.lambda1[i]]
            + [deg[i, k, j] for k in shown for j in range(len(t.load))] for i in range(len(t.ids))]
    notes = ((f"{int((~t.valid).sum())} point(s) have no stable equilibrium on the branch from 0 V (shown as -)",)
             if not t.valid.all() else ()) + ((f"wrote {args.out}",) if args.out else ())
    print_result(answer, as_json=args.json, headers=headers, rows=rows, title="look-up table (lambda1*lambda2 = 2.5)",
                 notes=notes, out=args.out)
    return 0
