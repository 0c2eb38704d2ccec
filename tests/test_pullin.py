"""The ideal neo-Hookean membrane under equal-biaxial stretch: the textbook pull-in."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from softbot.analyses.bending import sweep_block
from softbot.analyses.equilibrium import follow
from softbot.components import dea_block as blk
from softbot.components.membrane import Membrane, free_energy, voltage_scale
from softbot.laws.hyperelastic import NeoHookean


def test_neo_hookean_pull_in_closed_form():
    m = Membrane(film=NeoHookean(mu=jnp.asarray(1e5)), t0=jnp.asarray(1e-4), eps_r=jnp.asarray(3.0))
    vs = float(voltage_scale(m))
    r = follow(free_energy, 1.0, np.linspace(0.0, 0.8, 33) * vs, (m,))
    assert r.lost_at is not None
    assert r.lost_at / vs == pytest.approx(np.sqrt(0.75) * 2 ** (-1 / 3), rel=1e-8)  # 0.68736...
    assert r.lost_at / vs == pytest.approx(0.687, abs=5e-4)
    assert float(r.x_at_loss) == pytest.approx(2 ** (1 / 3), rel=1e-6)
    # below: every point valid and on the rising branch; above: no number is returned
    below = r.s < r.lost_at
    assert r.valid[below].all() and not r.valid[~below].any()
    assert np.all(np.isnan(r.x[~below]))
    assert np.all(np.diff(r.x[below]) > 0)


def test_block_with_soft_neo_hookean_film_reports_instability_and_no_angle_past_it():
    # a neo-Hookean film on soft rods: the Maxwell stress eventually out-stiffens the film and rods
    film = NeoHookean(mu=jnp.asarray(3e4))
    p = blk.make_block({"D": 0.31e-3, "L": 15e-3, "lambda1": 1.8, "t0": 30e-6}, film=film)
    r = sweep_block(p, np.linspace(0, 6e3, 25), 0.0)
    assert r.instability_voltage is not None and 0 < r.instability_voltage < 6e3
    past = r.voltage > r.instability_voltage
    assert past.any() and np.all(np.isnan(r.theta[past])) and not r.valid[past].any()
    # at the reported voltage the last equilibrium is a fold: U'' = 0 there (to solver precision)
    from softbot.models import single_block as sb

    theta_c = r.theta[~past][-1]
    h_last = float(jax.grad(jax.grad(sb.energy))(jnp.asarray(theta_c), r.voltage[~past][-1], 0.0, p))
    h0 = float(jax.grad(jax.grad(sb.energy))(jnp.asarray(r.theta[0]), 0.0, 0.0, p))
    assert 0 < h_last < h0


def test_a_fold_of_a_one_element_vector_energy_is_refined():
    """A chain of one block has a vector of one angle (not a number): its fold is refined on the vector
    energy. U = x^3/3 + s x has its minimum at x = sqrt(-s) up to the fold at s = 0."""
    def energy(x, s):
        return x[0] ** 3 / 3 + s * x[0]

    r = follow(energy, jnp.ones(1), np.linspace(-1.0, 0.5, 7))
    assert r.lost_at is not None and abs(r.lost_at) < 1e-6
    assert r.x.shape == (7, 1) and np.all(np.isnan(r.x[r.s > 0]))


def test_a_long_ramp_step_is_not_a_fold():
    """A ramp step too long for the local Newton's basin is sub-stepped, not reported as a lost branch:
    this thin high-permittivity block bends on smoothly past 2 kV (0.25 kV steps), and a 0.5 kV ramp
    used to stop there with "equilibrium lost at 2.0 kV". Under a 0.5 N tip load it does snap through,
    and coarse and fine ramps locate the same fold."""
    p = blk.make_block({"D": 0.31e-3, "L": 20e-3, "lambda1": 1.5, "t0": 20e-6, "eps_r": 10.0})
    fine = sweep_block(p, np.arange(0.0, 3001.0, 250.0), 0.0)
    coarse = sweep_block(p, np.arange(0.0, 3001.0, 1000.0), 0.0)
    assert fine.instability_voltage is None and coarse.instability_voltage is None
    assert fine.valid.all() and coarse.valid.all()
    # the same branch: same equilibria at the common voltages (each a converged Newton solve)
    np.testing.assert_allclose(coarse.theta, fine.theta[::4], rtol=1e-8, atol=1e-10)
    fold_fine = sweep_block(p, np.arange(0.0, 2001.0, 100.0), 0.5).instability_voltage
    fold_coarse = sweep_block(p, np.arange(0.0, 2001.0, 1000.0), 0.5).instability_voltage
    assert fold_fine is not None and fold_coarse is not None
    assert fold_coarse == pytest.approx(fold_fine, rel=1e-6)
    assert 1.0e3 < fold_fine < 1.4e3
