"""Fitting elastomer laws (issue 22): recovery of known parameters from noisy synthetic cycles, the
shipped VHB 4910 curves (fit on three, predict the fourth), and the ``softbot material`` command."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from softbot.interfaces.cli.main import main
from softbot.laws.elastomer_models import parse_model
from softbot.studies.materials import material_fit as mf
from softbot.studies.materials.material_data import Curve, curve_csv_text, read_curve

DATA = Path(__file__).resolve().parents[1] / "src" / "softbot" / "data" / "elastomer_tests" / "vhb4910_hossain2012"
SMALL = "neo_hookean+maxwell"
TRUE = np.array([8e3, 25e3, 4.0])  # eq.mu (Pa), b1.mu (Pa), b1.t_relax (s)


def _cycle(rate: float, lam_max: float, n: int = 41) -> tuple[np.ndarray, np.ndarray]:
    up = np.linspace(1.0, lam_max, n)
    lam = np.concatenate([up, up[-2::-1]])
    t = np.concatenate([[0.0], np.cumsum(np.abs(np.diff(lam)) / rate)])
    return t, lam


def _synthetic(noise: float, seed: int = 1) -> list[Curve]:
    spec = parse_model(SMALL)
    rng = np.random.default_rng(seed)
    out = []
    for rate, lm in ((0.02, 2.0), (0.2, 2.5)):
        t, lam = _cycle(rate, lm)
        c = Curve(f"syn_{rate}", t, lam, np.zeros_like(t), "kPa", "s", "test", f"syn_{rate}.csv")
        (p,), _ = mf.model_stress(spec, TRUE, [c])
        out.append(Curve(c.name, t, lam, p + noise * np.ptp(p) * rng.standard_normal(p.size), "kPa", "s", "test",
                         c.path))
    return out


def test_fit_recovers_known_parameters_with_covering_standard_errors():
    curves = _synthetic(noise=0.01)
    r = mf.fit(curves, SMALL, starts=2)
    assert r.converged and not r.flags
    assert r.identifiability["rank"] == 3
    z = (r.values - TRUE) / r.stderr
    assert np.all(np.isfinite(r.stderr)) and np.all(r.stderr > 0)
    assert np.all(np.abs(z) < 3.0), z  # each standard error covers its truth (3 sigma)
    assert np.all(np.abs(r.values / TRUE - 1) < 0.1)
    assert all(c["r2"] > 0.99 for c in r.curves)
    # the noise level is what the residuals say it is (1 % of the range): nRMSE ~ 0.01
    assert all(0.007 < c["nrmse"] < 0.013 for c in r.curves)


def test_information_criteria_prefer_the_true_model_size():
    curves = _synthetic(noise=0.01)
    small = mf.fit(curves, "neo_hookean", starts=1)
    right = mf.fit(curves, SMALL, starts=1)
    assert right.bic < small.bic - 100 and right.aic < small.aic


# the shipped curves: fit ogden1+2maxwell on three, predict the fourth (docs/elastomers.md has all four splits)
SPLIT_MODEL = "ogden1+2maxwell"


@pytest.fixture(scope="module")
def shipped() -> list[Curve]:
    return [read_curve(p) for p in sorted(DATA.glob("*.txt"))]


def test_shipped_curves_read_with_their_inferred_units(shipped):
    assert [c.name for c in shipped] == ["Fig3_1_rate1", "Fig3_1_rate3", "Fig3_2_rate1", "Fig3_2_rate3"]
    c = shipped[0]
    assert c.stress_unit == "kPa" and c.time_unit == "min" and "units.toml" in c.units_from
    assert np.max(c.stress) == pytest.approx(19.427933e3, rel=1e-9)
    # the files' time law (SOURCE.md): dλ/dt = c √λ, c = 1.2 and 6.0 per minute in every file
    for cv, k in zip(shipped, (1.2, 6.0, 1.2, 6.0), strict=True):
        lam_mid = 0.5 * (cv.lam[1:] + cv.lam[:-1])
        slope = np.abs(np.diff(cv.lam)) / (np.diff(cv.t) / 60.0)
        ok = np.abs(np.diff(cv.lam)) > 1e-3
        np.testing.assert_allclose(slope[ok] / np.sqrt(lam_mid[ok]), k, rtol=2e-3)


def test_fit_three_predict_the_fourth(shipped):
    """Fit on Fig3_1_rate1, Fig3_1_rate3, Fig3_2_rate1; predict Fig3_2_rate3 (λ 4.0, 0.05/s): R² > 0.95."""
    train, held = shipped[:3], shipped[3]
    r = mf.fit(train, SPLIT_MODEL, starts=4)
    assert r.converged
    assert all(c["r2"] > 0.95 for c in r.curves)
    pr = mf.predict(parse_model(SPLIT_MODEL), r.values, [held], r.fitted_range)
    assert pr.curves[0]["r2"] > 0.95
    assert pr.curves[0]["nrmse"] < 0.06
    # it is an extrapolation in stretch-rate x stretch, and says so
    assert "outside_fitted_rate" in {f.name for f in pr.flags}


# ------------------------------------------------------------------------------------------------ CLI
def _csvs(tmp_path: Path) -> list[str]:
    out = []
    for c in _synthetic(noise=0.01):
        p = tmp_path / f"{c.name}.csv"
        p.write_text(curve_csv_text(c))
        out.append(str(p))
    return out


def test_cli_fit_then_predict(tmp_path, capsys):
    files = _csvs(tmp_path)
    params = tmp_path / "PARAMS.toml"
    assert main(["material", "fit", *files, "--model", SMALL, "--starts", "1", "--out", str(params), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["model"] == SMALL and out["converged"] is True
    assert set(out["parameters"]["eq.mu"]) == {"value", "unit", "stderr"}
    assert out["parameters"]["b1.t_relax"]["unit"] == "s"
    assert {"rank", "condition", "correlated_pairs"} <= set(out["identifiability"])
    assert {"aic", "bic", "curves"} <= set(out) and {"r2", "nrmse"} <= set(out["curves"][0])
    law = mf.load_params(params)
    np.testing.assert_allclose(law.values, [out["parameters"][n]["value"] for n in law.spec.names], rtol=1e-12)
    assert main(["material", "predict", str(params), files[1], "--json"]) == 0
    pred = json.loads(capsys.readouterr().out)
    row = pred["curves"][0]
    assert {"file", "r2", "nrmse", "stress_predicted"} <= set(row)
    data = read_curve(files[1])
    assert len(row["stress_predicted"]) == len(data)
    # in the file's units (kPa), and as good as the fit
    assert row["r2"] > 0.99
    assert np.max(row["stress_predicted"]) == pytest.approx(np.max(data.stress) / 1e3, rel=0.05)


@pytest.mark.parametrize("argv,needle", [
    (["material", "fit", "nope.csv"], "no such file"),
    (["material", "fit", "{csv}", "--model", "ogden9"], "--model"),
    (["material", "fit", "{csv}", "--model", "ogden2+spring"], "not a viscous branch"),
    (["material", "fit", "{csv}", "--out", "p.json"], "--out"),
    (["material", "fit", "{bad}"], "needs a unit"),
    (["material", "fit", "{txt}"], "carries no units"),
    (["material", "predict", "{csv}", "{csv}"], "not a valid TOML"),
])
def test_cli_refusals_are_one_line_exit_2(tmp_path, capsys, argv, needle):
    csv = _csvs(tmp_path)[0]
    bad = tmp_path / "bad.csv"
    bad.write_text("time,stretch,stress [kPa]\n0,1,0\n1,1.1,1\n2,1.2,2\n")
    txt = tmp_path / "t.txt"
    txt.write_text("0 0 1 1 1 0\n1 1 1.21 0.9090909 0.9090909 1\n2 1 1.44 0.8333333 0.8333333 2\n")
    argv = [a.format(csv=csv, bad=bad, txt=txt) for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and len(err.splitlines()) == 1
    assert not (tmp_path / "p.json").exists()


def test_a_fitted_ogden_exponent_of_either_sign_is_read_back(tmp_path):
    # the fit takes an Ogden exponent of either sign (a free parameter) and wrote eq.alpha1 = -0.27 for the
    # shipped VHB curves at 0.01 /s; the reader refused its own fit's file ("must be > 0"). 0 stays refused,
    # and so does a parameter that is not free, out of its range.
    from softbot.errors import InputError

    def write(name: str, alpha: str, t_relax: str = "60 s") -> Path:
        p = tmp_path / f"{name}.toml"
        p.write_text('[F]\nkind = "elastomer"\nlaw = "viscohyperelastic"\nmodel = "ogden1+maxwell"\n'
                     f'[F.parameters]\n"eq.a1" = "8 kPa"\n"eq.alpha1" = {alpha}\n"b1.mu" = "8 kPa"\n'
                     f'"b1.t_relax" = "{t_relax}"\n')
        return p

    law = mf.load_params(write("negative", "-0.27"))
    assert law.values[law.spec.names.index("eq.alpha1")] == -0.27
    with pytest.raises(InputError, match="nonzero"):
        mf.load_params(write("zero", "0"))
    with pytest.raises(InputError, match="b1.t_relax"):
        mf.load_params(write("slow", "2", "-1 s"))
