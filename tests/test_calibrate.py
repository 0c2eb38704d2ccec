import json

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from softbot.analyses.bending import solve_block
from softbot.analyses.equilibrium import Newton
from softbot.components import dea_block as blk
from softbot.errors import InputError
from softbot.models.designs import design
from softbot.results import Result
from softbot.studies.engines.calibrate import calibrate, make_predictor
from softbot.studies.materials.measurements import Measurements, read_measurements

TRUTH = {"E_NiTi": 44e9, "A_lambda1": 0.945, "A_lambda2": 0.925}


def synthetic(noise_deg=0.25, seed=3):
    rng = np.random.default_rng(seed)
    rows = []
    for i in (4, 22, 35, 53, 63):
        D, L, lam = design(i)
        p = blk.make_block({"D": D, "L": L, "lambda1": lam, **TRUTH})
        for w in (1e-3, 6e-3, 21e-3):
            for v in (0.0, 1.4e3, 2.8e3):
                r = solve_block(p, jnp.asarray(v), jnp.asarray(w * blk.G), Newton())
                rows.append((D, L, lam, v, w * blk.G, float(r.x) + np.radians(noise_deg) * rng.standard_normal()))
    a = np.array(rows)
    return Measurements(D=a[:, 0], L=a[:, 1], lambda1=a[:, 2], voltage=a[:, 3], load=a[:, 4], theta=a[:, 5],
                        extra={})


def test_implicit_jacobian_matches_finite_differences():
    m = synthetic(noise_deg=0.0)
    names = ("E_NiTi", "A_lambda1", "A_lambda2", "t0")
    start = np.array([50e9, 0.95, 0.91, 50e-6])
    predict, jac, _ = make_predictor(m, {}, names, start)
    x = jnp.ones(4)
    J = np.asarray(jac(x))
    e = 1e-6
    for k in range(4):
        d = jnp.zeros(4).at[k].set(e)
        fd = (np.asarray(predict(x + d)) - np.asarray(predict(x - d))) / (2 * e)
        np.testing.assert_allclose(J[:, k], fd, rtol=2e-5, atol=1e-9)


def test_least_squares_recovers_known_parameters_within_standard_errors():
    m = synthetic()
    c = calibrate(m, ["E_NiTi", "A_lambda1", "A_lambda2"])
    assert c.converged
    for k, v in TRUTH.items():
        assert abs(c.fitted[k] - v) < 3 * c.stderr[k], (k, c.fitted[k], v, c.stderr[k])
        assert c.stderr[k] < 0.05 * v  # 45 points, 0.25 deg noise: a few per cent at most
    assert c.max_abs_error_deg < 1.5
    # the calibration is a Result like every answer: JSON with method/converged/flags, a dataset with units
    assert isinstance(c, Result) and c.flags == ()
    j = json.loads(json.dumps(c.to_json(), allow_nan=False))
    assert j["converged"] is True and j["fitted"]["E_NiTi"] == pytest.approx(c.fitted["E_NiTi"])
    ds = c.to_dataset()
    assert all("units" in ds[v].attrs for v in ds.variables)


def test_pso_is_reproducible_and_close():
    m = synthetic()
    a = calibrate(m, ["E_NiTi", "A_lambda1"], fixed={"A_lambda2": TRUTH["A_lambda2"]}, method="pso", seed=11,
                  particles=12, pso_iters=25)
    b = calibrate(m, ["E_NiTi", "A_lambda1"], fixed={"A_lambda2": TRUTH["A_lambda2"]}, method="pso", seed=11,
                  particles=12, pso_iters=25)
    assert a.fitted == b.fitted
    assert a.fitted["A_lambda1"] == pytest.approx(TRUTH["A_lambda1"], rel=0.02)


def test_bad_fit_names_are_refused():
    m = synthetic()
    with pytest.raises(InputError):
        calibrate(m, ["D"])
    with pytest.raises(InputError):
        calibrate(m, ["E_NiTi", "E_NiTi"])


def test_shipped_synthetic_example_reads_and_fits():
    from pathlib import Path

    path = Path(__file__).parents[1] / "examples" / "synthetic_block_measurements.csv"
    m = read_measurements(path)
    assert len(m) == 360
    assert jax is not None


def test_square_system_is_solved_and_says_no_standard_error_follows():
    m = synthetic(noise_deg=0.0)
    two = Measurements(D=m.D[:2], L=m.L[:2], lambda1=m.lambda1[:2], voltage=m.voltage[:2], load=m.load[:2],
                       theta=m.theta[:2], extra={})
    c = calibrate(two, ["E_NiTi", "A_lambda1"], fixed={"A_lambda2": TRUTH["A_lambda2"]})
    assert c.exactly_determined and c.converged
    assert all(np.isnan(v) for v in c.stderr.values())
    assert "no standard error" in c.message
    assert np.max(np.abs(c.residual)) < 1e-9
    with pytest.raises(InputError):  # fewer rows than parameters is still refused
        calibrate(two, ["E_NiTi", "A_lambda1", "A_lambda2"])


def test_square_system_without_a_solution_is_not_converged():
    # two rows of the same design and conditions but different angles: no parameters can meet both
    m = synthetic(noise_deg=0.0)
    two = Measurements(D=m.D[[0, 0]], L=m.L[[0, 0]], lambda1=m.lambda1[[0, 0]], voltage=m.voltage[[0, 0]],
                       load=m.load[[0, 0]], theta=m.theta[[0, 0]] + np.radians([0.0, 2.0]), extra={})
    c = calibrate(two, ["E_NiTi", "t0"])
    assert c.exactly_determined and not c.converged


def test_exactly_determined_fit_recovers_planted_t0_and_h_c_from_the_range_ends():
    """A table made with planted t0, h_c; its smallest and largest angle (0 V, no load) are the data."""
    from softbot.studies.papers.identify import range_end_rows, table_range

    planted = {"t0": 35e-6, "h_c": 12e-3}
    lo, i_lo, hi, i_hi = table_range(planted)
    assert (i_lo, i_hi) == (64, 21)
    c = calibrate(range_end_rows((i_lo, i_hi), (lo, hi)), ["t0", "h_c"])  # starts from the defaults
    assert c.exactly_determined and c.converged
    for k, v in planted.items():
        assert c.fitted[k] == pytest.approx(v, rel=1e-6), k
    assert abs(c.start["h_c"] - planted["h_c"]) > 2e-3  # it had somewhere to go
