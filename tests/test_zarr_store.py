"""``softbot sweep ... --out F.zarr`` (issue 11, item 4): the output is a chunked Zarr store that is
itself the resumable store (interfaces/zarr_store.py). The finished store, ``xr.open_zarr``, holds the
dataset the ``.nc`` output of the same sweep holds (``assert_identical``); a reader sees the finished
points while the sweep runs; a sweep SIGKILLed after its first chunk marker resumes to the
uninterrupted store; a chunk written without its marker (torn) is computed again; a live run's store
is not shared; ``--workers 2`` writes the in-process store. Robots: tests/clamped_mass_beam.toml (a
~0.1 s modal analysis per point, a zero thickness fails with its reason) and a synthetic evaluator with
a curve, a boolean and a word axis (no model: milliseconds)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from interrupting import wait_for_files
from roundoff import assert_close_datasets, assert_close_json

pytest.importorskip("zarr")

import xarray as xr  # noqa: E402

from softbot.errors import InputError  # noqa: E402
from softbot.interfaces import writers  # noqa: E402
from softbot.interfaces.zarr_store import MARKS, POINTS, ZarrStore  # noqa: E402
from softbot.robotfile.document import load_robot_file  # noqa: E402
from softbot.studies.engines import sweep as sw  # noqa: E402
from softbot.units import Q_  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
ROBOT = ROOT / "tests" / "clamped_mass_beam.toml"
ENV = {**os.environ, "PYTHONPATH": str(ROOT / "src")}


def _same_as_nc(zarr_path: Path, nc_path: Path) -> None:
    with xr.open_zarr(zarr_path) as z, xr.open_dataset(nc_path, engine="scipy") as n:
        z, n = z.load(), n.load()
    xr.testing.assert_identical(z, n)
    for k in n.variables:  # units and kinds are attributes: identical compares them; say it plainly too
        assert z[k].attrs == n[k].attrs, k
    assert not (zarr_path / MARKS).exists() and not (zarr_path / POINTS).exists()


# --- a synthetic sweep: a word axis, a curve output along an inner axis, a boolean, failed points ---

INNER = sw.Axis(name="frequency", path="parameters.frequency", values=np.array([10.0, 20.0, 30.0]), unit="Hz",
                texts=("10 Hz", "20 Hz", "30 Hz"))


@dataclass
class Synthetic:
    """f_hz = 2 x + [square], ok = x > 30 mm, a curve of 3 values; (60 mm, square) raises. Counts its
    points; ``stop_after`` raises KeyboardInterrupt at that point (Ctrl-C)."""

    method: str = "synthetic"
    seen: list[tuple[float, str]] = field(default_factory=list)
    stop_after: int = 0

    def point(self, doc: dict[str, Any]) -> dict[str, Any]:
        p = doc["parameters"]
        x, shape = float(Q_(p["mass_x"]).to("mm").magnitude), str(p["shape"])
        self.seen.append((x, shape))
        if self.stop_after and len(self.seen) == self.stop_after:
            raise KeyboardInterrupt
        if x == 60 and shape == "square":
            raise ValueError("no such design")
        return {"f_hz": 2 * x + (shape == "square"), "ok": x > 30, "curve_m_s": np.array([x, 2 * x, np.nan])}


def _synthetic() -> tuple[dict[str, Any], list[sw.Axis]]:
    doc = load_robot_file(ROBOT)
    doc["parameters"]["shape"] = "round"
    return doc, [sw.parse_axis(doc, "mass_x=20:60:20mm"), sw.word_axis(doc, "parameters.shape", ["round", "square"])]


def test_curves_booleans_words_and_failures_equal_the_netcdf(tmp_path: Path) -> None:
    doc, axes = _synthetic()
    ref = sw.run_sweep(doc, axes, outputs=Synthetic(), inner=INNER, chunk=4)
    writers.write_netcdf(ref, tmp_path / "ref.nc")
    out = tmp_path / "s.zarr"
    store = ZarrStore.open(out, {"test": "synthetic"}, resume=False)
    store.prepare(axes, 4)
    live: list[xr.Dataset] = []

    def look(done: int, total: int) -> None:  # a reader, while the sweep runs (after the first chunk)
        if done == 5 and not live:
            with xr.open_zarr(out, group=POINTS) as ds:
                live.append(ds.load())

    got = sw.run_sweep(doc, axes, outputs=Synthetic(), inner=INNER, store=store, chunk=store.chunk, progress=look)
    store.finish(got)
    _same_as_nc(out, tmp_path / "ref.nc")
    with xr.open_zarr(out) as z:
        assert z["curve_m_s"].dims == ("mass_x", "shape", "frequency") and z["shape"].values.tolist() == [
            "round", "square"]
        assert z["reason"].values[2, 1] == "ValueError: no such design" and z["failed"].values[2, 1] == 1
    (ds,) = live  # the first chunk's 4 points, flat along `point`, each axis a coordinate
    assert ds["finished"].values.tolist() == [1, 1, 1, 1, 0, 0]
    assert ds["mass_x"].values.tolist() == [20, 20, 40, 40, 60, 60] and ds["mass_x"].attrs["units"] == "mm"
    assert ds["f_hz"].values[:4].tolist() == [40, 41, 80, 81] and np.isnan(ds["f_hz"].values[4:]).all()
    assert ds["curve_m_s"].shape == (6, 3) and ds["ok"].attrs["kind"] == "bool"


def test_a_torn_chunk_is_computed_again(tmp_path: Path) -> None:
    doc, axes = _synthetic()
    ref = sw.run_sweep(doc, axes, outputs=Synthetic(), inner=INNER, chunk=2)
    writers.write_netcdf(ref, tmp_path / "ref.nc")
    out, spec = tmp_path / "t.zarr", {"test": "torn"}
    store = ZarrStore.open(out, spec, resume=False)
    store.prepare(axes, 2)
    with pytest.raises(KeyboardInterrupt):  # Ctrl-C at the 5th point: chunks 0 and 1 are in
        sw.run_sweep(doc, axes, outputs=Synthetic(stop_after=5), inner=INNER, store=store, chunk=2)
    assert store.finished() == {0, 1, 2, 3}
    # chunk 1 torn: its data written (here: garbage in one file) but its marker never was; and a zarr
    # file write killed before its rename
    (out / MARKS / "chunk-000000001.json").unlink()
    torn = out / POINTS / "f_hz" / "c" / "1"
    assert torn.exists()
    torn.write_bytes(b"\x00torn")
    (out / POINTS / "f_hz" / "c" / "2.0123.partial").write_bytes(b"half")
    again = ZarrStore.open(out, spec, resume=True)
    again.prepare(axes, 256)  # a resumed store keeps its chunk size
    assert again.chunk == 2 and again.finished() == {0, 1}
    ev = Synthetic()
    got = sw.run_sweep(doc, axes, outputs=ev, inner=INNER, store=again, chunk=again.chunk)
    assert ev.seen == [(40.0, "round"), (40.0, "square"), (60.0, "round"), (60.0, "square")], \
        "only the torn chunk and the missing one are computed"
    assert not list(out.rglob("*.partial"))
    again.finish(got)
    _same_as_nc(out, tmp_path / "ref.nc")


def test_a_finish_killed_after_the_grid_is_redone(tmp_path: Path) -> None:
    """Killed after the grid was written into the root group but before the running parts went: the
    store is still a kept run; resuming computes nothing and writes the grid afresh."""
    doc, axes = _synthetic()
    ref = sw.run_sweep(doc, axes, outputs=Synthetic(), inner=INNER)
    writers.write_netcdf(ref, tmp_path / "ref.nc")
    out, spec = tmp_path / "f.zarr", {"test": "finish"}
    store = ZarrStore.open(out, spec, resume=False)
    store.prepare(axes, 4)
    got = sw.run_sweep(doc, axes, outputs=Synthetic(), inner=INNER, store=store, chunk=4)
    writers.write_zarr(got, out, 1)  # the grid in (in other chunks than finish writes), then the kill
    with pytest.raises(InputError, match="--resume"):
        ZarrStore.open(out, spec, resume=False)
    again = ZarrStore.open(out, spec, resume=True)
    again.prepare(axes, 4)
    ev = Synthetic()
    again.finish(sw.run_sweep(doc, axes, outputs=ev, inner=INNER, store=again, chunk=4))
    assert ev.seen == []
    _same_as_nc(out, tmp_path / "ref.nc")


def test_parts_across_chunks_keep_every_point(tmp_path: Path) -> None:
    """Records that are not one whole chunk (another chunk size than the store's): a marked chunk is
    unmarked, rewritten whole with its old and new points, and marked again."""
    doc, axes = _synthetic()
    ref = sw.run_sweep(doc, axes, outputs=Synthetic(), inner=INNER)
    writers.write_netcdf(ref, tmp_path / "ref.nc")
    out = tmp_path / "p.zarr"
    store = ZarrStore.open(out, {"test": "parts"}, resume=False)
    store.prepare(axes, 4)
    got = sw.run_sweep(doc, axes, outputs=Synthetic(), inner=INNER, store=store, chunk=3)
    assert json.loads((out / MARKS / "chunk-000000000.json").read_text()) == [0, 1, 2, 3]
    assert sorted(store.done()) == list(range(6))
    store.finish(got)
    _same_as_nc(out, tmp_path / "ref.nc")


def test_a_live_runs_store_is_refused_and_a_kept_one_needs_resume(tmp_path: Path) -> None:
    out = tmp_path / "l.zarr"
    first = ZarrStore.claim(out, {"a": 1}, resume=False)
    for resume in (False, True):  # the store is the output: a second live run may not write it
        with pytest.raises(InputError, match="still going"):
            ZarrStore.claim(out, {"a": 1}, resume=resume)
    first.release()  # the run ends without finishing: its store is left, and now nobody holds it
    with pytest.raises(InputError, match="--resume to continue"):
        ZarrStore.claim(out, {"a": 1}, resume=False)
    with pytest.raises(InputError, match="different sweep"):
        ZarrStore.claim(out, {"a": 2}, resume=True)
    again = ZarrStore.claim(out, {"a": 1}, resume=True)
    assert again.digest == first.digest
    again.release()
    with pytest.raises(InputError, match="no interrupted run"):
        ZarrStore.claim(tmp_path / "none.zarr", {"a": 1}, resume=True)
    (tmp_path / "mine.zarr").mkdir()
    (tmp_path / "mine.zarr" / "notes.txt").write_text("mine")
    with pytest.raises(InputError, match="not a Zarr store"):
        ZarrStore.claim(tmp_path / "mine.zarr", {"a": 1}, resume=False)
    assert (tmp_path / "mine.zarr" / "notes.txt").read_text() == "mine"


def test_cli_zarr_equals_the_netcdf_and_a_finished_store_is_rewritten(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from softbot.interfaces.cli.main import main

    over = [str(ROBOT), "--over", "mass_x=20:80:20mm", "--over", "thickness=0,1mm", "--chunk", "3", "--json"]
    assert main(["sweep", *over, "--out", str(tmp_path / "a.nc")]) == 0
    ref = capsys.readouterr().out
    for _ in range(2):  # a second run to a finished store writes it afresh (as a second .nc run would)
        assert main(["sweep", *over, "--out", str(tmp_path / "b.zarr")]) == 0
        assert capsys.readouterr().out == ref
        _same_as_nc(tmp_path / "b.zarr", tmp_path / "a.nc")
    assert main(["sweep", *over, "--out", str(tmp_path / "b.zarr"), "--resume"]) == 2
    assert "no interrupted run" in capsys.readouterr().err


def test_the_default_path_never_imports_zarr(tmp_path: Path) -> None:
    code = ("import sys\nfrom softbot.interfaces.cli.main import main\n"
            f"assert main(['sweep', {str(ROBOT)!r}, '--over', 'mass_x=20,30mm', '--json', '--out', "
            f"{str(tmp_path / 'x.nc')!r}]) == 0\n"
            "assert 'zarr' not in sys.modules, 'zarr imported'\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=ENV, timeout=300)
    assert r.returncode == 0, r.stderr


def _cmd(out: Path, *extra: str) -> list[str]:
    return [sys.executable, "-m", "softbot.interfaces.cli.main", "sweep", str(ROBOT), "--over",
            "mass_x=10:90:10mm", "--over", "thickness=0,1,1.5mm", "--out", str(out), "--chunk", "3", "--json",
            *extra]


N = 27


def test_a_killed_zarr_sweep_resumes_to_the_uninterrupted_store(tmp_path: Path,
                                                               capsys: pytest.CaptureFixture[str]) -> None:
    from softbot.interfaces.cli.main import main

    ref = tmp_path / "ref.zarr"
    assert main(_cmd(ref)[3:]) == 0  # the uninterrupted runs, in this process
    first = capsys.readouterr().out
    assert main(_cmd(tmp_path / "ref.nc")[3:]) == 0
    assert capsys.readouterr().out == first

    out = tmp_path / "out.zarr"
    marks = out / MARKS
    proc = subprocess.Popen(_cmd(out), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=ENV)
    wait_for_files(proc, marks, "chunk-*.json", 1, "sweep")
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    kept = sum(len(json.loads(p.read_text())) for p in marks.glob("chunk-*.json"))
    assert 3 <= kept < N and (out / POINTS).exists() and not (out / "f1_hz").exists(), "no grid yet"

    assert main(_cmd(out)[3:]) == 2, "a kept run is never overwritten silently"
    assert "--resume" in capsys.readouterr().err

    done = subprocess.run(_cmd(out, "--resume"), capture_output=True, text=True, env=ENV, timeout=600)
    assert done.returncode == 0, done.stderr
    assert f"resuming: {kept} of {N} points kept, {N - kept} to compute" in done.stderr
    assert done.stdout == first
    with xr.open_zarr(ref) as a, xr.open_zarr(out) as b:
        xr.testing.assert_identical(a.load(), b.load())
    _same_as_nc(out, tmp_path / "ref.nc")
    print(f"\nzarr resume: killed after {kept} of {N} points, resumed computing {N - kept}; the store equals "
          "the uninterrupted one and the .nc")


def test_two_workers_write_the_in_process_store(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("distributed")
    from softbot.interfaces.cli.main import main

    over = [str(ROBOT), "--over", "mass_x=20:80:20mm", "--over", "thickness=0,1mm", "--chunk", "3", "--json"]
    assert main(["sweep", *over, "--out", str(tmp_path / "a.zarr")]) == 0
    ref = capsys.readouterr().out
    r = subprocess.run([sys.executable, "-m", "softbot.interfaces.cli.main", "sweep", *over,
                        "--out", str(tmp_path / "b.zarr"), "--workers", "2"],
                       capture_output=True, text=True, env=ENV, timeout=300)
    assert r.returncode == 0, r.stderr
    assert_close_json(r.stdout, ref)  # the workers are other processes: equal to round-off (tests/roundoff.py)
    with xr.open_zarr(tmp_path / "a.zarr") as a, xr.open_zarr(tmp_path / "b.zarr") as b:
        assert_close_datasets(a.load(), b.load())
