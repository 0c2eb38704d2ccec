"""The general sweep: any numeric field of any robot kind, labelled N-D output, failures recorded."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

import softbot  # noqa: F401
from softbot import validity
from softbot.errors import InputError
from softbot.interfaces.cli import main as cli_main
from softbot.studies.kinds import registry as kinds
from softbot.units import parse_quantity

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "piezo_crawler.toml"

FAKE = """
kind = "fake"
name = "fake robot"
count = 3
[geometry]
width = "2 mm"
angle = "10 deg"
[other]
gain = 1.5
"""


def _fake_outputs(doc):
    w = parse_quantity(doc["geometry"]["width"], "length", "geometry.width")
    a = parse_quantity(doc["geometry"]["angle"], "angle", "geometry.angle")
    if w > 0.0045:
        raise InputError("geometry.width", "too wide for the fake robot")
    gain = parse_quantity(doc["other"]["gain"], "dimensionless", "other.gain")
    count = parse_quantity(doc["count"], "dimensionless", "count")
    return {"area_mm": w * 1e3 * gain * count, "angle_deg": np.degrees(a), "wide": w > 0.0025}


@pytest.fixture
def cli(monkeypatch):
    present = [c for c in cli_main.COMMANDS if importlib.util.find_spec(f"softbot.interfaces.cli.{c}")]
    monkeypatch.setattr(cli_main, "COMMANDS", present)
    # a kind of a program's own: a Kind with its outputs' units, in a new registry (KINDS is read-only)
    fake = kinds.Kind("fake", read=lambda doc: doc, answers=lambda doc, n: _fake_outputs(doc), outputs=(
        kinds.Output("area_mm", "mm", "the fake area", lambda a: a["area_mm"]),
        kinds.Output("angle_deg", "deg", "the fake angle", lambda a: a["angle_deg"]),
        kinds.Output("wide", "", "wider than 2.5 mm", lambda a: a["wide"])), envelope=validity.FRAME)
    monkeypatch.setattr(kinds, "KINDS", kinds.with_kind(fake))
    return cli_main.main


@pytest.fixture
def fake(tmp_path):
    p = tmp_path / "fake.toml"
    p.write_text(FAKE)
    return p


def test_two_axis_json_in_axis_order_with_a_failed_point(cli, capsys, fake):
    args = ["sweep", str(fake), "--over", "width=2:5:1mm", "--over", "angle=10,20deg", "--set", "gain=2"]
    args.append("--json")
    assert cli(args) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["axes"] == {"width": [2.0, 3.0, 4.0, 5.0], "angle": [10.0, 20.0]}
    assert out["units"] == {"width": "mm", "angle": "deg"}
    area = out["area_mm"]
    assert len(area) == 4 and all(len(r) == 2 for r in area)
    for i, w in enumerate([2, 3, 4]):
        assert area[i] == [pytest.approx(w * 2 * 3)] * 2
    assert out["angle_deg"][0] == [pytest.approx(10.0), pytest.approx(20.0)]
    assert out["wide"][0] == [False, False] and out["wide"][1] == [True, True]
    # 5 mm fails in the model: recorded with its reason, the rest finished
    assert area[3] == [None, None]
    assert out["failed"][3] == [True, True] and out["failed"][2] == [False, False]
    assert "too wide" in out["reason"][3][0]
    assert len(out["failures"]) == 2


def test_netcdf_is_labelled_and_reads_back(cli, capsys, fake, tmp_path):
    nc = tmp_path / "out.nc"
    png = tmp_path / "out.png"
    assert cli(["sweep", str(fake), "--over", "count=1,2,3", "--over", "width=2,3mm", "--out", str(nc),
                "--plot", str(png)]) == 0
    ds = xr.open_dataset(nc, engine="scipy")
    assert list(ds["area_mm"].dims) == ["count", "width"]
    assert ds["width"].attrs["units"] == "mm" and ds["width"].attrs["field"] == "geometry.width"
    assert np.allclose(ds["area_mm"].values, np.outer([1, 2, 3], [2, 3]) * 1.5)
    assert int(ds["failed"].sum()) == 0
    ds.close()
    assert png.stat().st_size > 1000


def test_csv_for_one_axis(cli, capsys, fake, tmp_path):
    csv = tmp_path / "out.csv"
    assert cli(["sweep", str(fake), "--over", "width=1,3,6mm", "--out", str(csv)]) == 0
    lines = csv.read_text().splitlines()
    assert lines[0].startswith("width [mm],area_mm [mm],")
    assert len(lines) == 4
    assert lines[3].split(",")[-2] == "true" and "too wide" in lines[3]
    # the table is headed as every command's answer is (print_result): a failed point is not converged
    out = capsys.readouterr().out
    assert out.startswith("method: each point evaluated") and "\nconverged: no (1 of 3 not)\n" in out, out
    assert "\nflags: " in out and f"wrote {csv}" in out


def test_a_point_whose_gait_is_not_converged_is_not_converged():
    """A sweep's converged, per point: evaluated, and its gait's numbers converged (the not_converged
    output, as grid_flags counts it): a sweep of such points does not head its table 'converged: yes'."""
    from softbot.studies.engines.sweep import Axis, SweepResult, grid_flags

    outputs = {"speed_mm_s": np.array([1.0, 2.0, np.nan, 4.0]), "not_converged": np.array([0.0, 1.0, np.nan, 0.0])}
    failed = np.array([False, False, True, False])
    r = SweepResult(axes=[Axis("v", "v", np.arange(4.0), "V", (0, 1, 2, 3))], outputs=outputs,
                    bool_outputs={"not_converged"}, failed=failed, reasons=np.array(["", "", "x", ""], dtype=object),
                    robot="r", flags=grid_flags(outputs, None))
    assert r.converged.tolist() == [True, False, False, True]
    assert [f.name for f in r.flags] == ["not_converged"]
    without = SweepResult(axes=r.axes, outputs={"speed_mm_s": outputs["speed_mm_s"]}, bool_outputs=set(),
                          failed=failed, reasons=r.reasons, robot="r")
    assert without.converged.tolist() == [True, True, False, True]


@pytest.mark.parametrize(
    "over,extra,needle",
    [
        (["width"], [], "--over"),
        (["nothing=1,2mm"], [], "nothing"),
        (["width=1,2deg"], [], "width"),
        (["gain=1,2mm"], [], "gain"),
        (["width=1,2"], [], "width"),
        (["count=1.5,2"], [], "count"),
        (["width=3:1:1mm"], [], "width"),
        (["width=1,2mm", "angle=1,2deg"], ["--out", "x.csv"], "--out"),
        (["width=1,2mm"], ["--out", "x.txt"], "--out"),
        (["width=1,2mm"], ["--set", "gain"], "--set"),
    ],
)
def test_bad_input_one_line_exit_2(cli, capsys, fake, over, extra, needle):
    args = ["sweep", str(fake)]
    for o in over:
        args += ["--over", o]
    assert cli(args + extra) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and needle in err and "Traceback" not in err


def test_crawler_sweep_records_unmeasured_spike_angle_and_finishes(cli, capsys, tmp_path):
    png = tmp_path / "spikes.png"
    assert cli(["sweep", str(EXAMPLE), "--over", "spike_angle=30,35,60deg", "--set", "voltage=40V",
                "--set", "cycles=12", "--set", "measure_cycles=4", "--json", "--plot", str(png)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["failed"] == [False, True, False]
    assert out["speed_mm_s"][1] is None and out["speed_mm_s"][0] > out["speed_mm_s"][2] > 0
    assert "no measured friction for 35 deg" in out["reason"][1]
    assert isinstance(out["jumping"][0], bool)
    assert png.exists()


def test_peak_over_drives_each_design_at_its_own_speed_peak(cli, capsys, monkeypatch):
    """--peak-over searches an inner axis per point (batched): the recorded speed is the largest
    over the inner values, and the inner value where it sits is recorded in the axis' unit.

    The inner curves are the ones the sweep itself computed (recorded from its batch): a gait at 40 V
    over 3 measured cycles is chaotic, so the same point walked alone (another batch shape, hence other
    round-off) takes another trajectory. Under unoptimised XLA code one design's speed moved 18.1 -> 9.9
    mm/s that way; the walks alone are asserted as physics only (forward, the same order of magnitude)."""
    from softbot.studies.kinds import walk_answers as sw_walk

    curves: list[list[float]] = []
    real = sw_walk.batched_points

    def recording(docs, path, si_values):
        res = real(docs, path, si_values)
        curves.extend([o["speed_mm_s"] for o in outs] for outs in res)
        return res

    monkeypatch.setattr(sw_walk, "batched_points", recording)
    common = ["--set", "voltage=40V", "--set", "cycles=8", "--set", "measure_cycles=3", "--json"]
    assert cli(["sweep", str(EXAMPLE), "--over", "leg_angle=45,60deg", "--peak-over", "frequency=200:300:50Hz",
                *common]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["failed"] == [False, False]
    assert len(curves) == 2
    used = set()
    for k in range(2):
        # each design's record is the peak of one of the computed curves (same process, same batch)
        match = [i for i, c in enumerate(curves) if max(c) == out["speed_mm_s"][k]]
        assert len(match) == 1, (out["speed_mm_s"][k], curves)
        used.add(match[0])
        assert out["peak_frequency"][k] == (200, 250, 300)[int(np.argmax(curves[match[0]]))]
    assert used == {0, 1}
    monkeypatch.setattr(sw_walk, "batched_points", real)
    # the six walks alone as one sweep over angle x frequency, no --peak-over: a plain sweep walks each point
    # on its own (the kind's evaluate, a single gait, as a one-point sweep did), so these are the same walks
    # as six one-point sweeps (--over leg_angle, --set frequency), bit for bit, in one command, not six (issue 17)
    assert cli(["sweep", str(EXAMPLE), "--over", "leg_angle=45,60deg", "--over", "frequency=200:300:50Hz",
                *common]) == 0
    grid = json.loads(capsys.readouterr().out)
    assert grid["axes"] == {"leg_angle": [45.0, 60.0], "frequency": [200.0, 250.0, 300.0]}
    for k in range(2):
        speeds = grid["speed_mm_s"][k]
        assert len(speeds) == 3
        assert min(speeds) > 0 and out["speed_mm_s"][k] > 0
        assert max(speeds) / 5 < out["speed_mm_s"][k] < 5 * max(speeds)


def test_sweep_works_on_the_bristle_robot_frame_kind(cli, capsys):
    bristle = EXAMPLE.parent / "bristle_robot.toml"
    if not bristle.is_file() or "frame" not in kinds.KINDS:
        pytest.skip("the bristle robot (kind 'frame') is not in this checkout")
    assert cli(["sweep", str(bristle), "--over", "payload=0,9g", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["axes"] == {"payload": [0.0, 9.0]} and out["failed"] == [False, False]
    numeric = [k for k, v in out.items() if isinstance(v, list) and v and isinstance(v[0], float)]
    assert numeric  # the frame kind's own outputs, whatever they are, come back per point


def test_an_unknown_output_is_refused_before_the_sweep_runs(monkeypatch, capsys, tmp_path):
    """A typo in --output used to be refused only once every point was computed (minutes for a walk)."""
    from softbot.interfaces.cli.main import main
    from softbot.interfaces.cli.sweep import output_name
    from softbot.robotfile.document import load_robot_file
    from softbot.studies.engines import sweep as sw

    def never(*args, **kwargs):
        raise AssertionError("the sweep ran before --output was checked")

    monkeypatch.setattr(sw, "run_sweep", never)
    chain = EXAMPLE.parent / "finger_chain.toml"
    out = tmp_path / "s.csv"
    assert main(["sweep", str(chain), "--over", "voltage=1,2kV", "--output", "tip_q_mm", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--output" in err[0] and "tip_x_mm" in err[0]
    assert not out.exists()
    doc = load_robot_file(chain)
    assert output_name(doc, "chain.tip_x") == "tip_x_mm"  # an alias, named as the result names it
    peak = sw.parse_axis(doc, "voltage=1,2kV")
    assert output_name(doc, "peak_voltage", peak) == "peak_voltage"  # what a peak search adds
    with pytest.raises(InputError, match="not recorded by a sweep point"):  # fit and design ask for it by name
        output_name(load_robot_file(EXAMPLE), "modal_mass")
