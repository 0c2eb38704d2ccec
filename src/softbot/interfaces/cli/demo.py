"""``softbot demo [--out DIR]``: the report folder of every robot softbot models."""

from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("demo", help="write a report folder (index.html + PNG plots)")
    p.add_argument("--out", default="report",
                   help="folder to write (default: report); made if missing, inside an existing folder")
    p.set_defaults(func=run, folder_outputs=("out",))


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from softbot.errors import InputError

    out = Path(args.out)
    try:  # an output place that cannot be written is bad input, found before any work
        out.mkdir(exist_ok=True)  # its parent was checked to exist (one rule for every output)
        probe = out / ".softbot-write-test"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        raise InputError("--out", f"cannot write to {str(out)!r}: {exc.strerror or exc}") from None
    from softbot.interfaces.cli.common import print_result
    from softbot.interfaces.report.demo import run_demo

    report = run_demo(out)
    print_result(report, as_json=False, title=f"report: {report.index}", headers=["section", "ran", "seconds"],
                 rows=[[t, ok, round(sec, 2)] for t, ok, sec in report.sections])
    return 0 if all(report.converged) else 1
