"""softbot fit: named robot-file parameters fitted to stated outputs (softbot.studies.engines.fit)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import softbot  # noqa: F401
from softbot.errors import InputError
from softbot.studies.engines import fit as F
from softbot.studies.kinds.frame_answers import vertex


def cantilever(E: str = "1 GPa", tip: str = "2 g", k1: str = "10 N/m", k2: str = "20 N/m") -> dict:
    """A synthetic frame robot: a 100 mm polymer cantilever with a tip mass and two parallel springs
    to ground at its tip, driven and measured at the tip (vertical)."""
    return {
        "kind": "frame",
        "name": "synthetic cantilever",
        "parameters": {"E_beam": E, "tip": tip, "k1": k1, "k2": k2},
        "sections": {"s": {"E": "E_beam", "nu": 0.3, "rho": "1000 kg/m**3", "width": "10 mm",
                           "thickness": "1 mm"}},
        "nodes": {"A": {"x": "0 mm", "y": "0 mm"}, "B": {"x": "100 mm", "y": "0 mm"}},
        "members": [{"from": "A", "to": "B", "section": "s", "elements": 8}],
        "springs": [
            {"node": "B", "direction": "y", "k": "k1", "name": "k1"},
            {"node": "B", "direction": "y", "k": "k2", "name": "k2"},
        ],
        "masses": [{"node": "B", "m": "tip"}],
        "supports": [{"node": "A", "fix": ["x", "y", "rotation"]}],
        "drive": {"node": "B", "direction": "y", "static_stroke": "1 mm",
                  "measure": {"node": "B", "direction": "y"}},
    }


def targets_of(doc: dict, names: list[str], rel_sigma: float = 1e-4) -> list[F.Target]:
    y = F.evaluate(doc, names)
    return [F.Target(n, y[n], rel_sigma * abs(y[n]), f"{n}={y[n]}") for n in names]


def test_fit_recovers_known_parameters_of_a_synthetic_frame_robot() -> None:
    truth = cantilever(E="1.5 GPa", tip="3 g")
    tg = targets_of(truth, ["f1", "f2", "drive_force"])
    start = cantilever(E="1 GPa", tip="2 g")
    for jac in ("implicit", "fd"):
        r = F.fit(start, ["E_beam", "tip"], tg, jacobian=jac)
        assert r.converged
        assert r.fitted["E_beam"] == pytest.approx(1.5e9, rel=1e-6)
        assert r.fitted["tip"] == pytest.approx(3e-3, rel=1e-6)
        assert r.identifiable["rank"] == 2 and r.identifiable["all"]
        assert all(math.isfinite(v) and v > 0 for v in r.stderr.values())
        assert all(abs(v["normalised"]) < 1e-3 for v in r.residuals.values())
    # the standard errors propagate the targets' σ: ten times larger σ, ten times larger errors
    r1 = F.fit(start, ["E_beam", "tip"], tg)
    tg10 = [F.Target(t.name, t.value, 10 * t.sigma, t.text) for t in tg]
    r10 = F.fit(start, ["E_beam", "tip"], tg10)
    assert r10.stderr["tip"] == pytest.approx(10 * r1.stderr["tip"], rel=1e-3)


def test_a_fit_stopped_by_its_search_box_is_flagged() -> None:
    """E 1000x its start is out of the box (a factor BOUND = 100): the fit ends on the box's edge and says
    so; the same targets from a start inside reach them without the flag."""
    truth = cantilever(E="1.5 GPa")
    tg = targets_of(truth, ["f1", "drive_force"])
    r = F.fit(cantilever(E="1.5 MPa"), ["E_beam"], tg)
    f = [x for x in r.flags if x.name == "fit_at_bound"]
    assert len(f) == 1 and "E_beam" in f[0].reason and "upper" in f[0].reason
    assert r.fitted["E_beam"] == pytest.approx(1.5e6 * F.BOUND, rel=1e-6) == f[0].value
    ok = F.fit(cantilever(E="1 GPa"), ["E_beam"], tg)
    assert ok.fitted["E_beam"] == pytest.approx(1.5e9, rel=1e-6)
    assert "fit_at_bound" not in [x.name for x in ok.flags]


def test_fit_reports_an_unidentifiable_pair() -> None:
    # k1 and k2 act in parallel at the same DOF: every output depends on k1 + k2 only
    truth = cantilever(k1="15 N/m", k2="25 N/m")
    tg = targets_of(truth, ["f1", "drive_force"])
    r = F.fit(cantilever(k1="10 N/m", k2="20 N/m"), ["k1", "k2"], tg)
    idf = r.identifiable
    assert idf["rank"] == 1 and not idf["all"]
    assert idf["parameters"] == {"k1": False, "k2": False}
    assert math.isinf(r.stderr["k1"]) and math.isinf(r.stderr["k2"])
    # what the targets fix is the sum: the fitted pair reproduces k1 + k2 = 40 N/m
    assert r.fitted["k1"] + r.fitted["k2"] == pytest.approx(40.0, rel=1e-6)
    # in ln-parameters the fixed combination is k1 dln k1 + k2 dln k2 (∝ (k1, k2)), the free one ⊥ to it
    fixed = idf["fixed"][0]["ln_combination"]
    free = idf["free"][0]["ln_combination"]
    k1, k2 = r.fitted["k1"], r.fitted["k2"]
    assert fixed["k1"] / fixed["k2"] == pytest.approx(k1 / k2, rel=1e-3)
    assert free["k1"] / free["k2"] == pytest.approx(-k2 / k1, rel=1e-3)
    # and the JSON form says so
    d = json.loads(json.dumps(r.as_dict()))
    assert set(d) >= {"fitted", "stderr", "residuals", "identifiable"}
    assert d["stderr"]["k1"] is None


def test_a_parameter_no_target_sees_is_held_and_reported() -> None:
    # the tip mass does not change the static drive force
    truth = cantilever(E="1.2 GPa")
    r = F.fit(cantilever(), ["E_beam", "tip"], targets_of(truth, ["drive_force"]))
    assert r.fitted["E_beam"] == pytest.approx(1.2e9, rel=1e-6)
    assert r.fitted["tip"] == 2e-3 and math.isinf(r.stderr["tip"])
    assert r.identifiable["parameters"] == {"E_beam": True, "tip": False}


def test_implicit_jacobian_equals_finite_differences_on_the_bristle_robot() -> None:
    from softbot.studies.papers.reproduce.bristle_robot import load_doc

    doc = load_doc()
    ps = [F.parameter(doc, n) for n in ("L_BD", "k_DEA", "m_pads", "sections.central.thickness")]
    v = np.array([p.value for p in ps])
    names = ["f1", "f2", "drive_force", "drive_stiffness", "modal_mass"]
    a = F.jacobian_fd(doc, ps, v, names)
    b = F.jacobian_implicit(doc, ps, v, names)
    scale = np.abs(a).max(axis=1, keepdims=True)
    np.testing.assert_allclose(b / scale, a / scale, atol=2e-5)


def test_targets_parse_units_and_default_to_the_written_precision() -> None:
    t = F.parse_target("f1=22.79 Hz")
    assert t.value == 22.79 and t.sigma == pytest.approx(0.005)
    t = F.parse_target("drive_force = 250 mN ± 10 mN")
    assert t.value == pytest.approx(0.25) and t.sigma == pytest.approx(0.01)
    t = F.parse_target("peak_speed=4.7 cm/s +- 0.5")
    assert t.value == pytest.approx(0.047) and t.sigma == pytest.approx(0.005)
    t = F.parse_target("modal_mass=12.19 g")
    assert t.value == pytest.approx(0.01219) and t.sigma == pytest.approx(5e-6)
    with pytest.raises(InputError, match="not a frequency"):
        F.parse_target("f1=22.79 N")
    with pytest.raises(InputError, match="unknown output"):
        F.parse_target("f_one=22.79 Hz")
    with pytest.raises(InputError, match="NAME=VALUE"):
        F.parse_target("22.79 Hz")


def test_a_target_the_robots_kind_lacks_is_refused_among_its_own_outputs() -> None:
    from softbot.studies.kinds.registry import KINDS

    chain = KINDS["chain"]
    assert F.parse_target("theta1_deg=10 deg", chain).value == pytest.approx(math.radians(10))
    with pytest.raises(InputError, match=r"the chain robot has no output 'f_one'; outputs: theta\{j\}_deg") as e:
        F.parse_target("f_one=22.79 Hz", chain)
    assert "speed_mm_s" not in str(e.value)  # only the chain's own outputs are listed
    with pytest.raises(InputError, match="'f1' is an output of a frame robot .*this robot file is a chain robot"):
        F.parse_target("f1=22.79 Hz", chain)


def test_walk_outputs_are_a_kind_not_a_dependency(monkeypatch) -> None:
    info = F.output_info("walk.speed_mm_s")
    assert info.group == "walker" and info.name == "speed_mm_s" and info.unit == "mm/s"
    with pytest.raises(InputError, match="output of a walker robot"):
        F.evaluate(cantilever(), ["walk.speed_mm_s"])
    # a kind added to the registry is used as is, its outputs converted to SI by their units
    from softbot import validity
    from softbot.studies.kinds import registry as kinds

    demo = kinds.Kind("demo", read=lambda doc: doc, answers=lambda doc, n: None, envelope=validity.FRAME,
                      outputs=(kinds.Output("x_mm", "mm", "a demo length", lambda a: 1.0, aliases=("demo.x",)),))
    monkeypatch.setattr(kinds, "KINDS", kinds.with_kind(demo))
    assert F.evaluate({"kind": "demo"}, ["demo.x"]) == {"demo.x": pytest.approx(1e-3, rel=1e-12)}


CANTILEVER_TOML = """
kind = "frame"
name = "synthetic cantilever"
[parameters]
E_beam = "1 GPa"
[sections.s]
E = "E_beam"
nu = 0.3
rho = "1000 kg/m**3"
width = "10 mm"
thickness = "1 mm"
[nodes]
A = { x = "0 mm", y = "0 mm" }
B = { x = "100 mm", y = "0 mm" }
[[members]]
from = "A"
to = "B"
section = "s"
elements = 8
[[masses]]
node = "B"
m = "2 g"
[[supports]]
node = "A"
fix = ["x", "y", "rotation"]
"""


def test_cli_fit_json_and_one_line_errors(tmp_path, capsys) -> None:
    from softbot.interfaces.cli.main import main

    path = tmp_path / "c.toml"
    path.write_text(CANTILEVER_TOML)
    from softbot.robotfile.document import load_robot_file

    y = F.evaluate(F.with_values(load_robot_file(path), {"E_beam": "1.5 GPa"}), ["f1"])
    assert main(["fit", str(path), "--free", "E_beam", "--target", f"f1={y['f1']:.6f} Hz", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["fitted"]["E_beam"]["value"] == pytest.approx(1.5e9, rel=1e-5)
    assert out["identifiable"]["rank"] == 1 and out["stderr"]["E_beam"] > 0
    assert main(["fit", str(path), "--free", "E_nope", "--target", "f1=3 Hz"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "E_nope" in err
    assert main(["fit", str(path), "--free", "E_beam", "--target", "f1=3 N"]) == 2
    assert "frequency" in capsys.readouterr().err


def test_response_peak_is_located_between_grid_points() -> None:
    f = np.linspace(20.0, 26.0, 13)
    v = 3.0 - (f - 23.17) ** 2
    fv, vv = vertex(f, v)
    assert fv == pytest.approx(23.17, rel=1e-12) and vv == pytest.approx(3.0, rel=1e-12)
    assert vertex(f, f) == (26.0, 26.0)  # at the edge: the edge sample
