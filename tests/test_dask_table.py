"""The look-up table on Dask distributed (issue 11, item 4, "the same for design and table"): a
2-worker ``LocalCluster`` solves the chunks of designs as tasks and gives the in-process table bit for
bit (the same chunks, so the same batches), each chunk kept in the store as it arrives; a worker killed
mid-run loses no design; a run interrupted with workers resumes to the same table, solving only the
chunks it had not kept. The grid (0 and 4 kV, 0 and 3 g) is small but takes the careful fallback on
16 curves, so the fallback count each chunk carries is checked too."""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("distributed")

from interrupting import kill_one_busy_worker  # noqa: E402
from softbot.components.dea_block import G  # noqa: E402
from softbot.interfaces import writers  # noqa: E402
from softbot.interfaces.dask_sweep import DaskExecutor, cluster  # noqa: E402
from softbot.interfaces.sweep_store import SweepStore  # noqa: E402
from softbot.studies.engines.table import Table, chunked_table  # noqa: E402

VOLTS = np.array([0.0, 4e3])
LOADS = np.array([0.0, 3e-3 * G])
GRID = ["--voltage", "0,4kV", "--load", "0,3g"]
N = 84
SRC = str(Path(__file__).resolve().parents[1] / "src")


def _same(a: Table, b: Table) -> None:
    for f in dataclasses.fields(Table):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if isinstance(x, np.ndarray):
            assert x.dtype == y.dtype and np.array_equal(x, y, equal_nan=True), f.name  # bit for bit
        else:
            assert x == y, f.name


# run on every worker (``client.run(exec, SLOW, {})``): each chunk of the table held SLOW_S seconds there;
# UNSLOW undoes it
SLOW_S = 0.25
SLOW = f"""
import time
import softbot.studies.engines.table as tb
real = tb.lookup_table
def slowed(*args, **kwargs):
    time.sleep({SLOW_S})
    return real(*args, **kwargs)
slowed.real = real
tb.lookup_table = slowed
"""
UNSLOW = """
import softbot.studies.engines.table as tb
tb.lookup_table = getattr(tb.lookup_table, "real", tb.lookup_table)
"""


@pytest.fixture(scope="module")
def executor():  # type: ignore[no-untyped-def]
    # the workers inherit this process's environment, where softbot.configure() (conftest) put float64 and the
    # compile cache: a fresh worker loads what another process compiled instead of compiling the table's
    # solver anew in every test. The workers still compute every chunk themselves; the cache's key holds the
    # program and the XLA flags, so a worker under other settings compiles anew and is compared bit for bit
    with cluster(2, None) as ex:
        yield ex


@pytest.fixture(scope="module")
def ref12() -> Table:
    return chunked_table(VOLTS, LOADS, chunk=12)


def test_the_workers_have_this_process_s_float64_and_compile_cache(executor: DaskExecutor) -> None:
    import jax

    got = executor.client.run(lambda: (os.environ.get("JAX_ENABLE_X64"), os.environ.get("JAX_COMPILATION_CACHE_DIR")))
    assert len(got) == 2 and set(got.values()) == {("1", jax.config.jax_compilation_cache_dir)}


def test_two_workers_equal_the_in_process_table(executor: DaskExecutor, ref12: Table) -> None:
    assert ref12.n_fallback == 16 and np.all(ref12.valid)  # the careful path was taken on some curves
    seen: list[int] = []
    got = chunked_table(VOLTS, LOADS, chunk=12, executor=executor, progress=lambda i, n: seen.append(i))
    _same(ref12, got)
    assert seen == list(range(12, N + 1, 12)), "the progress counts each chunk's designs once, as it arrives"


def test_a_killed_worker_loses_no_design(executor: DaskExecutor, tmp_path: Path) -> None:
    # chunks of 6, each held SLOW_S on the workers, so chunks are still running at the kill: a compiled chunk
    # takes milliseconds, and the compile alone (a shape the workers had not compiled) did not always hold
    # the other worker long enough (it failed here on a loaded machine, and a warm compile cache removes it)
    ref = chunked_table(VOLTS, LOADS, chunk=6)
    writers.write_table_csv(ref, tmp_path / "ref.csv")
    kill_one_once, killed, busy = kill_one_busy_worker(executor.client)

    store = SweepStore.open(tmp_path / "out.csv", {"test": "killed worker"}, resume=False)
    executor.client.run(exec, SLOW, {})
    try:
        got = chunked_table(VOLTS, LOADS, chunk=6, executor=executor, store=store, progress=kill_one_once)
    finally:
        executor.client.run(exec, UNSLOW, {})  # the worker started after the kill was never slowed
    assert killed and busy == [True], "the killed worker held a chunk"
    _same(ref, got)
    assert store.gather(N).points.size == N  # raises if a design is missing or kept twice
    writers.write_table_csv(got, tmp_path / "out.csv")
    assert (tmp_path / "out.csv").read_bytes() == (tmp_path / "ref.csv").read_bytes()


class _Counted:
    """A store that notes which designs each ``keep`` receives."""

    def __init__(self, store: SweepStore) -> None:
        self.store, self.kept = store, []  # type: list[int]

    def done(self) -> dict[int, tuple[dict[str, Any] | None, str]]:
        return self.store.done()

    def keep(self, records: dict[int, tuple[dict[str, Any] | None, str]]) -> None:
        self.kept.extend(records)
        self.store.keep(records)


def test_an_interrupted_run_with_workers_resumes_to_the_same_table(executor: DaskExecutor, ref12: Table,
                                                                   tmp_path: Path) -> None:
    spec = {"test": "resume"}
    store = SweepStore.open(tmp_path / "r.csv", spec, resume=False)

    def ctrl_c(done: int, total: int) -> None:
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        chunked_table(VOLTS, LOADS, chunk=12, executor=executor, store=store, progress=ctrl_c)
    kept = store.finished()
    assert len(kept) == 12, "the chunk that arrived is kept whole, the others not at all"
    t0 = time.monotonic()
    while any(executor.client.processing().values()):  # the chunks in flight were cancelled
        assert time.monotonic() - t0 < 10, f"tasks still running after the interruption: {executor.client.processing()}"
        time.sleep(0.05)

    again = _Counted(SweepStore.open(tmp_path / "r.csv", spec, resume=True))
    got = chunked_table(VOLTS, LOADS, chunk=12, executor=executor, store=again)
    assert sorted(again.kept) == sorted(set(range(N)) - kept), "a kept design was solved again, or one is missing"
    _same(ref12, got)
    assert again.store.gather(N).points.size == N


def test_cli_table_on_a_running_scheduler_writes_the_in_process_file(executor: DaskExecutor, tmp_path: Path,
                                                                     capsys: pytest.CaptureFixture[str]) -> None:
    from softbot.interfaces.cli.main import main

    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    assert main(["table", *GRID, "--chunk", "12", "--json", "--out", str(a)]) == 0
    ref = json.loads(capsys.readouterr().out)
    address = executor.client.scheduler.address
    assert main(["table", *GRID, "--chunk", "12", "--json", "--out", str(b), "--scheduler", address]) == 0
    got = json.loads(capsys.readouterr().out)
    assert b.read_bytes() == a.read_bytes()
    assert {**got, "out": None} == {**ref, "out": None}
    assert not Path(str(b) + ".parts").exists(), "a finished table leaves no store behind"


# one process: the default path first (it never imports dask; without --out, for the store's chunk
# files are NetCDF and xarray's to_netcdf asks dask, when installed, for its scheduler's lock), then
# --workers 2 (a local cluster of its own) to a CSV
CLI_TWICE = """
import contextlib, io, sys
from softbot.interfaces.cli.main import main
grid, out, answers = sys.argv[1:5], sys.argv[5], sys.argv[6]
texts = []
for extra in ([], ["--out", out, "--workers", "2"]):
    with contextlib.redirect_stdout(io.StringIO()) as f:
        assert main(["table", *grid, "--json", *extra]) == 0
    texts.append(f.getvalue())
    if not extra:
        assert not [m for m in sys.modules if m.split(".")[0] == "distributed"], "the default path imported dask"
open(answers, "w").write(texts[0] + "\\n" + texts[1])
"""


def test_cli_table_with_two_workers_writes_the_in_process_file(tmp_path: Path,
                                                               capsys: pytest.CaptureFixture[str]) -> None:
    from softbot.interfaces.cli.main import main

    a, b, answers = tmp_path / "a.csv", tmp_path / "b.csv", tmp_path / "answers.json"
    # the compile cache in the environment (configure()'s, inherited), so the workers of its cluster find what
    # its first run compiled (the executor fixture says why that still tests the workers' own results)
    r = subprocess.run([sys.executable, "-c", CLI_TWICE, *GRID, str(b), str(answers)], capture_output=True,
                       text=True, env={**os.environ, "PYTHONPATH": SRC}, timeout=300)
    assert r.returncode == 0, r.stderr
    assert main(["table", *GRID, "--out", str(a)]) == 0
    capsys.readouterr()
    assert b.read_bytes() == a.read_bytes()
    plain, workers = (json.loads(t) for t in answers.read_text().split("\n\n"))
    assert {**workers, "out": None} == plain
    assert not Path(str(b) + ".parts").exists(), "a finished table leaves no store behind"


def test_cluster_options_refused_in_one_line_before_a_store_is_started(tmp_path: Path,
                                                                      capsys: pytest.CaptureFixture[str]) -> None:
    from softbot.interfaces.cli.main import main

    out = tmp_path / "x.csv"
    for extra, word in ((["--workers", "0"], "--workers"), (["--scheduler", "localhost:1"], "--scheduler"),
                        (["--workers", "1", "--scheduler", "tcp://127.0.0.1:1"], "--workers")):
        assert main(["table", "--out", str(out), *extra]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and word in err[0], err
        assert not Path(str(out) + ".parts").exists(), "a refused run left a store to be refused as interrupted"
