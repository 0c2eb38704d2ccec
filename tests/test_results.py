"""Every result class of the analyses is one ``softbot.results.Result``: ``method``, ``converged`` and
``flags``; ``to_json()`` is valid JSON (no NaN) with those three members; ``to_dataset()`` carries
units on every variable and coordinate and the three members in its attrs."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import softbot  # noqa: F401  (x64)
from softbot.analyses import gait, harmonic
from softbot.analyses.modes import modes, static_deflection_rayleigh
from softbot.models.frame import FrameBuilder, Section
from softbot.models.rayleigh_arch import rayleigh
from softbot.results import Flag, Result
from softbot.robotfile.document import load_robot_file, with_values
from softbot.robotfile.frame_robot import load as load_frame
from softbot.studies.kinds.walk_answers import load as load_walker

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _cantilever():
    fb = FrameBuilder()
    fb.node("A", 0.0, 0.0)
    fb.node("B", 0.1, 0.0)
    fb.beam("A", "B", Section.rectangle(0.01, 0.001, 2e9, 0.35, 1200.0), elements=8)
    fb.support("A", "x", "y", "rotation")
    return fb.build()


@pytest.fixture(scope="module")
def frame_results() -> dict[str, Result]:
    model = _cantilever()
    tip_y = np.zeros(model.n_dof)
    tip_y[model.dof("B", "y")] = 1.0
    freq = np.linspace(1.0, 200.0, 40)
    return {
        "Modes": modes(model, n=3),
        "Static": harmonic.static(model, tip_y),
        "FrequencyResponse": harmonic.frequency_response(model, freq, tip_y, n_modes=4),
        "Locomotion": harmonic.locomotion(model, freq, tip_y, model.dof("B", "y"), 1e-3, n_modes=4),
        "RayleighEstimate": static_deflection_rayleigh(model),
    }


@pytest.fixture(scope="module")
def rayleigh_result() -> Result:
    return rayleigh(load_frame(load_robot_file(EXAMPLES / "bristle_robot.toml")).rayleigh_model())


@pytest.fixture(scope="module")
def gaits() -> list[Result]:
    doc = with_values(load_robot_file(EXAMPLES / "piezo_crawler.toml"), {"leg_length": "60 mm", "leg_angle": "30 deg"})
    robot = load_walker(doc)
    p = gait.prepare(robot)
    walked = gait.walk_batch(p, np.array([240.0, 300.0]), np.full(2, 300.0), cycles=6, measure_cycles=2)
    return [walked[0], gait.SpeedCurve(tuple(walked))]


def _check(r: object) -> None:
    assert isinstance(r, Result)
    assert all(isinstance(f, Flag) for f in r.flags)
    d = r.to_json()
    text = json.dumps(d, allow_nan=False)
    back = json.loads(text)
    assert {"method", "converged", "flags"} <= set(back)
    assert back["method"] == r.method
    assert [f["name"] for f in back["flags"]] == [f.name for f in r.flags]
    ds = r.to_dataset()
    assert {"method", "converged", "flags"} <= set(ds.attrs)
    json.loads(ds.attrs["flags"])
    for name, var in {**ds.data_vars, **ds.coords}.items():
        assert "units" in var.attrs, f"{type(r).__name__}.to_dataset(): {name} has no units"
    ds.to_netcdf(engine="scipy")  # the attrs are NetCDF-safe


@pytest.mark.parametrize("kind", ["Modes", "Static", "FrequencyResponse", "Locomotion", "RayleighEstimate"])
def test_frame_analyses_answer_with_one_result(frame_results, kind: str) -> None:
    r = frame_results[kind]
    assert type(r).__name__ == kind
    _check(r)


def test_locomotion_flags_a_peak_at_the_edge_of_the_range(frame_results) -> None:
    loc = frame_results["Locomotion"]
    assert [f.name for f in loc.flags] == (["peak_at_edge"] if loc.peak_at_edge else [])


def test_rayleigh_result_is_a_result_with_its_bound_check(rayleigh_result) -> None:
    _check(rayleigh_result)
    d = rayleigh_result.to_json()
    assert d["above_castigliano"] == rayleigh_result.above_castigliano
    assert ("below_castigliano" in [f.name for f in rayleigh_result.flags]) == (not rayleigh_result.above_castigliano)


def test_gaits_and_speed_curves_are_results(gaits) -> None:
    g, curve = gaits
    _check(g)
    _check(curve)
    # 300 V on the crawler's patch is past its coercive field: the bound is a Flag of both
    assert "above_coercive_field" in [f.name for f in g.flags]
    assert "above_coercive_field" in [f.name for f in curve.flags]
    assert curve.to_json()["freq_hz"] == [240.0, 300.0]


def test_the_demo_answers_with_a_result_a_failed_section_kept_and_the_command_red(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    """Two stand-in sections, one that raises: the report still holds both, the result says which
    one ran, and ``softbot demo`` prints it through print_result and exits 1."""
    import sys
    import types

    from softbot.interfaces.cli.main import main
    from softbot.interfaces.report import demo
    from softbot.interfaces.report.section import Section

    good, bad = types.ModuleType("demo_good"), types.ModuleType("demo_bad")
    good.run = lambda out: Section(title="a good section", paragraphs=["fine"])  # type: ignore[attr-defined]

    def broken(out: Path) -> Section:
        raise RuntimeError("a section that breaks")

    bad.run = broken  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "demo_good", good)
    monkeypatch.setitem(sys.modules, "demo_bad", bad)
    monkeypatch.setattr(demo, "SECTIONS", ["demo_good", "demo_bad"])
    report = demo.run_demo(tmp_path / "r1")
    assert isinstance(report, Result) and report.converged == (True, False)
    assert "a section that breaks" in report.index.read_text()
    d = json.loads(json.dumps(report.to_json(), allow_nan=False))
    assert [s["ran"] for s in d["sections"]] == [True, False] and d["flags"] == []
    ds = report.to_dataset()
    assert all("units" in ds[k].attrs for k in ds.variables) and ds.attrs["converged"] == 0
    assert main(["demo", "--out", str(tmp_path / "r2")]) == 1
    out = capsys.readouterr().out
    assert "converged: no (1 of 2 not)" in out and "a good section" in out and "(FAILED)" in out
    assert out.startswith("method: softbot demo"), out[:200]  # the progress went to stderr, not above the answer
