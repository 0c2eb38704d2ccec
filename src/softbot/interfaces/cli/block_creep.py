"""``softbot block|chain ... --film PARAMS.toml``: a block or chain whose film creeps, answering a voltage
history in time.

The options and the answer's tables live here. ``--film`` selects the command's run that answers in time
(``cli/block.py:run_in_time``, ``cli/chain.py:run_in_time``, each calling its kind's creeping entry,
``studies.kinds.block.creeping_block`` / ``studies.kinds.chain.creeping_chain``), in place of its run up
the ``--voltage`` ramp: one analysis per run, chosen when the options are parsed.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from typing import Any

from softbot.interfaces.cli.common import print_result

_HISTORY = ("voltage_step", "voltage_ramp", "voltage_square", "duration", "period")


class _SelectsRun(argparse.Action):
    """``--film``: keeps the file and makes the command's run the one that answers in time."""

    def __init__(self, *args: Any, run: Callable[[argparse.Namespace], int], **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.run = run

    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace, values: Any,
                 option_string: str | None = None) -> None:
        setattr(namespace, self.dest, values)
        namespace.func = self.run


def add_creep_options(p: argparse.ArgumentParser, run_in_time: Callable[[argparse.Namespace], int]) -> None:
    """The creep options; ``--film`` selects ``run_in_time`` as the command's run."""
    g = p.add_argument_group("creep (a viscohyperelastic film, from softbot material fit)")
    g.add_argument("--film", metavar="PARAMS.toml", action=_SelectsRun, run=run_in_time,
                   help="the film's fitted law: the block or chain then answers in time")
    g.add_argument("--voltage-step", metavar="V", help="a step to V at t = 0 (e.g. 2kV)")
    g.add_argument("--voltage-ramp", metavar="V", help="a ramp from 0 to V over --duration")
    g.add_argument("--voltage-square", metavar="V", help="a square wave 0/V of --period (first half on)")
    g.add_argument("--period", metavar="T", help="the square wave's period (e.g. 20s)")
    g.add_argument("--duration", metavar="T", help="how long the history lasts (e.g. 60s)")
    g.add_argument("--steps", type=int, default=200, help="time steps (default 200)")
    g.add_argument("--film-state", choices=("relaxed", "fresh"), default="relaxed",
                   help="relaxed (default): the film has sat at 0 V long enough to relax; fresh: stretched at t = 0")


def refuse_history(args: argparse.Namespace) -> None:
    """A voltage history's flag given without ``--film`` refused (it would be ignored: the block answers
    its ``--voltage`` ramp)."""
    given = [f for f in _HISTORY if getattr(args, f) is not None]
    if given:
        from softbot.errors import InputError

        raise InputError("--" + given[0].replace("_", "-"), "a voltage history needs the film's creeping law: "
                         "--film PARAMS.toml (softbot material fit writes one); without it the block answers --voltage")


def history_texts(args: argparse.Namespace) -> dict[str, Any]:
    """The voltage history's flags as typed, for the block's or chain's reader to read with the rest
    (``robotfile.chain.read_voltage_history``'s arguments)."""
    return {"texts": {k: getattr(args, f"voltage_{k}") for k in ("step", "ramp", "square")},
            "duration": args.duration, "period": args.period, "steps": args.steps}


def _deg(x: float) -> str:
    import numpy as np

    return f"{np.degrees(x):.4f} deg" if np.isfinite(x) else "no stable equilibrium"


def show_creep(args: argparse.Namespace, answer: Any, history: Any) -> None:
    """A creeping block's answer (``softbot.studies.kinds.block.CreepAnswer``) along its voltage history
    (``softbot.robotfile.chain.VoltageHistory``): 25 rows of its table, and ``--plot``."""
    import numpy as np

    r = answer.creep
    if args.plot:
        _plot(args.plot, r, f"block with film {answer.film} ({answer.model}), {history.kind} to "
                            f"{history.amplitude / 1e3:g} kV")
    keep = np.unique(np.linspace(0, len(r.t) - 1, min(len(r.t), 25)).astype(int))

    note = (f"t = 0+ (instantaneous): {_deg(r.theta_instantaneous)}; t -> inf at the last voltage (relaxed moduli): "
            f"{_deg(r.theta_relaxed)}")
    print_result(answer, as_json=args.json, headers=["t s", "voltage kV", "theta deg", "stable", "slack"],
                 rows=[[r.t[i], r.voltage[i] / 1e3, np.degrees(r.theta[i]), r.stable[i], r.slack[i]] for i in keep],
                 title=f"creeping block, film {answer.film} ({answer.model}), initial state {r.initial}",
                 notes=(note,))


def show_chain_creep(args: argparse.Namespace, answer: Any, c: Any) -> None:
    """``softbot chain ... --film PARAMS.toml``: the creeping chain's answer (``CreepAnswer``) for the chain
    read by ``robotfile.chain.read_chain`` (``c``) along its voltage history: 25 rows, and ``--plot``."""
    import numpy as np

    history = c.history
    r = answer.creep
    label = c.label
    title = f"chain {label} with film {answer.film} ({answer.model}), {history.kind} to {history.amplitude / 1e3:g} kV"
    if args.plot:
        _plot(args.plot, r, title)
    m = r.theta.shape[1]
    keep = np.unique(np.linspace(0, len(r.t) - 1, min(len(r.t), 25)).astype(int))
    vk = r.voltage if r.voltage.ndim == 1 else r.voltage[:, 0]
    note = ("t = 0+ (instantaneous): " + ", ".join(_deg(x) for x in r.theta_instantaneous)
            + "; t -> inf at the last voltage (relaxed moduli): " + ", ".join(_deg(x) for x in r.theta_relaxed))
    print_result(answer, as_json=args.json, title=f"{title}, initial state {r.initial}", notes=(note,),
                 headers=["t s", "voltage kV", *[f"theta{j + 1} deg" for j in range(m)], "tip x mm", "tip y mm",
                          "tip z mm", "stable"],
                 rows=[[r.t[i], vk[i] / 1e3, *np.degrees(r.theta[i]), *(r.tip_position[i] * 1e3), r.stable[i]]
                       for i in keep])


def _plot(path: str, r: object, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from softbot.interfaces.files import atomic_savefig

    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    th = np.degrees(r.theta)  # type: ignore[attr-defined]
    ax.plot(r.t, th, "-")  # type: ignore[attr-defined]
    if th.ndim == 2:
        ax.legend([f"block {j + 1}" for j in range(th.shape[1])], fontsize=8)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("bending angle (deg)")
    ax.set_title(title, fontsize=9)
    atomic_savefig(fig, path)
    plt.close(fig)
