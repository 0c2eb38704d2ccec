"""``design ROBOT.toml`` finds the known optimum of a robot file whose landscape a dense sweep checks
(issue 11, item 3).

The robot (tests/clamped_mass_beam.toml) is a clamped-clamped beam with a 2 g mass at x = mass_x: by
symmetry its f1 is smallest with the mass at mid-span (50 mm), and a thinner beam is softer, so over a
choice of thicknesses the thinnest wins. Each evaluation is a small modal analysis (~50 ms)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from softbot.robotfile.document import load_robot_file
from softbot.studies.engines import design_robot as dr
from softbot.studies.engines.sweep import parse_axis, run_sweep

ROBOT = Path(__file__).with_name("clamped_mass_beam.toml")


@pytest.fixture(scope="module")
def doc() -> dict:
    return load_robot_file(ROBOT)


def test_design_matches_the_dense_sweeps_best(doc: dict) -> None:
    dense = run_sweep(doc, [parse_axis(doc, "mass_x=20:80:1mm"), parse_axis(doc, "thickness=0.8,1,1.2mm")])
    f1 = dense.outputs["f1_hz"]
    i, j = np.unravel_index(int(np.argmin(f1)), f1.shape)
    assert dense.axes[0].values[i] == pytest.approx(50.0) and j == 0, "the landscape's minimum is the symmetric one"
    # f1 is symmetric about mid-span: the dense sweep checks the landscape the design searches
    np.testing.assert_allclose(f1, f1[::-1], rtol=1e-9)

    # 6 grid values (20, 32, ..., 80 mm) miss 50 mm: the refinement has to find it
    res = dr.design(doc, "f1_hz", [dr.parse_free(doc, "mass_x=20:80mm")],
                    [dr.parse_choice(doc, "thickness=0.8,1,1.2mm")], maximize=False, samples=6, starts=2)
    assert res.chosen == {"thickness": 0}
    assert res.optimum["mass_x"] == pytest.approx(0.050, abs=2e-5)  # 0.02 mm: well inside the dense 1 mm step
    assert res.value <= float(f1[i, j]) * (1 + 1e-9), "the refined optimum is at least as good as the dense best"
    assert res.value == pytest.approx(float(f1[i, j]), rel=1e-6)
    assert res.converged and res.flags == ()
    assert res.outputs["f1_hz"] == res.value  # verified by a fresh point evaluation at the optimum
    j_ = res.to_json()
    assert j_["method"] and j_["converged"] is True and j_["flags"] == []
    assert j_["optimum"]["mass_x"] == {"value": pytest.approx(50.0, abs=0.02), "unit": "mm"}
    ds = res.to_dataset()
    assert ds["f1_hz"].shape == (6, 3) and ds.attrs["softbot"] == "design" and ds.attrs["converged"] == 1


def test_the_refinements_run_on_the_executor_and_answer_as_in_process(doc: dict) -> None:
    from softbot.studies.engines.sweep import InProcess

    class Backwards(InProcess):  # an executor whose tasks finish last-given first, recording what it ran
        ran: list[str] = []

        def map_chunks(self, fn, args, parts):  # type: ignore[no-untyped-def]
            self.ran.append(fn.__name__)
            return reversed(list(super().map_chunks(fn, args, parts)))

    free, choose = [dr.parse_free(doc, "mass_x=20:80mm")], [dr.parse_choice(doc, "thickness=0.8,1mm")]
    a = dr.design(doc, "f1_hz", free, choose, maximize=False, samples=5, starts=3, max_evals=15)
    ex = Backwards()
    b = dr.design(doc, "f1_hz", free, choose, maximize=False, samples=5, starts=3, max_evals=15, executor=ex)
    assert ex.ran == ["refine_start"], "the three starts are one batch of the executor's tasks"
    assert len(b.refinements) == 3 and b.refinements == a.refinements, "in start order, whatever finished first"
    assert (b.optimum, b.value, b.evaluations) == (a.optimum, a.value, a.evaluations)
    assert a.refinements[0].start != a.refinements[1].start


def test_an_optimum_on_the_range_edge_is_flagged(doc: dict) -> None:
    for maximize, edge in ((False, 0.8e-3), (True, 1.2e-3)):
        res = dr.design(doc, "f1_hz", [dr.parse_free(doc, "thickness=0.8:1.2mm")], [], maximize=maximize,
                        samples=3, starts=1)
        assert res.optimum["thickness"] == pytest.approx(edge, rel=1e-6)
        assert [f.name for f in res.flags] == ["optimum_at_bound"]


def test_free_and_choice_parsing_refuses_bad_input(doc: dict) -> None:
    assert dr.split_items("mass_x=20:80mm,thickness=0.8:1.2mm") == ["mass_x=20:80mm", "thickness=0.8:1.2mm"]
    assert dr.split_items("thickness=0.8,1,1.2mm") == ["thickness=0.8,1,1.2mm"]
    for bad, field in (("mass_x=20mm", "--free"), ("mass_x=80:20mm", "--free mass_x"),
                       ("mass_x=20:80Hz", "--free mass_x"), ("nope=1:2mm", "--free nope")):
        with pytest.raises(dr.InputError) as exc:
            dr.parse_free(doc, bad)
        assert exc.value.field == field, bad


def test_cli_design_json_plot_and_one_line_errors(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from softbot.interfaces.cli.main import main

    png = tmp_path / "landscape.png"
    assert main(["design", str(ROBOT), "--minimize", "f1_hz", "--free", "mass_x=30:70mm,thickness=0.8:1mm",
                 "--samples", "3", "--starts", "1", "--max-evals", "30", "--device", "cpu", "--json",
                 "--plot", str(png)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["objective"] == "f1_hz" and out["sense"] == "minimize" and out["unit"] == "Hz"
    assert out["optimum"]["thickness"]["value"] == pytest.approx(0.8)
    assert "optimum_at_bound" in [f["name"] for f in out["flags"]]
    assert np.array(out["landscape"]["f1_hz"]).shape == (3, 3)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"

    for argv, word in ((["--maximize", "speed_nope", "--free", "mass_x=30:70mm"], "speed_nope"),
                       (["--maximize", "f1_hz"], "--free"),
                       (["--free", "mass_x=30:70mm"], "--maximize"),
                       (["--maximize", "f1_hz", "--choose", "thickness=1,2Hz"], "--choose thickness")):
        assert main(["design", str(ROBOT), "--samples", "2", "--starts", "1", *argv]) == 2
        err = [ln for ln in capsys.readouterr().err.splitlines() if "error" in ln]
        assert len(err) == 1 and word in err[0], err


@pytest.mark.parametrize("suffix", [".nc", ".zarr"])
def test_cli_design_writes_its_landscape_and_resumes_it(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                         monkeypatch: pytest.MonkeyPatch, suffix: str) -> None:
    """``--out`` writes the exploration's landscape (the sweep of the same grid, to the bit); an
    interrupted exploration resumes computing only the points it had not kept; a refusal leaves no store."""
    import xarray as xr

    from softbot.interfaces.cli.main import main
    from softbot.studies.engines import sweep as sw

    args = ["design", str(ROBOT), "--minimize", "f1_hz", "--free", "mass_x=30:70mm", "--choose",
            "thickness=0.8,1mm", "--samples", "4", "--starts", "1", "--max-evals", "20", "--chunk", "3", "--json"]
    ref = tmp_path / f"ref{suffix}"
    assert main([*args, "--out", str(ref)]) == 0
    first = json.loads(capsys.readouterr().out)
    sweep = tmp_path / "sweep.nc"
    assert main(["sweep", str(ROBOT), "--over", "mass_x=30,43.3333333333333333,56.6666666666666667,70mm",
                 "--over", "thickness=0.8,1mm", "--out", str(sweep), "--json"]) == 0
    capsys.readouterr()
    land = xr.open_zarr(ref).load() if suffix == ".zarr" else xr.load_dataset(ref)
    np.testing.assert_allclose(land["f1_hz"].values, xr.load_dataset(sweep)["f1_hz"].values, rtol=1e-12)
    assert np.array(first["landscape"]["f1_hz"]).shape == land["f1_hz"].shape == (4, 2)

    out = tmp_path / f"cut{suffix}"
    real, calls = sw.evaluate_chunk, []

    def stop_after_two(*a, **k):  # Ctrl-C as the third chunk starts: two chunks (6 points) kept
        if len(calls) == 2:
            raise KeyboardInterrupt
        calls.append(1)
        return real(*a, **k)

    monkeypatch.setattr(sw, "evaluate_chunk", stop_after_two)
    assert main([*args, "--out", str(out)]) == 130
    assert "interrupted: 6 points kept" in capsys.readouterr().err
    monkeypatch.setattr(sw, "evaluate_chunk", real)
    computed: list[int] = []
    monkeypatch.setattr(sw, "evaluate_chunk", lambda *a, **k: computed.extend(a[3]) or real(*a, **k))
    assert main([*args, "--out", str(out), "--resume"]) == 0
    again = json.loads(capsys.readouterr().out)
    assert computed == [6, 7]  # only the two points no chunk held
    assert again["optimum"] == first["optimum"] and again["value"] == first["value"]
    land2 = xr.open_zarr(out).load() if suffix == ".zarr" else xr.load_dataset(out)
    np.testing.assert_array_equal(land2["f1_hz"].values, land["f1_hz"].values)

    bad = tmp_path / f"bad{suffix}"
    assert main([*args[:3], "speed_nope", *args[4:], "--out", str(bad)]) == 2
    capsys.readouterr()
    assert not bad.exists() and not Path(str(bad) + ".parts").exists()
