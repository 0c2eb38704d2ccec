"""The resumable store of a sweep's finished points (interfaces/sweep_store.py)."""

from __future__ import annotations

import numpy as np
import pytest

from softbot.errors import InputError
from softbot.interfaces.sweep_store import Chunk, SweepStore


def _chunk(points: list[int]) -> Chunk:
    p = np.asarray(points)
    return Chunk(p, {"f1_hz": p * 1.5, "ok": (p % 2).astype(float), "curve": np.outer(p, [1.0, 2.0, 3.0])},
                 p == 3, np.array(["boom" if i == 3 else "" for i in points], dtype=object), frozenset({"ok"}))


def test_chunks_gather_in_point_order(tmp_path):
    s = SweepStore.open(tmp_path / "out.csv", {"axes": [1, 2]}, resume=False)
    s.write(_chunk([4, 5]))
    s.write(_chunk([0, 1, 2, 3]))
    assert s.finished() == {0, 1, 2, 3, 4, 5}
    g = s.gather(6)
    np.testing.assert_array_equal(g.outputs["f1_hz"], np.arange(6) * 1.5)
    np.testing.assert_array_equal(g.outputs["curve"], np.outer(np.arange(6), [1.0, 2.0, 3.0]))
    assert g.bools == {"ok"} and list(g.outputs) == ["f1_hz", "ok", "curve"]
    assert g.failed.tolist() == [False, False, False, True, False, False]
    assert g.reasons[3] == "boom" and g.reasons[0] == ""


def test_missing_or_duplicate_points_are_an_error(tmp_path):
    s = SweepStore.open(tmp_path / "out.csv", {"a": 1}, resume=False)
    s.write(_chunk([0, 1]))
    with pytest.raises(RuntimeError, match="missing or kept twice"):
        s.gather(3)
    s.write(_chunk([1, 2]))
    with pytest.raises(RuntimeError, match="missing or kept twice"):
        s.gather(3)


def test_resume_rules(tmp_path):
    out = tmp_path / "out.nc"
    with pytest.raises(InputError, match="no interrupted run"):
        SweepStore.open(out, {"a": 1}, resume=True)
    SweepStore.open(out, {"a": 1}, resume=False).write(_chunk([0]))
    with pytest.raises(InputError, match="--resume to continue"):
        SweepStore.open(out, {"a": 1}, resume=False)
    with pytest.raises(InputError, match="different sweep"):
        SweepStore.open(out, {"a": 2}, resume=True)
    assert SweepStore.open(out, {"a": 1}, resume=True).finished() == {0}


def test_no_part_file_survives_a_failed_write(tmp_path, monkeypatch):
    s = SweepStore.open(tmp_path / "o.csv", {"a": 1}, resume=False)
    import xarray as xr

    def boom(self, *a, **k):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(xr.Dataset, "to_netcdf", boom)
    with pytest.raises(InputError, match="No space left"):
        s.write(_chunk([0, 1]))
    assert not list(s.folder.glob("*.part")) and s.finished() == set()


def test_records_round_trip_as_the_sweep_wrote_them(tmp_path):
    s = SweepStore.open(tmp_path / "o.nc", {"a": 1}, resume=False)
    recs = {0: ({"f_hz": 1.25, "ok": True, "curve": np.array([1.0, np.nan, 3.0])}, ""),
            1: (None, "InputError: too wide"), 2: ({"f_hz": 2.5, "ok": False, "curve": np.zeros(3)}, "")}
    s.keep(recs)
    back = s.done()
    assert back[1] == (None, "InputError: too wide")
    assert back[0][0]["f_hz"] == 1.25 and back[0][0]["ok"] is True and back[2][0]["ok"] is False
    np.testing.assert_array_equal(back[0][0]["curve"], [1.0, np.nan, 3.0])


def test_a_refused_claim_lets_go_of_the_store(tmp_path):
    """A claim that takes the lock and is then refused (a kept run without --resume, a different sweep)
    holds nothing after: the run that does resume it may claim it at once, in the same process."""
    out = tmp_path / "o.nc"
    first = SweepStore.claim(out, {"a": 1}, resume=False)
    assert first is not None and first.where == first.folder
    first.release()
    with pytest.raises(InputError, match="--resume to continue") as refused:
        SweepStore.claim(out, {"a": 1}, resume=False)
    with pytest.raises(InputError, match="different sweep") as other:
        SweepStore.claim(out, {"a": 2}, resume=True)
    again = SweepStore.claim(out, {"a": 1}, resume=True)  # the refused claims' tracebacks are still alive
    assert again is not None and refused and other
    again.release()
