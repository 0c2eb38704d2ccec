"""Sweeps of the bristle robot as axis specifications of the one sweep: payload (Fig. 18) and speed
(Fig. 16), labelled files, and the robot kind's sweep_outputs."""

from __future__ import annotations

import types

import numpy as np
import pytest
import xarray as xr

import softbot  # noqa: F401
from softbot.interfaces import writers
from softbot.results import Result
from softbot.studies.engines import frame_outputs
from softbot.studies.papers.reproduce.bristle_robot import load_doc


def test_payload_sweep_matches_rebuilt_models(tmp_path, bristle_computed) -> None:
    doc = load_doc()
    pay = np.array([0.0, 9e-3, 20e-3])
    res = frame_outputs.payload_sweep(doc, pay)
    assert isinstance(res, Result) and res.converged.all()
    # the linear-in-payload mass update equals rebuilding the robot with --set payload=...
    assert res.outputs["f1_hz"][1] == pytest.approx(bristle_computed("9 g")["modes"].frequencies_hz[0], rel=1e-9)
    assert res.outputs["f_rayleigh_hz"][1] == pytest.approx(bristle_computed("9 g")["rayleigh"].frequency_hz, rel=1e-9)
    f = res.outputs["f1_hz"]
    assert np.all(np.diff(f) < 0) and np.all(np.diff(res.outputs["f_rayleigh_hz"]) < 0)
    csv, png = writers.write_payload_sweep(res, tmp_path, measured={0.0: 23.0})
    assert csv.read_text().splitlines()[0] == "payload_g,f_fem_hz,f_rayleigh_hz"
    assert png.stat().st_size > 5000


def test_payload_sweep_through_the_one_sweep_equals_the_rebuilt_path() -> None:
    doc = load_doc()
    pay = np.array([0.0, 9e-3, 20e-3])
    fast = frame_outputs.payload_sweep(doc, pay)  # the batched path (linear mass update)
    # the plain path (each point rebuilt from the robot file with the payload set) agrees
    from softbot.studies.engines.sweep import parse_axis, run_sweep

    rebuilt = types.SimpleNamespace(method="rebuilt at each point", point=frame_outputs.Modes(2).point)
    plain = run_sweep(doc, [parse_axis(doc, "payload=0,9,20g")], outputs=rebuilt)
    np.testing.assert_allclose(plain.outputs["f1_hz"], fast.outputs["f1_hz"], rtol=1e-9)
    np.testing.assert_allclose(plain.outputs["f_rayleigh_hz"], fast.outputs["f_rayleigh_hz"], rtol=1e-9)
    # the antisymmetric mode 2 does not move the crown: the payload leaves it alone
    np.testing.assert_allclose(fast.outputs["f2_hz"], fast.outputs["f2_hz"][0], rtol=1e-9)


def test_speed_sweep_file_round_trip(tmp_path, bristle_computed) -> None:
    doc = load_doc()
    freq = np.arange(5.0, 30.01, 2.5)
    res = frame_outputs.speed_sweep(doc, [0.0, 9e-3], freq)
    ds = res.to_dataset()
    np.testing.assert_allclose(ds["speed_m_s"].values, ds["displacement_m"].values * freq, rtol=1e-14)
    nc, png = writers.write_speed_sweep(res, tmp_path, measured=(23.0, 0.047))
    back = xr.open_dataset(nc, engine="scipy")
    np.testing.assert_allclose(back["speed_m_s"].values, ds["speed_m_s"].values)
    assert list(back["waveform"].values) == ["sine", "square"]
    back.close()
    # the drive is set by the static stroke, so it does not depend on the payload
    assert ds["drive_force_n"].values[0] == pytest.approx(ds["drive_force_n"].values[1])
    # the sweep's m = 0 sine row is the response path's (the reproduction's) at the same frequencies
    from softbot.analyses.frame_response import response as frame_response
    from softbot.robotfile.frame_robot import load as load_frame

    loc = frame_response(load_frame(doc), freq)
    np.testing.assert_allclose(ds["speed_m_s"].values[0, 0], loc.speed_m_s, rtol=1e-9)
    np.testing.assert_allclose(ds["drive_force_n"].values, loc.force_n, rtol=1e-9)
    # the peak lies at or just above each payload's f1 (v = dx f), on this 2.5 Hz grid
    f1 = [bristle_computed(m)["modes"].frequencies_hz[0] for m in ("0 g", "9 g")]
    for k in range(2):
        assert np.all(np.abs(ds["peak_freq_hz"].values[k] - f1[k]) <= 2.5)


def test_robot_kind_sweep_outputs(bristle_computed) -> None:
    from softbot.studies.kinds.registry import kind_of

    doc = load_doc()
    out = kind_of(doc).evaluate(doc)
    assert out["mode1_symmetric"] is True
    assert out["f1_hz"] == pytest.approx(bristle_computed()["modes"].frequencies_hz[0])
    assert out["f_rayleigh_hz"] == pytest.approx(bristle_computed()["rayleigh_normal"].frequency_hz, rel=1e-9)
    assert out["f_rayleigh_hz"] > out["f1_hz"]  # the normal-component quotient bounds the FEM
    assert {"peak_freq_hz", "peak_speed_m_s", "peak_at_edge", "drive_force_n", "f2_hz"} <= set(out)
