"""Sweeps on Dask distributed (issue 11, item 4): a 2-worker ``LocalCluster`` gives the in-process
sweep's results (the same failed points and reasons, every number to round-off: tests/roundoff.py says
why a worker process need not give the same bits), and a worker killed mid-run loses no point: its
chunk runs again elsewhere, the store holds every point once, and the final file equals the in-process
one. The robot is tests/clamped_mass_beam.toml (a ~50 ms modal analysis per point); a zero
thickness makes a point fail (its reason is recorded)."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("distributed")

from interrupting import kill_one_busy_worker  # noqa: E402
from roundoff import assert_close_arrays, assert_close_datasets, assert_close_json  # noqa: E402
from softbot.interfaces import writers  # noqa: E402
from softbot.interfaces.dask_sweep import DaskExecutor, cluster  # noqa: E402
from softbot.interfaces.sweep_store import SweepStore  # noqa: E402
from softbot.robotfile.document import load_robot_file  # noqa: E402
from softbot.studies.engines import sweep as sw  # noqa: E402
from softbot.studies.engines.frame_outputs import sweep_outputs  # noqa: E402

ROBOT = Path(__file__).with_name("clamped_mass_beam.toml")


@dataclass(frozen=True)
class SlowOutputs:
    """The kind's outputs, each point taking at least ``delay`` s: chunks are still running on the
    workers when one of them is killed."""

    delay: float = 0.3
    method: str = "the kind's sweep_outputs, slowed down"

    def point(self, doc: dict[str, Any]) -> dict[str, Any]:
        time.sleep(self.delay)
        return dict(sweep_outputs(doc))


def _axes(doc: dict[str, Any]) -> list[sw.Axis]:
    return [sw.parse_axis(doc, "mass_x=20:80:20mm"), sw.parse_axis(doc, "thickness=0,1,1.5mm")]


def _same(a: sw.SweepResult, b: sw.SweepResult) -> None:
    assert list(a.outputs) == list(b.outputs)
    for k in a.outputs:
        assert_close_arrays(a.outputs[k], b.outputs[k], k)  # computed in other processes: to round-off
    assert np.array_equal(a.failed, b.failed) and a.reasons.tolist() == b.reasons.tolist()


@pytest.fixture(scope="module")
def executor():  # type: ignore[no-untyped-def]
    import cloudpickle

    cloudpickle.register_pickle_by_value(sys.modules[__name__])  # the workers cannot import this test file
    with cluster(2, None) as ex:
        yield ex


def test_two_workers_equal_the_in_process_sweep(executor: DaskExecutor) -> None:
    doc = load_robot_file(ROBOT)
    ref = sw.run_sweep(doc, _axes(doc), chunk=2)
    assert ref.failed[:, 0].all() and not ref.failed[:, 1:].any()  # zero thickness fails, with its reason
    assert all("must be > 0 m (a section has a positive thickness)" in r for r in ref.reasons[:, 0])
    seen: list[int] = []
    got = sw.run_sweep(doc, _axes(doc), chunk=2, executor=executor, progress=lambda i, n: seen.append(i))
    _same(ref, got)
    assert seen == list(range(1, 13)), "the progress counts every point once"


def test_a_killed_worker_loses_no_point(executor: DaskExecutor, tmp_path: Path) -> None:
    doc = load_robot_file(ROBOT)
    ev = SlowOutputs()
    ref = sw.run_sweep(doc, _axes(doc), chunk=2, outputs=ev)
    writers.write_netcdf(ref, tmp_path / "ref.nc")

    kill_one_once, killed, _ = kill_one_busy_worker(executor.client)

    store = SweepStore.open(tmp_path / "out.nc", {"test": "killed worker"}, resume=False)
    got = sw.run_sweep(doc, _axes(doc), chunk=2, outputs=ev, executor=executor, store=store,
                       progress=kill_one_once)
    assert killed
    _same(ref, got)
    kept = store.gather(12)  # raises if a point is missing or kept twice
    assert kept.points.size == 12
    writers.write_netcdf(got, tmp_path / "out.nc")
    import xarray as xr

    with xr.open_dataset(tmp_path / "ref.nc") as a, xr.open_dataset(tmp_path / "out.nc") as b:
        assert_close_datasets(a.load(), b.load())


def test_resume_with_workers_computes_only_the_missing_chunks(executor: DaskExecutor, tmp_path: Path) -> None:
    doc = load_robot_file(ROBOT)
    ref = sw.run_sweep(doc, _axes(doc), chunk=2)
    spec = {"test": "resume"}
    store = SweepStore.open(tmp_path / "r.nc", spec, resume=False)
    store.keep(sw.evaluate_chunk(doc, _axes(doc), sw.KindOutputs(sw.kind_of(doc)), [0, 1]))
    store = SweepStore.open(tmp_path / "r.nc", spec, resume=True)
    counted: list[int] = []
    got = sw.run_sweep(doc, _axes(doc), chunk=2, executor=executor, store=store,
                       progress=lambda i, n: counted.append(i))
    _same(ref, got)
    assert counted[0] == 3 and counted[-1] == 12  # the two kept points are not computed again


def test_cluster_options_refused_in_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from softbot.interfaces.cli.main import main

    for extra, word in ((["--workers", "0"], "--workers"), (["--scheduler", "localhost:1"], "--scheduler"),
                        (["--workers", "2", "--scheduler", "tcp://127.0.0.1:1"], "--workers")):
        out = tmp_path / "s.nc"
        assert main(["sweep", str(ROBOT), "--over", "mass_x=20,30mm", "--out", str(out), *extra]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and word in err[0], err
        assert not list(tmp_path.iterdir())  # refused before a store was made: nothing to --resume after it


def test_the_default_path_never_imports_dask(tmp_path: Path) -> None:
    # softbot imports dask only for --workers/--scheduler. (pint, on its own import, loads dask.base
    # when dask is installed, for its dask-array support: that is pint's, and --help loads no pint.)
    code = ("import sys\nfrom softbot.interfaces.cli.main import main\n"
            "try:\n    main(['--help'])\nexcept SystemExit:\n    pass\n"
            "assert not [m for m in sys.modules if m.split('.')[0] in ('dask', 'distributed')]\n"
            f"assert main(['sweep', {str(ROBOT)!r}, '--over', 'mass_x=20,30mm', '--json']) == 0\n"
            "assert 'distributed' not in sys.modules and 'dask.distributed' not in sys.modules\n")
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1] / "src")}
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300)
    assert r.returncode == 0, r.stderr


def test_cli_sweep_with_two_workers_writes_the_in_process_file(tmp_path: Path,
                                                               capsys: pytest.CaptureFixture[str]) -> None:
    from softbot.interfaces.cli.main import main

    over = [str(ROBOT), "--over", "mass_x=20:80:20mm", "--over", "thickness=0,1mm", "--chunk", "3", "--json"]
    assert main(["sweep", *over, "--out", str(tmp_path / "a.nc")]) == 0
    ref = capsys.readouterr().out
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1] / "src")}
    r = subprocess.run([sys.executable, "-m", "softbot.interfaces.cli.main", "sweep", *over,
                        "--out", str(tmp_path / "b.nc"), "--workers", "2"],
                       capture_output=True, text=True, env=env, timeout=300)
    assert r.returncode == 0, r.stderr
    assert_close_json(r.stdout, ref)
    assert not (tmp_path / "b.nc.parts").exists()
    import xarray as xr

    with xr.open_dataset(tmp_path / "a.nc") as a_, xr.open_dataset(tmp_path / "b.nc") as b_:
        assert_close_datasets(a_.load(), b_.load())


def test_a_running_scheduler_and_the_design_exploration(executor: DaskExecutor) -> None:
    from softbot.studies.engines import design_robot as dr

    doc = load_robot_file(ROBOT)
    ref = sw.run_sweep(doc, _axes(doc), chunk=5)
    with cluster(None, executor.client.scheduler.address) as other:  # --scheduler tcp://HOST:PORT
        assert other is not None and other.client is not executor.client
        _same(ref, sw.run_sweep(doc, _axes(doc), chunk=5, executor=other))
    free = [dr.parse_free(doc, "mass_x=30:70mm")]
    a = dr.design(doc, "f1_hz", free, [], maximize=False, samples=4, starts=2, max_evals=12)
    b = dr.design(doc, "f1_hz", free, [], maximize=False, samples=4, starts=2, max_evals=12, executor=executor,
                  chunk=1)  # the two refinements run on the workers too, side by side
    _same(a.landscape, b.landscape)
    # a worker's round-off (tests/roundoff.py) may turn a simplex another way at a near-tie, so the searches
    # agree to their own stopping size (XATOL of the 40 mm range), not bit for bit
    assert len(b.refinements) == 2 and [r.start for r in a.refinements] == [r.start for r in b.refinements]
    for ra, rb in zip(a.refinements, b.refinements, strict=True):
        assert rb.end == pytest.approx(ra.end, abs=2 * dr.XATOL * 0.04)
    assert a.optimum == pytest.approx(b.optimum, abs=2 * dr.XATOL * 0.04)
    assert b.value == pytest.approx(a.value, rel=1e-9)
