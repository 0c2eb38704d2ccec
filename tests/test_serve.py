"""``softbot serve``'s JSON API: each answer is the CLI's ``--json`` object for the same input, number for
number; bad input is the CLI's one line with HTTP 422; a walk is a job that reports progress, can be cancelled
and does not hold up a quick answer asked meanwhile."""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("starlette")
pytest.importorskip("httpx")

from starlette.testclient import TestClient  # noqa: E402

from softbot.interfaces.cli.main import main  # noqa: E402
from softbot.interfaces.serve import answers  # noqa: E402
from softbot.interfaces.serve.app import PAGES, STATIC, create_app, plotly_js  # noqa: E402

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


@pytest.fixture(scope="module")
def client():
    with TestClient(create_app([EXAMPLES], warm=False)) as c:
        yield c


def cli_json(capsys, argv: list[str]) -> dict:
    capsys.readouterr()
    assert main([*argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def close(a, b, rtol: float) -> bool:
    """``a`` equals ``b`` but for floats within ``rtol`` (nested lists and dicts; null only where null)."""
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(close(a[k], b[k], rtol) for k in a)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(close(x, y, rtol) for x, y in zip(a, b, strict=True))
    if isinstance(a, float) and isinstance(b, float):
        return abs(a - b) <= rtol * max(abs(a), abs(b))
    return a == b


def cli_error(capsys, argv: list[str]) -> str:
    capsys.readouterr()
    assert main(argv) == 2
    return capsys.readouterr().err.strip()


def test_chain_by_ids_is_the_cli_answer(client, capsys):
    fields = {"ids": "63,35,4", "phi": "0,90,0deg", "voltage": "0:2.8:0.4kV", "load": "3g"}
    r = client.post("/api/chain", json=fields)
    assert r.status_code == 200
    cli = cli_json(capsys, ["chain", "--ids", "63,35,4", "--phi", "0,90,0deg", "--voltage", "0:2.8:0.4kV",
                            "--load", "3g"])
    assert r.json()["answer"] == cli  # the same readers and analysis in one process: equal, not close
    assert len(cli["voltage_kV"]) == 8 and len(cli["theta_deg"][0]) == 3


def test_chain_of_custom_blocks_is_the_cli_answer_of_its_robot_file(client, capsys, tmp_path):
    """Blocks given by D, L and lambda1 (and one by ID) are the chain file the CLI reads."""
    blocks = [{"D": "0.31mm", "L": "10mm", "lambda1": "2"}, 35]
    r = client.post("/api/chain", json={"blocks": blocks, "phi": "0,90deg", "voltage": "1.5kV", "load": "0g"})
    assert r.status_code == 200, r.text
    f = tmp_path / "chain.toml"
    f.write_text('kind = "chain"\nname = "explorer chain"\n'
                 'blocks = [{ D = "0.31mm", L = "10mm", lambda1 = "2" }, 35]\n', encoding="utf-8")
    cli = cli_json(capsys, ["chain", str(f), "--phi", "0,90deg", "--voltage", "1.5kV", "--load", "0g"])
    assert r.json()["answer"] == cli


def test_block_is_the_cli_answer(client, capsys):
    r = client.post("/api/block", json={"D": "0.31mm", "L": "10mm", "lambda1": "2", "voltage": "0:2:0.5kV",
                                        "load": "2g", "set": ["t0=50um"]})
    assert r.status_code == 200, r.text
    cli = cli_json(capsys, ["block", "--D", "0.31mm", "--L", "10mm", "--lambda1", "2", "--voltage", "0:2:0.5kV",
                            "--load", "2g", "--set", "t0=50um"])
    assert r.json()["answer"] == cli


def test_flags_come_with_the_answer_past_breakdown_and_outside_validity(client):
    """Inside the calibrated range no flag; at 4 kV the film is past breakdown and the voltage past the
    calibration: both flagged, with value and limit (the page shows each beside its number)."""
    def names(voltage: str) -> dict:
        a = client.post("/api/chain", json={"ids": "63,35,4", "voltage": voltage}).json()["answer"]
        return {f["name"]: f for f in a["flags"]}

    assert names("1kV") == {}
    flags = names("4kV")
    assert {"above_breakdown", "voltage_above_calibrated"} <= set(flags)
    f = flags["voltage_above_calibrated"]
    assert f["value"] == pytest.approx(4e3, rel=1e-12) and f["value"] > f["limit"] and f["reason"]


def test_flags_come_with_the_unit_the_cli_shows_them_in(client, capsys):
    """The answer's flags stay SI (as --json has them); the view names each one's display unit and factor,
    those of the CLI's flag line (135 V/um against 80 V/um, not 135000000 against 80000000)."""
    from softbot.results import Flag
    from softbot.validity import short_line

    body = client.post("/api/chain", json={"ids": "63,35,4", "voltage": "3.5kV"}).json()
    flags = {f["name"]: f for f in body["answer"]["flags"]}
    units = body["view"]["flag_units"]
    assert units["above_breakdown"] == {"unit": "V/µm", "factor": 1e-6}  # the film's breakdown field
    assert units["voltage_above_calibrated"] == {"unit": "kV", "factor": 1e-3}  # the file's limit is "2.8 kV"
    for name, u in units.items():
        f = flags[name]
        line = short_line(Flag(name, f["value"], f["limit"], f["reason"])).replace("um", "µm")
        assert f"{f['value'] * u['factor']:.4g} {u['unit']}" in line
        assert f"{f['limit'] * u['factor']:.4g} {u['unit']}" in line
        # and the reason the page shows beside them reads in the same unit (its value and limit stay SI)
        reason = f["reason"].replace("um", "µm")
        assert f"= {f['value'] * u['factor']:.4g} {u['unit']}, must be" in reason
        assert f"{f['limit'] * u['factor']:.4g} {u['unit']}: " in reason
    assert flags["above_breakdown"]["limit"] == pytest.approx(80e6, rel=1e-12)  # SI in the answer
    # a flag no envelope file defines (a count) has no unit to be shown in
    assert answers.flag_units({"flags": [{"name": "peak_at_edge", "value": 3.0, "limit": 0.0, "reason": ""}]}) == {}


# A block whose film pulls it to 46 deg under a 0.5 N tip load: as the voltage relaxes the film's pull the
# bend falls, until the loaded block snaps through (a fold of the equilibrium path, U'' = 0). Thin film
# (20 um) of a high-permittivity elastomer (eps_r = 10): the paper's blocks stay stable to 6 kV under loads.
SNAP = {"blocks": [{"D": "0.31mm", "L": "20mm", "lambda1": "1.5"}], "phi": "0deg", "load": "0.5N",
        "set": ["t0=20um", "eps_r=10"]}


def test_a_loaded_block_that_snaps_through_is_reported_unstable(client):
    r = client.post("/api/chain", json={**SNAP, "voltage": "0:2:0.1kV"})
    assert r.status_code == 200, r.text
    a = r.json()["answer"]  # the CLI's answer for the same input: test_chain_of_custom_blocks_is_the_cli_answer
    v, lost = np.asarray(a["voltage_kV"]), a["instability_voltage_kV"]
    assert lost is not None and 0.5 < lost < 2.0
    # a fold located between two ramp points (the extended system), not a ramp point where a step failed
    assert np.min(np.abs(v - lost)) > 1e-3
    stable = np.asarray(a["stable"])
    assert stable[v < lost].all() and not stable[v > lost].any()
    assert all(t[0] is None for t, vk in zip(a["theta_deg"], v, strict=True) if vk > lost)  # no number past it
    # the bend falls toward the fold: the film's pull relaxed by the voltage
    theta = np.array([t[0] for t, vk in zip(a["theta_deg"], v, strict=True) if vk < lost])
    assert np.all(np.diff(theta) < 0)


@pytest.mark.parametrize(("fields", "argv"), [
    ({"ids": "63,x"}, ["chain", "--ids", "63,x"]),
    ({"ids": "63,35", "load": "-3kg"}, ["chain", "--ids", "63,35", "--load=-3kg"]),
    ({"ids": "63,35", "set": ["t0"]}, ["chain", "--ids", "63,35", "--set", "t0"]),
    ({"D": "0.31", "L": "10mm", "lambda1": "2"}, ["block", "--D", "0.31", "--L", "10mm", "--lambda1", "2"]),
])
def test_bad_input_is_the_cli_line_with_422(client, capsys, fields, argv):
    command = argv[0]
    r = client.post(f"/api/{command}", json=fields)
    assert r.status_code == 422
    body = r.json()
    assert body["error"] == cli_error(capsys, argv)
    assert body["field"] and body["error"].startswith(f"softbot {command}: error: {body['field']}: ")


def test_a_body_that_is_not_fields_is_refused(client):
    r = client.post("/api/chain", content=b"[1, 2]", headers={"Content-Type": "application/json"})
    assert r.status_code == 400 and "JSON object" in r.json()["error"]
    r = client.post("/api/frame/modes", json={"robot": "../../etc/passwd"})
    assert r.status_code == 422 and "served robot files" in r.json()["error"]


def test_frame_modes_and_response_are_the_cli_answers(client, capsys):
    robot = str(EXAMPLES / "bristle_robot.toml")
    r = client.post("/api/frame/modes", json={"robot": "bristle_robot", "n": "3", "set": ["payload=5g"]})
    assert r.status_code == 200, r.text
    assert r.json()["answer"] == cli_json(capsys, ["modes", robot, "--n", "3", "--set", "payload=5g"])
    view = r.json()["view"]
    assert len(view["shapes"]) == 3 and len(view["shapes"][0]) == len(view["xy_mm"])
    r = client.post("/api/frame/response", json={"robot": "bristle_robot", "freq": "10:30:5Hz"})
    assert r.status_code == 200, r.text
    assert r.json()["answer"] == cli_json(capsys, ["response", robot, "--freq", "10:30:5Hz"])


def _finish(client, job: dict, limit: float = 120.0) -> dict:
    t = time.monotonic()
    while job["state"] == "running" and time.monotonic() - t < limit:
        time.sleep(0.1)
        job = client.get(f"/api/jobs/{job['id']}").json()
    return job


def test_walk_job_is_the_cli_answer(client, capsys):
    fields = {"robot": "bristle_robot", "cycles": "4", "steps": "60"}
    r = client.post("/api/jobs/walk", json=fields)
    assert r.status_code == 202
    job = _finish(client, r.json())
    assert job["state"] == "done", job
    cli = cli_json(capsys, ["walk", str(EXAMPLES / "bristle_robot.toml"), "--cycles", "4", "--steps", "60"])
    assert job["result"]["answer"] == cli
    # the gait drawn: the frame's nodes over its last cycle, the travel true to scale: its speed is the walk's
    g = job["result"]["view"]["gait"]
    xy, contact = np.asarray(g["xy_mm"]), np.asarray(g["in_contact"], dtype=bool)
    assert 10 <= len(g["t_ms"]) <= answers.GAIT_FRAMES and xy.shape[2] == 2 and contact.shape[1] == len(g["feet"])
    period_ms = 1e3 / cli["frequency_hz"]
    assert 0.9 * period_ms <= g["t_ms"][-1] <= answers.GAIT_CYCLES * period_ms + 1e-9
    v = g["travel_mm"] / (g["t_ms"][-1] * 1e-3)
    assert v == pytest.approx(cli["speed_mm_s"], rel=0.25)
    # a foot on the ground is drawn on the ground line at any magnification (only its slip is horizontal)
    feet_y = xy[:, g["feet"], 1]
    assert np.all(np.abs(feet_y[contact] - g["ground_y_mm"]) < 1e-6)
    assert g["magnify"] > 1


def test_walk_curve_by_chunks_is_the_cli_curve(client, capsys, monkeypatch):
    """A speed curve computed chunk by chunk (to tell progress and stop between chunks) with the curve's one
    solver and cycle count gives the CLI's single batch."""
    monkeypatch.setattr(answers, "WALK_CHUNK", 1)
    seen: list[float] = []
    out = answers.walk(EXAMPLES / "bristle_robot.toml", {"freq": "20,25Hz", "cycles": "4", "steps": "60"},
                       progress=lambda f, t: seen.append(f))
    cli = cli_json(capsys, ["walk", str(EXAMPLES / "bristle_robot.toml"), "--freq", "20,25Hz", "--cycles", "4",
                            "--steps", "60"])
    # a batch of one frequency rounds differently from one of two (last digits); the gait's contact events can
    # carry such a difference along, so the two are held to 1e-6, not to the digit
    assert close(out["answer"], cli, 1e-6)
    assert seen == sorted(seen) and 0.5 in seen  # told after its first of two chunks


def test_walk_is_cancelled_between_chunks_and_a_quick_answer_does_not_wait(client, monkeypatch):
    import threading

    from softbot.analyses import gait

    monkeypatch.setattr(answers, "WALK_CHUNK", 1)
    # each chunk's walk waits for the gate: the job is still running when it is looked at, however fast a warm
    # walk is (with the compile cached, the 21 chunks once finished before the DELETE came)
    gate, walk_batch = threading.Event(), gait.walk_batch

    def held(*args, **kwargs):
        gate.wait(timeout=120)
        return walk_batch(*args, **kwargs)

    monkeypatch.setattr(gait, "walk_batch", held)
    try:
        r = client.post("/api/jobs/walk", json={"robot": "bristle_robot", "freq": "10:30:1Hz", "cycles": "4",
                                                 "steps": "60"})
        job = r.json()
        # another tab asks a quick answer meanwhile: it is answered while the walk still runs
        assert client.post("/api/chain", json={"ids": "63,35,4", "voltage": "1kV"}).status_code == 200
        assert client.get(f"/api/jobs/{job['id']}").json()["state"] == "running"
        assert client.delete(f"/api/jobs/{job['id']}").status_code == 200
    finally:
        gate.set()
    job = _finish(client, job)
    assert job["state"] == "cancelled" and job["progress"] < 1.0


def test_speed_map_job_over_frequency_and_amplitude(client):
    """The map is a job that tells its progress; each amplitude's row is the batch a sweep's --peak-over
    evaluates. Physics: a stronger drive walks faster at each frequency, and faster near the 23 Hz resonance
    than at 15 Hz (a short walk: 6 cycles of 60 steps, 2 measured)."""
    fields = {"robot": "bristle_robot", "freq": "15,23Hz", "amplitude": "0.15,0.25N",
              "set": ["walk.cycles=6", "walk.measure_cycles=2", "walk.steps_per_cycle=60"]}
    job = _finish(client, client.post("/api/jobs/speed-map", json=fields).json())
    assert job["state"] == "done", job
    a = job["result"]["answer"]
    v = np.asarray(a["speed_mm_s"], dtype=float)
    assert v.shape == (2, 2) and a["freq_hz"] == [15.0, 23.0] and a["amplitude"] == [0.15, 0.25]
    assert a["amplitude_unit"] == "N" and np.all(np.isfinite(v))
    assert np.all(v[1] > v[0])  # amplitude
    assert np.all(v[:, 1] > v[:, 0])  # resonance
    bad = client.post("/api/jobs/speed-map", json={**fields, "freq": "1:500:1Hz"}).json()
    bad = _finish(client, bad)
    assert bad["state"] == "failed" and "at most 400" in bad["error"]["error"]


def test_design_chain_job_is_the_cli_answer(client, capsys):
    """softbot design chain as a job: the answer is the command's --json for the same input; its best design's
    verified tip is nearer the target than its worst's; a bad field is the command's one line."""
    argv = ["design", "chain", "--target", "12,0,38mm @ 2kV", "--blocks", "1", "--from", "30-40", "--top", "3"]
    fields = {"target": "12,0,38mm @ 2kV", "blocks": "1", "from": "30-40", "top": "3"}
    job = _finish(client, client.post("/api/jobs/design-chain", json=fields).json())
    assert job["state"] == "done", job
    a = job["result"]["answer"]
    cli = cli_json(capsys, argv)
    for d in (a, cli):  # the search's wall time is not a result
        d.pop("seconds", None)
    assert a == cli
    errors = [d["error_mm"] for d in a["designs"]]
    assert len(errors) == 3 and errors == sorted(errors)
    bad = _finish(client, client.post("/api/jobs/design-chain", json={**fields, "blocks": "9"}).json())
    assert bad["state"] == "failed"
    assert bad["error"]["error"] == cli_error(capsys, [*argv[:4], "--blocks", "9"])


def _workers() -> set[int]:
    """This process's live design workers (worker.py's processes), by pid: read from /proc."""
    import os

    found = set()
    for d in Path("/proc").glob("[0-9]*"):
        try:
            ppid = int((d / "stat").read_text().rsplit(")", 1)[1].split()[1])
            cmd = (d / "cmdline").read_bytes()
        except (OSError, IndexError, ValueError):
            continue
        if ppid == os.getpid() and b"softbot.interfaces.serve.worker" in cmd:
            found.add(int(d.name))
    return found


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="the worker processes are looked for in /proc")
def test_design_chain_job_is_cancelled_and_its_search_stops(client):
    """A design search never asks whether to stop: the job's worker process is ended by the cancel, and the
    job says cancelled at once, not when the search would have ended (4 blocks of all 84 at free voltage: a
    beam search of minutes)."""
    fields = {"target": "12,0,38mm", "blocks": "4", "from": "", "top": "3"}
    job = client.post("/api/jobs/design-chain", json=fields).json()
    t = time.monotonic()
    while "searching" not in job["text"] and job["state"] == "running" and time.monotonic() - t < 120:
        time.sleep(0.1)
        job = client.get(f"/api/jobs/{job['id']}").json()
    assert job["state"] == "running" and "searching" in job["text"], job  # the search under way
    time.sleep(3)  # deep in the search (JAX's import, its compilation, the solve of every chain: none can stop)
    assert client.get(f"/api/jobs/{job['id']}").json()["state"] == "running" and len(_workers()) == 1
    asked = time.monotonic()
    assert client.delete(f"/api/jobs/{job['id']}").status_code == 200
    job = _finish(client, job, limit=30)
    assert job["state"] == "cancelled" and job["text"] == "cancelled" and "result" not in job
    assert time.monotonic() - asked < 30 and _workers() == set()  # the search stopped, not left running
    # a cancel of a finished job changes nothing
    assert client.delete(f"/api/jobs/{job['id']}").json()["state"] == "cancelled"


# the smallest gripper design that still screens, verifies and reports: one finger (36,36), one forward solve
GRIPPER_ARGV = ["design", "gripper", "--from", "36", "--voltage", "0:2.8:0.2kV", "--top", "1", "--verify", "1"]
GRIPPER_FIELDS = {"from": "36", "voltage": "0:2.8:0.2kV", "top": "1", "verify": "1", "object_mass": "",
                  "friction": " "}  # empty fields: the command's defaults (8 g, mu = 0.5)


def test_design_gripper_job_is_the_cli_answer(client, capsys):
    """softbot design gripper as a job: the answer is the command's --json for the same input (the search's
    wall time apart); the design it reports holds the object with the asked margin, against the required force
    W / (N_f mu) of the closed form; a bad field is the command's one line, naming the field."""
    job = _finish(client, client.post("/api/jobs/design-gripper", json=GRIPPER_FIELDS).json(), limit=600)
    assert job["state"] == "done", job
    a = job["result"]["answer"]
    cli = cli_json(capsys, GRIPPER_ARGV)
    for d in (a, cli):
        d.pop("seconds", None)
    assert a == cli
    (d,) = a["designs"]
    assert d["ids"] == [36, 36] and d["fingers"] == 2 and a["screened"] == 1 and a["verified"] == 1
    assert d["required_force_N"] == pytest.approx(8e-3 * 9.80665 / (2 * 0.5), rel=1e-12)
    assert d["grasp_force_N"] >= 1.1 * d["required_force_N"] and d["margin"] >= 0.1
    assert d["touch_voltage_kV"] is not None and d["touch_voltage_kV"] <= d["voltage_kV"]
    bad = _finish(client, client.post("/api/jobs/design-gripper", json={**GRIPPER_FIELDS, "safety": "0.9"}).json())
    assert bad["state"] == "failed" and bad["error"]["field"] == "--safety"
    assert bad["error"]["error"] == cli_error(capsys, [*GRIPPER_ARGV, "--safety", "0.9"])


def test_walk_bad_input_is_the_cli_line(client, capsys):
    job = _finish(client, client.post("/api/jobs/walk", json={"robot": "bristle_robot", "cycles": "1"}).json())
    assert job["state"] == "failed"
    assert job["error"]["error"] == cli_error(
        capsys, ["walk", str(EXAMPLES / "bristle_robot.toml"), "--cycles", "1"])


def test_pages_and_plotly_are_served_locally(client):
    assert plotly_js().is_file()
    r = client.get("/vendor/plotly.min.js")
    assert r.status_code == 200 and len(r.content) > 1_000_000
    assert set(PAGES) == {"chain", "frame", "walk", "grasp", "sweep", "design", "design-gripper"}
    for page in PAGES:
        r = client.get(f"/{page}")
        assert r.status_code == 200
        # nothing from outside the machine: every script and style sheet is the server's own
        assert "http://" not in r.text and "https://" not in r.text
        # one nav bar for all, softbot.js's: no page writes its own
        assert "<nav" not in r.text and r.text.count("softbot.nav();") == 1
        # one head for all, the shell's: a page's file is its own body only, served inside the shell
        own = (STATIC / f"{page}.html").read_text(encoding="utf-8")
        assert r.text.count("<head>") == 1 and r.text.count("<body>") == 1 and own.strip() in r.text
        assert "<head" not in own and "<body" not in own and "softbot.nav" not in own
    js = client.get("/static/softbot.js").text
    assert all(f'["/{page}", ' in js for page in PAGES)  # the nav names every page served
    robots = {x["name"]: x for x in client.get("/api/robots").json()["robots"]}
    assert robots["bristle_robot"]["kind"] == "frame" and robots["piezo_crawler"]["walks"]


def test_the_demo_report_says_how_to_start_the_explorer():
    from softbot.interfaces.report.demo import _render

    page = _render([])
    assert "softbot serve" in page and "http://127.0.0.1:8765" in page


# written by `softbot sweep examples/finger_chain.toml --over voltage=0:2:1kV --over tip.load=0,3g --out FILE.nc`
SWEEP_NC = Path(__file__).with_name("sweep_finger_chain.nc")


def test_a_sweep_file_is_read_with_its_axes_and_outputs(client):
    import xarray as xr

    r = client.post("/api/sweep/open?name=sweep.nc", content=SWEEP_NC.read_bytes())
    assert r.status_code == 200, r.text
    a = r.json()["answer"]
    with xr.open_dataset(SWEEP_NC, engine="scipy") as ds:
        assert list(a["axes"]) == list(ds.dims)
        assert a["axes"]["voltage"]["values"] == ds["voltage"].values.tolist()
        assert a["outputs"]["total_theta_deg"]["values"] == ds["total_theta_deg"].values.tolist()
        assert a["outputs"]["total_theta_deg"]["dims"] == list(ds["total_theta_deg"].dims)
    assert "reason" not in a["outputs"]  # text is not plotted
    r = client.post("/api/sweep/open?name=notes.nc", content=b"not a netcdf")
    assert r.status_code == 422 and r.json()["error"].startswith("softbot sweep: error: notes.nc: not a NetCDF")


# written by `softbot sweep examples/finger_chain.toml --over voltage=0:2:1kV --over tip.load=0,3g --out FILE.zarr`
SWEEP_ZARR = Path(__file__).with_name("sweep_finger_chain.zarr")


def test_a_served_zarr_store_and_netcdf_are_read_as_the_upload_is(tmp_path):
    """softbot serve FOLDER names the folder's .nc and .zarr results; the page opens one by its name (never
    a path), a finished Zarr store read as xarray reads it; a store whose sweep has not finished is refused."""
    import shutil

    import xarray as xr

    shutil.copytree(SWEEP_ZARR, tmp_path / "chain.zarr")
    shutil.copy(SWEEP_NC, tmp_path / "chain.nc")
    (tmp_path / "running.zarr" / "points").mkdir(parents=True)
    with TestClient(create_app([tmp_path], warm=False)) as c:
        assert c.get("/api/results").json()["results"] == ["chain.nc", "chain.zarr", "running.zarr"]
        r = c.post("/api/sweep/open?result=chain.zarr")
        assert r.status_code == 200, r.text
        a = r.json()["answer"]
        with xr.open_zarr(SWEEP_ZARR) as ds:
            assert list(a["axes"]) == list(ds.dims)
            assert a["axes"]["voltage"]["values"] == ds["voltage"].values.tolist()
            assert a["axes"]["voltage"]["units"] == ds["voltage"].attrs["units"]
            assert a["outputs"]["tip_z_mm"]["values"] == ds["tip_z_mm"].values.tolist()
        # the same sweep as the NetCDF the same command writes: the same grid, the same numbers to round-off
        nc = c.post("/api/sweep/open?result=chain.nc").json()["answer"]
        assert nc["axes"] == a["axes"] and nc["outputs"].keys() == a["outputs"].keys()
        for k, out in nc["outputs"].items():
            assert np.allclose(np.asarray(out["values"], dtype=float), np.asarray(a["outputs"][k]["values"],
                               dtype=float), rtol=1e-9, atol=0, equal_nan=True), k
        r = c.post("/api/sweep/open?result=running.zarr")
        assert r.status_code == 422 and "has not finished" in r.json()["error"]
        r = c.post("/api/sweep/open?result=../chain.zarr")
        assert r.status_code == 422 and "served results" in r.json()["error"]


def test_softbot_serve_prints_its_loopback_address_and_answers(capsys):
    import subprocess
    import sys
    import urllib.request

    script = Path(sys.executable).with_name("softbot")
    cmd = [str(script)] if script.is_file() else [sys.executable, "-m", "softbot.interfaces.cli.main"]
    proc = subprocess.Popen([*cmd, "serve", "--port", "0", str(EXAMPLES)], stdout=subprocess.PIPE,
                            stderr=subprocess.DEVNULL, stdin=subprocess.DEVNULL, text=True)
    try:
        assert proc.stdout is not None
        url = proc.stdout.readline().strip()
        assert url.startswith("http://127.0.0.1:")
        with urllib.request.urlopen(f"{url}/api/robots", timeout=60) as r:
            assert any(x["name"] == "bristle_robot" for x in json.loads(r.read())["robots"])
    finally:
        proc.terminate()
        proc.wait(20)
    line = cli_error(capsys, ["serve", "--port", "70000"])
    assert line == "softbot serve: error: --port: must be from 0 to 65535, got 70000"
    assert cli_error(capsys, ["serve", "no/such/dir"]).startswith("softbot serve: error: ROBOT: no such robot file")


@pytest.mark.parametrize(("raised", "shown"), [
    (answers.Failed("ValueError: no design within 0.1 mm"),
     "softbot design-chain: ValueError: no design within 0.1 mm"),
    (KeyError("x"), "softbot design-chain: KeyError: 'x'"),
])
def test_a_failed_job_says_its_failure_once(raised, shown):
    """A design worker's failure comes back in words already (``TypeName: message``): the page shows it as
    it is, not as 'RuntimeError: ValueError: ...'; another exception is named once."""
    from softbot.interfaces.serve.jobs import Jobs

    def work(tell, cancelled):
        raise raised

    job = Jobs().start("design-chain", work, lambda c, e: {})
    for _ in range(200):
        if job.state != "running":
            break
        time.sleep(0.01)
    assert job.state == "failed" and job.error == {"error": shown, "field": None}
