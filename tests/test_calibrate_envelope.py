"""A calibration says when its data or its fit leave the blocks' validity envelope (data/validity/blocks.toml):
measured voltages and loads beyond the calibrated ones, geometry beyond the look-up table's, fitted
parameters that describe no real block, a particle swarm stopped by its search range. Impossible rows
are refused as ``softbot block`` refuses them. Small cases: a few rows, one fitted parameter."""

from __future__ import annotations

import json
from functools import cache
from pathlib import Path

import jax.numpy as jnp
import numpy as np
import pytest

from softbot.analyses.bending import solve_block
from softbot.analyses.equilibrium import Newton
from softbot.components import dea_block as blk
from softbot.errors import InputError
from softbot.interfaces.cli.main import main
from softbot.studies.engines.calibrate import calibrate, envelope_flags, search_bound_flags
from softbot.studies.materials.measurements import parse_measurements

HEADER = "D [mm],L [mm],lambda1,voltage [kV],load [g],theta [deg]"
E_TRUE = 44e9  # the angles are the model's at this E_NiTi (the default is 50.2 GPa: the fit has somewhere to go)
INSIDE = [(0.31, 10, 1.8, 0.0, 1), (0.31, 10, 1.8, 2.8, 1), (0.44, 12.5, 1.6, 1.4, 6), (0.44, 12.5, 1.6, 0.0, 21)]
RANGE_FLAGS = {"voltage_above_calibrated", "voltage_below_calibrated", "payload_above_calibrated"}


@cache
def _angle_deg(D_mm: float, L_mm: float, lam: float, v_kV: float, w_g: float) -> float:
    p = blk.make_block({"D": D_mm * 1e-3, "L": L_mm * 1e-3, "lambda1": lam, "E_NiTi": E_TRUE})
    r = solve_block(p, jnp.asarray(v_kV * 1e3), jnp.asarray(w_g * 1e-3 * blk.G), Newton())
    return float(np.degrees(float(r.x)))


def csv_text(*extra: tuple[float, float, float, float, float]) -> str:
    rows = [*INSIDE, *extra]
    return HEADER + "\n" + "".join(",".join(f"{x:g}" for x in r) + f",{_angle_deg(*r):.6f}\n" for r in rows)


def names(c) -> set[str]:
    return {f.name for f in c.flags}


def test_measurements_inside_the_envelope_give_no_flag():
    c = calibrate(parse_measurements(csv_text(), "in.csv"), ["E_NiTi"])
    assert c.converged and c.flags == ()
    assert c.fitted["E_NiTi"] == pytest.approx(E_TRUE, rel=1e-6)  # the model's own angles: recovered


def test_a_row_at_3_2_kV_is_flagged_with_its_voltage_and_the_fit_is_still_made():
    c = calibrate(parse_measurements(csv_text((0.31, 10, 1.8, 3.2, 1)), "hot.csv"), ["E_NiTi"])
    (f,) = [f for f in c.flags if f.name == "voltage_above_calibrated"]
    assert f.value == pytest.approx(3200.0) and f.limit == pytest.approx(2800.0)
    assert "in 1 of 5 rows of hot.csv (the worst: row 6)" in f.reason and "2.8 kV" in f.reason
    assert names(c) == {"voltage_above_calibrated"}  # loads and geometry are inside
    assert c.converged and c.fitted["E_NiTi"] == pytest.approx(E_TRUE, rel=1e-6)
    # in the Result's JSON and dataset too
    j = json.loads(json.dumps(c.to_json(), allow_nan=False))
    assert [x["value"] for x in j["flags"]] == [pytest.approx(3200.0)]
    assert "voltage_above_calibrated" in c.to_dataset().attrs["flags"]


def test_the_largest_of_several_voltages_beyond_the_range_is_the_value():
    c = calibrate(parse_measurements(csv_text((0.31, 10, 1.8, 3.0, 1), (0.44, 12.5, 1.6, 3.4, 3)), "d.csv"),
                  ["E_NiTi"])
    (f,) = [f for f in c.flags if f.name == "voltage_above_calibrated"]
    assert f.value == pytest.approx(3400.0) and "in 2 of 6 rows" in f.reason and "row 7)" in f.reason


def test_a_30_g_load_is_flagged():
    c = calibrate(parse_measurements(csv_text((0.44, 12.5, 1.6, 0.0, 30)), "heavy.csv"), ["E_NiTi"])
    (f,) = [f for f in c.flags if f.name == "payload_above_calibrated"]
    assert f.value == pytest.approx(30e-3 * blk.G) and f.limit == pytest.approx(21e-3 * blk.G)
    assert names(c) == {"payload_above_calibrated"} and c.converged


def test_geometry_beyond_the_table_is_flagged():
    c = calibrate(parse_measurements(csv_text((0.8, 15, 1.8, 1.0, 1)), "thick.csv"), ["E_NiTi"])
    (f,) = [f for f in c.flags if f.name == "rod_diameter_above_table"]
    assert f.value == pytest.approx(0.8e-3) and "row 6" in f.reason
    assert not names(c) & RANGE_FLAGS


@pytest.mark.parametrize(("row", "field"), [
    ("10,12.5,1.8,1,1,5", "bad.csv: row 3, D"),  # a 10 mm rod in a cap that seats 9 mm
    ("0.31,10,6,1,1,5", "bad.csv: row 3, lambda2"),  # lambda1 = 6 leaves lambda2 = 2.5 / 6: a film in compression
])
def test_impossible_rows_stay_refused(row, field):
    text = HEADER + "\n0.31,10,1.8,0,1,20\n" + row + "\n0.44,12.5,1.6,0,3,18\n"
    with pytest.raises(InputError) as e:
        calibrate(parse_measurements(text, "bad.csv"), ["E_NiTi"])
    assert e.value.field == field and "\n" not in str(e.value)


def test_an_impossible_held_parameter_is_refused():
    with pytest.raises(InputError) as e:
        calibrate(parse_measurements(csv_text(), "in.csv"), ["E_NiTi"], {"t0": -5e-6})
    assert e.value.field.endswith("t0")


def test_measured_angles_past_the_rods_linear_range_are_flagged():
    m = parse_measurements(HEADER + "\n0.31,10,1.8,0,1,20\n0.62,10,1.6,0,1,60\n", "bent.csv")
    (f,) = envelope_flags(m, {}, {"E_NiTi": 44e9})
    assert f.name == "niti_not_linear" and f.value == pytest.approx(0.31e-3 * np.radians(60) / 0.01)
    assert f.reason.startswith("measured in 1 of 2 rows of bent.csv (the worst: row 3)")


def test_fitted_parameters_are_held_against_the_envelope():
    m = parse_measurements(csv_text(), "in.csv")
    assert envelope_flags(m, {}, {"E_NiTi": 40e9}) == ()
    # a fitted stretch product puts lambda2 = 4 / lambda1 above the table's range in every row
    (f,) = envelope_flags(m, {}, {"stretch_product": 4.0})
    assert f.name == "lambda2_above_table" and f.value == pytest.approx(4.0 / 1.6)
    assert f.reason.startswith("with the fitted stretch_product, in 4 of 4 rows")
    # a fitted film thickness below zero is no block at all: flagged (an answer is not refused)
    (g,) = envelope_flags(m, {}, {"t0": -1e-6})
    assert g.name == "fitted_impossible" and g.value == -1e-6 and "t0" in g.reason


def test_a_particle_swarm_stopped_by_its_search_range_says_so():
    m = parse_measurements(csv_text(), "in.csv")
    start = blk.PAPER_DEFAULTS["E_NiTi"]
    # the best E_NiTi is 44 GPa, 0.876 of the start: a range from 0.95 stops the swarm at its lower end
    c = calibrate(m, ["E_NiTi"], method="pso", bounds=(0.95, 1.5), particles=6, pso_iters=12, seed=1)
    (f,) = [f for f in c.flags if f.name == "fit_at_bound"]
    assert f.value == pytest.approx(0.95 * start) and f.limit == pytest.approx(0.95 * start)
    assert "lower end" in f.reason and "E_NiTi" in f.reason
    # a range that leaves out the start: the swarm stays in it (the start is placed at its nearer end)
    c = calibrate(m, ["E_NiTi"], method="pso", bounds=(1.1, 1.5), particles=4, pso_iters=6, seed=1)
    assert c.fitted["E_NiTi"] == pytest.approx(1.1 * start) and "fit_at_bound" in names(c)
    assert search_bound_flags(("E_NiTi",), np.array([start]), np.array([0.876]), (0.5, 1.5)) == ()
    assert search_bound_flags(("E_NiTi",), np.array([start]), np.array([1.5]), (0.5, 1.5))[0].limit == 1.5 * start


def _cli(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_the_cli_prints_the_flags_and_still_fits(capsys, tmp_path, monkeypatch):
    data = tmp_path / "hot.csv"
    data.write_text(csv_text((0.31, 10, 1.8, 3.2, 1), (0.44, 12.5, 1.6, 0.0, 30)))
    footers = []
    import softbot.interfaces.plots as plots

    real = plots.flag_footer
    monkeypatch.setattr(plots, "flag_footer", lambda fig, flags, **kw: (footers.append(list(flags)),
                                                                       real(fig, flags, **kw)))
    code, out, err = _cli(capsys, "calibrate", str(data), "--fit", "E_NiTi", "--plot", str(tmp_path / "r.png"))
    assert code == 0 and err == ""
    lines = [x for x in out.splitlines() if x.startswith("flag ")]
    assert [x.split(":")[0] for x in lines] == ["flag voltage_above_calibrated", "flag payload_above_calibrated"]
    assert "voltage = 3.2 kV" in lines[0] and "E_NiTi" in out and "converged" in out
    assert (tmp_path / "r.png").is_file()
    assert [f.name for f in footers[0]] == ["voltage_above_calibrated", "payload_above_calibrated"]

    code, out, _ = _cli(capsys, "calibrate", str(data), "--fit", "E_NiTi", "--json")
    d = json.loads(out)
    assert code == 0 and d["converged"] and d["fitted"]["E_NiTi"] == pytest.approx(E_TRUE, rel=1e-6)
    flags = {f["name"]: f for f in d["flags"]}
    assert flags["voltage_above_calibrated"]["value"] == pytest.approx(3200.0)
    assert flags["payload_above_calibrated"]["value"] == pytest.approx(30e-3 * blk.G)


def test_the_cli_inside_the_envelope_prints_no_flag(capsys, tmp_path):
    data = tmp_path / "in.csv"
    data.write_text(csv_text())
    code, out, _ = _cli(capsys, "calibrate", str(data), "--fit", "E_NiTi")
    assert code == 0 and "flag " not in out and "E_NiTi" in out


def test_the_cli_refuses_an_impossible_row_before_it_keeps_anything(capsys, tmp_path):
    data = tmp_path / "bad.csv"
    data.write_text(HEADER + "\n0.31,10,1.8,0,1,20\n10,12.5,1.8,1,1,5\n")
    out_file = tmp_path / "c.json"
    try:
        code = main(["calibrate", str(data), "--fit", "E_NiTi", "--method", "pso", "--out", str(out_file)])
    except SystemExit as e:
        code = e.code
    _, err = capsys.readouterr()
    assert code == 2 and err.count("\n") == 1 and "bad.csv: row 3, D" in err
    assert sorted(p.name for p in Path(tmp_path).iterdir()) == ["bad.csv"]  # no c.json, no c.json.parts/
