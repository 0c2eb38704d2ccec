"""Pieces shared by the sub-commands: --set parsing, output as table / JSON / PNG."""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable
from typing import Any

from softbot.errors import InputError
from softbot.robotfile.document import parse_sets as parse_sets  # one reader of --set, the explorer's too

# Registering a command imports nothing heavy (no numpy, pint or JAX): ``softbot --help`` and input
# refused early stay well under a second. Each command's ``run`` imports what it computes with.


def describe_later(p: argparse.ArgumentParser, describe: Callable[[], str]) -> None:
    """Give ``p`` the description ``describe()`` when its help is shown (softbot's parser calls it), for
    a description that needs a compute module (a parameter list, say): registering imports nothing."""
    p.describe = describe  # type: ignore[attr-defined]


def add_output_options(p: argparse.ArgumentParser, plot: bool = True) -> None:
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    if plot:
        p.add_argument("--plot", metavar="FILE.png", help="write a plot for people (its folder must exist)")


BLOCK_SET_HELP = (
    "Block defaults t0=43.13um, h_c=14.40mm are identified from the paper's stated 3-30 deg table range; "
    "the earlier t0=50um, h_c=8mm remain available by --set (docs/building_blocks.md)"
)


# --set examples of the robot-file commands, from their own files (examples/*.toml)
FRAME_SET_HELP = ("e.g. payload=9g, L_BD=20mm (examples/bristle_robot.toml) or leg_angle=60deg "
                  "(examples/piezo_crawler.toml): a dotted or unique field name of the robot file")


def add_set_option(p: argparse.ArgumentParser, extra: str = "") -> None:
    """``--set``; ``extra`` gives the command's own examples (the default: a block's parameters)."""
    frame = extra == FRAME_SET_HELP
    what = ("override a field of the robot file, with its unit; repeatable; " if frame else
            "override a block parameter, with its unit (e.g. t0=50um, E_NiTi=45GPa); repeatable. ")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", help=what + extra)


def _json_text(obj: Any) -> str:
    """A result (its ``to_json()``) or a dict of results and numbers as indented JSON, through
    ``softbot.results.dumps``: arrays as lists, non-finite numbers as null, never NaN."""
    from softbot.results import dumps

    return json.dumps(json.loads(dumps(obj)), indent=2) + "\n"


def print_json(obj: Any) -> None:
    sys.stdout.write(_json_text(obj))


def print_flags(flags: Any) -> None:
    """Each flag of an answer as one short line under its table (name, value against limit, what it means;
    at most 120 characters): the model's validity, never left silent. The full reason and its source are
    in ``--json`` and docs/validity.md."""
    from softbot.validity import short_line

    shown = list(flags)
    for f in shown:
        print(short_line(f))
    if shown:
        print("(each flag's full reason and source: --json, or docs/validity.md)")


def print_result(result: Any, as_json: bool = True, headers: list[str] | None = None,
                 rows: list[list[Any]] | None = None, title: str | None = None, omit: tuple[str, ...] = (),
                 notes: tuple[str, ...] = (), more: tuple[tuple[list[str], list[list[Any]]], ...] = (),
                 **extra: Any) -> None:
    """A command's answer, the one way every command prints one. ``as_json``: the result's
    ``to_json()`` (method, converged, flags first) with ``extra`` keys and without ``omit``'s. Else a
    head of ``method``, ``converged`` and how many ``flags``, the table (``headers``, ``rows``) and
    ``more`` tables (headers, rows), the ``notes`` on them, then each flag's line."""
    if as_json:
        out = {**result.to_json(), **extra}
        print_json({k: v for k, v in out.items() if k not in omit})
        return
    import numpy as np

    conv = np.asarray(result.converged)
    flags = list(result.flags)
    print(f"method: {result.method}")
    ok = bool(np.all(conv))
    some = "" if conv.ndim == 0 or ok else f" ({int(np.sum(~conv.astype(bool)))} of {conv.size} not)"
    print(f"converged: {'yes' if ok else 'no'}{some}")
    print(f"flags: {len(flags)} (each on its line under the table)" if flags else "flags: none")
    if headers is not None and rows is not None:
        print_table(headers, rows, title=title)
    for more_headers, more_rows in more:
        print_table(more_headers, more_rows)
    for line in notes:
        print(line)
    print_flags(flags)


def print_table(headers: list[str], rows: list[list[Any]], title: str | None = None) -> None:
    """A readable plain-text table (rich when the terminal supports it)."""
    from rich.console import Console
    from rich.table import Table

    table = Table(title=title, show_lines=False)
    for h in headers:
        table.add_column(h, justify="right")
    for r in rows:
        table.add_row(*[_fmt(v) for v in r])
    Console(width=max(100, 14 * len(headers))).print(table)


def _fmt(v: Any) -> str:
    import numpy as np

    if v is None:
        return "-"
    if isinstance(v, bool | np.bool_):
        return "yes" if v else "no"
    if isinstance(v, float | np.floating):
        if not math.isfinite(float(v)):
            return "-"
        return f"{float(v):.4g}"
    return str(v)


# Options that name an output, by their argparse dest, checked before any work (``check_output_paths``).
OUTPUT_OPTIONS = {"plot": "--plot", "out": "--out", "csv": "--out", "animate": "--animate"}

OUTPUT_RULE = "softbot creates no folders: make it first"


def check_output_path(path: str, field: str, folder: bool = False) -> None:
    """Refuse (one line, exit 2) an output that cannot be written, before any work and writing nothing:
    its folder must exist and take a new file (probed with a temporary file that is removed at once);
    an existing output must be a file (or, for ``folder`` outputs such as a Zarr store or the demo's
    report folder, a folder)."""
    import os
    import tempfile
    from pathlib import Path

    if not path or not path.strip():
        raise InputError(field, "is empty; give a file name")
    target = Path(path)
    if target.exists() and not folder and target.is_dir():
        raise InputError(field, f"{path!r} is a folder; give a file name")
    parent = target.parent if str(target.parent) else Path(".")
    if not parent.is_dir():
        why = "is a file, not a folder" if parent.exists() else f"does not exist ({OUTPUT_RULE})"
        raise InputError(field, f"cannot write {path!r}: {str(parent)!r} {why}")
    try:
        fd, probe = tempfile.mkstemp(prefix=".softbot-write-test-", dir=parent)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise InputError(field, f"cannot write a file in {str(parent)!r} ({exc.strerror or exc})") from None
    if target.exists() and not target.is_dir() and not os.access(target, os.W_OK):
        raise InputError(field, f"{path!r} exists and cannot be overwritten")


def check_output_paths(args: argparse.Namespace) -> None:
    """Every output option of a parsed command line (``OUTPUT_OPTIONS``), checked by ``check_output_path``;
    a command's own folder outputs are named by its ``folder_outputs`` default."""
    folders = set(getattr(args, "folder_outputs", ()) or ())
    for dest, field in OUTPUT_OPTIONS.items():
        value = getattr(args, dest, None)
        if isinstance(value, str):
            is_folder = dest in folders or value.lower().rstrip("/").endswith(".zarr")
            check_output_path(value, field if dest != "csv" else "--csv", folder=is_folder)


def check_png_path(path: str | None, field: str = "--plot") -> None:
    if path is not None and not path.lower().endswith(".png"):
        raise InputError(field, f"{path!r} must end in .png")


def add_device_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--device", choices=("cpu", "gpu"),
                   help="where JAX computes: cpu (forced), or gpu (a CUDA device; refused when JAX sees none). "
                        "Default: JAX's own choice")


def select_device(name: str | None) -> None:
    """Put JAX on ``name`` before any compute: ``cpu`` forces its CPU backend; ``gpu`` needs a CUDA device
    and is refused (InputError, exit 2) when JAX sees none. None leaves JAX's default."""
    if name is None:
        return
    if name not in ("cpu", "gpu"):
        raise InputError("--device", f"{name!r} must be cpu or gpu")
    import os

    import jax

    if name == "cpu":
        os.environ["JAX_PLATFORMS"] = "cpu"  # and for the processes this one starts (Dask workers)
        jax.config.update("jax_platforms", "cpu")
        jax.config.update("jax_default_device", jax.devices("cpu")[0])
        return
    # allocate GPU memory as needed, not 75 % of it up front: Dask workers started from this process share
    # the one device with it (read when the backend starts, which the next line does)
    os.environ.setdefault("XLA_PYTHON_CLIENT_PREALLOCATE", "false")
    try:
        gpus = jax.devices("gpu")
    except RuntimeError:
        gpus = []
    if not gpus:
        raise InputError("--device", "gpu asked for, but JAX sees no CUDA device (install jax[cuda12] on a "
                                     "machine with one, or use --device cpu)")
    jax.config.update("jax_default_device", gpus[0])


def add_cluster_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--workers", type=int, metavar="N",
                   help="compute the chunks on a local Dask cluster of N worker processes (1 thread each)")
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                   help="compute the chunks on the running Dask cluster at this scheduler address")


class _StopOnWrite:
    """stdout that ends the stderr spinner before the answer's first character (the two share a terminal)."""

    def __init__(self, stream: Any, stop: Callable[[], None]) -> None:
        self._stream, self._stop = stream, stop

    def write(self, text: str) -> int:
        self._stop()
        return self._stream.write(text)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._stream, name)


class working:
    """A sign of life on stderr while a command computes: a rich spinner with the elapsed time, only when
    stderr is a terminal and not ``--quiet``; it ends before the answer is printed. Commands that draw
    their own progress bar (sweep, design ROBOT.toml) pass ``show=False``."""

    def __init__(self, text: str, show: bool = True) -> None:
        self.text, self.show = text, show
        self._status: Any = None
        self._stdout: Any = None

    def __enter__(self) -> working:
        if self.show and sys.stderr.isatty():
            from rich.console import Console

            self._status = Console(stderr=True).status(f"{self.text} (JAX compiles on a first run)")
            self._status.start()
            self._stdout = sys.stdout
            sys.stdout = _StopOnWrite(sys.stdout, self.stop)  # type: ignore[assignment]  # a text stream
        return self

    def stop(self) -> None:
        if self._status is not None:
            self._status.stop()
            self._status = None
        if self._stdout is not None:
            sys.stdout, self._stdout = self._stdout, None

    def __exit__(self, *exc: object) -> None:
        self.stop()
