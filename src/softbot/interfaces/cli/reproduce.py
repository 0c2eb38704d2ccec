"""``softbot reproduce NAME``: each number the paper states beside softbot's, with the difference."""

from __future__ import annotations

import argparse

from softbot.interfaces.cli.common import add_output_options, print_result
from softbot.studies.papers.reproduce import REPRODUCTIONS, reproduce  # the names only; each study loads on use


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("reproduce", help="the papers' stated numbers beside softbot's")
    p.add_argument("name", choices=sorted(REPRODUCTIONS), help="which paper")
    add_output_options(p, plot=False)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    answer = reproduce(args.name)
    rows = answer.rows
    print_result(answer, as_json=args.json, title=f"reproduction: {args.name}",
                 headers=["quantity", "paper", "softbot", "difference", "unit", "tolerance", "within", "flags"],
                 rows=[[r.quantity, r.paper, r.softbot, r.difference, r.unit, r.tolerance, r.within,
                        ", ".join(dict.fromkeys(f.name for f in r.flags)) or "-"] for r in rows],
                 notes=tuple(f"- {r.quantity}: {r.note}" for r in rows if r.note))
    return 0
