"""``softbot reproduce NAME``: each number the paper states beside softbot's, with the difference."""

from __future__ import annotations

import argparse

from softbot.interfaces.cli.common import add_output_options, print_json, print_table
from softbot.studies.papers.reproduce import REPRODUCTIONS, reproduce  # the names only; each study loads on use


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("reproduce", help="the papers' stated numbers beside softbot's")
    p.add_argument("name", choices=sorted(REPRODUCTIONS), help="which paper")
    add_output_options(p, plot=False)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    rows = reproduce(args.name)
    if args.json:
        print_json(
            {
                "study": args.name,
                "rows": [
                    {
                        "quantity": r.quantity,
                        "paper": r.paper,
                        "softbot": r.softbot,
                        "difference": r.difference,
                        "unit": r.unit,
                        "tolerance": r.tolerance,
                        "uncertainty": r.uncertainty,
                        "within": r.within,
                        "note": r.note,
                        "flags": [f.as_dict() for f in r.flags],
                    }
                    for r in rows
                ],
            }
        )
    else:
        print_table(
            ["quantity", "paper", "softbot", "difference", "unit", "tolerance", "within", "flags"],
            [[r.quantity, r.paper, r.softbot, r.difference, r.unit, r.tolerance, r.within,
              ", ".join(dict.fromkeys(f.name for f in r.flags)) or "-"] for r in rows],
            title=f"reproduction: {args.name}",
        )
        for r in rows:
            if r.note:
                print(f"- {r.quantity}: {r.note}")
    return 0
