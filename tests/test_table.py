import jax
import jax.numpy as jnp
import numpy as np
import pytest

from softbot.analyses.bending import sweep_block
from softbot.components import dea_block as blk
from softbot.models.designs import N_DESIGNS, design, parse_ids
from softbot.studies.engines.table import design_params, lookup_table


def test_ids_match_the_paper():
    assert design(4) == (0.31e-3, 10e-3, 1.8)
    assert design(35) == (0.44e-3, 12.5e-3, 2.1)
    assert design(63) == (0.62e-3, 15e-3, 2.1)
    assert design(46) == (0.62e-3, 10e-3, 1.8)
    assert design(22) == (0.44e-3, 10e-3, 1.5)
    assert design(84) == (0.763e-3, 15e-3, 2.1)
    assert N_DESIGNS == 84
    assert parse_ids("63, 35,4") == [63, 35, 4]


def test_table_matches_careful_path_following():
    volts = np.arange(0, 2.85e3, 100.0)
    loads = np.array([1, 3, 6, 11, 21]) * 1e-3 * blk.G
    t = lookup_table(volts, loads)
    assert t.theta.shape == (84, 29, 5) and t.valid.all() and t.n_fallback == 0
    for i in (3, 34, 62, 83):
        D, L, lam = design(int(t.ids[i]))
        p = blk.make_block({"D": D, "L": L, "lambda1": lam})
        r = sweep_block(p, volts, float(loads[2]))
        np.testing.assert_allclose(t.theta[i, :, 2], r.theta, atol=1e-9)


def test_default_table_spans_the_stated_range_with_a_taut_film():
    """The paper: 84 designs 'approximately from 3 to 30 deg' (the facts t0, h_c were identified from)."""
    t = lookup_table(np.array([0.0]), np.array([0.0]))
    th0 = np.degrees(t.theta[:, 0, 0])
    assert t.valid.all()
    assert abs(th0.min() - 3.0) < 1.0 and int(t.ids[np.argmin(th0)]) == 64  # stiffest: thick short rods
    assert abs(th0.max() - 30.0) < 1.0 and int(t.ids[np.argmax(th0)]) == 21  # thin long rods, most stretch
    # no design's film is slack at rest (net tension sigma1 > 0), and not barely so
    assert not t.slack[:, 0, 0].any()
    ps = design_params()[1]
    tension = jax.vmap(lambda th, p: blk.net_film_tension(th, 0.0, p))(jnp.asarray(t.theta[:, 0, 0]), ps)
    assert float(jnp.min(tension)) > 10e3  # Pa; the Ogden film's stress at rest is O(100 kPa)


def test_earlier_defaults_stay_reachable_by_set_and_exceed_the_range():
    t = lookup_table(np.array([0.0]), np.array([0.0]), {"t0": 50e-6, "h_c": 8e-3})
    th0 = np.degrees(t.theta[:, 0, 0])
    assert th0.min() == pytest.approx(3.48, abs=0.01) and th0.max() == pytest.approx(52.51, abs=0.01)
    # h_c = h is the full wrap: w0 = pi d_cap / lambda_pre2, the earlier derived width
    ps = design_params({"t0": 50e-6, "h_c": 8e-3})[1]
    np.testing.assert_allclose(np.asarray(ps.w0), np.pi * 25e-3 / np.asarray(ps.lambda_pre2), rtol=1e-12)


def test_table_overrides_apply_to_every_design():
    t1 = lookup_table(np.array([0.0]), np.array([0.0]))
    t2 = lookup_table(np.array([0.0]), np.array([0.0]), {"E_NiTi": 40e9})
    assert np.all(t2.theta > t1.theta)  # softer rods bend more


def test_table_falls_back_when_the_fast_path_cannot_follow():
    # a huge voltage step: warm starts fail convexity/convergence somewhere and the careful solver takes over
    # (five designs of both rod diameters and both ends of the length and pre-stretch ranges: the
    # fallback is per curve, so the whole table would only repeat it)
    ids = [1, 4, 35, 63, 84]
    t = lookup_table(np.array([0.0, 9e3]), np.array([0.0]), ids=ids)
    assert t.theta.shape == (5, 2, 1)
    assert np.all(np.isfinite(t.theta[:, 0, 0]))
    assert t.n_fallback >= 1
    # 9 kV in one step is far outside the local Newton's basin, yet these blocks bend on smoothly to 9 kV
    # (a 250 V ramp never loses them): the careful solver sub-steps and lands on the same branch, and
    # reports no instability (it used to report one at 9 kV for a step that was only too long)
    assert t.valid.all() and np.all(np.isnan(t.instability_voltage))
    ramp = lookup_table(np.arange(0.0, 9001.0, 250.0), np.array([0.0]), ids=ids)
    assert ramp.valid.all()
    np.testing.assert_allclose(t.theta[:, 1, 0], ramp.theta[:, -1, 0], rtol=1e-8)
    assert jax is not None


def test_table_through_the_one_sweep_equals_lookup_table():
    """The table is an axis specification of the one sweep (design ID x voltage x load of the
    block model): any subset of IDs through run_sweep gives the full table's rows, bit for bit."""
    from softbot.results import Result
    from softbot.studies.engines.sweep import run_sweep
    from softbot.studies.engines.table import BlockTable, Table, block_doc, table_axes

    volts = np.arange(0, 2.85e3, 100.0)
    loads = np.array([0, 1, 6, 21]) * 1e-3 * blk.G
    full = lookup_table(volts, loads)
    doc = block_doc()
    res = run_sweep(doc, table_axes(doc, volts, loads, ids=[4, 35, 63]), outputs=BlockTable())
    assert isinstance(res, Result) and isinstance(full, Result)
    rows = np.array([3, 34, 62])
    np.testing.assert_array_equal(res.outputs["theta_rad"], full.theta[rows])
    np.testing.assert_array_equal(res.outputs["valid"], full.valid[rows])
    np.testing.assert_array_equal(res.outputs["above_breakdown"], full.above_breakdown[rows])
    sub = Table.from_sweep(res)
    np.testing.assert_array_equal(sub.D, full.D[rows])
    np.testing.assert_array_equal(sub.lambda1, full.lambda1[rows])
    np.testing.assert_array_equal(sub.voltage, volts)
    ds = res.to_dataset()
    assert list(ds["theta_rad"].dims) == ["id", "voltage", "load"] and ds["voltage"].attrs["units"] == "V"
    assert full.to_json()["converged"] == full.valid.tolist()
