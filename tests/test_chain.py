import jax
import jax.numpy as jnp
import numpy as np
import pytest

from softbot.analyses.bending import solve_chain, sweep_chain
from softbot.components import dea_block as blk
from softbot.models import chain as ch
from softbot.models.designs import design


def chain_of(ids, phi=None, gravity=(0.0, 0.0, -1.0)):
    blocks = [blk.make_block(dict(zip(("D", "L", "lambda1"), design(i), strict=True))) for i in ids]
    return ch.make_chain(blocks, phi=phi, gravity_dir=gravity)


def test_straight_chain_geometry():
    c = chain_of([63, 35, 4])
    tips, mids, _ = ch.points(jnp.zeros(3), c)
    lengths = np.asarray(c.blocks.L + 2 * c.blocks.L_rigid)
    np.testing.assert_allclose(np.asarray(tips)[:, 2], np.cumsum(lengths), rtol=1e-14)
    np.testing.assert_allclose(np.asarray(mids)[:, 2], np.cumsum(lengths) - lengths / 2, rtol=1e-14)


def test_constant_curvature_arc_closed_form():
    c = chain_of([4])
    th = 0.7
    tips, _, _ = ch.points(jnp.array([th]), c)
    Dm = float(c.blocks.L[0] + 2 * c.blocks.L_rigid[0] - c.blocks.h[0] * th)
    np.testing.assert_allclose(np.asarray(tips[0]), [Dm / th * (1 - np.cos(th)), 0, Dm / th * np.sin(th)], rtol=1e-13)


def test_planar_chain_stays_planar_and_matches_sum_of_angles():
    c = chain_of([63, 35, 4])
    r = solve_chain(c, jnp.asarray(1000.0), jnp.asarray(0.03))
    assert bool(r.converged) and bool(r.stable)
    tips, _, R = ch.points(r.x, c)
    assert np.max(np.abs(np.asarray(tips)[:, 1])) < 1e-15
    # the tip frame is rotated about y by the sum of the angles
    from softbot.models.kinematics import rot_y

    Rt = np.asarray(R[-1]) @ np.asarray(rot_y(r.x[-1]))
    total = float(jnp.sum(r.x))
    np.testing.assert_allclose(Rt, np.asarray(rot_y(jnp.asarray(total))), atol=1e-13)


def test_base_direction_symmetry_about_gravity():
    """Turning the first direction angle about the vertical rotates the whole solution about Z."""
    c0 = chain_of([43, 39, 15])
    a = 0.9
    c1 = chain_of([43, 39, 15], phi=[a, 0.0, 0.0])
    r0 = solve_chain(c0, jnp.asarray(2000.0), jnp.asarray(0.05))
    r1 = solve_chain(c1, jnp.asarray(2000.0), jnp.asarray(0.05))
    np.testing.assert_allclose(np.asarray(r0.x), np.asarray(r1.x), atol=1e-11)
    t0 = np.asarray(ch.points(r0.x, c0)[0][-1])
    t1 = np.asarray(ch.points(r1.x, c1)[0][-1])
    Rz = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
    np.testing.assert_allclose(t1, Rz @ t0, atol=1e-14)


def test_out_of_plane_chain_is_3d_and_energy_hessian_symmetric():
    c = chain_of([63, 43, 39, 22], phi=[0.0, np.pi / 2, 0.0, -np.pi / 3])
    r = solve_chain(c, jnp.asarray(1500.0), jnp.asarray(0.02))
    assert bool(r.converged) and bool(r.stable)
    tip = np.asarray(ch.points(r.x, c)[0][-1])
    assert abs(tip[1]) > 1e-3
    H = np.asarray(jax.hessian(ch.energy)(r.x, 1500.0, 0.02, jnp.zeros(3), c))
    np.testing.assert_allclose(H, H.T, rtol=1e-12, atol=1e-15)
    assert np.all(np.linalg.eigvalsh(H) > 0)


def test_chain_gradient_against_finite_differences():
    c = chain_of([63, 35, 4], phi=[0.0, 0.3, 0.0])
    th = jnp.array([0.3, 0.5, 0.4])
    f = jnp.array([0.01, -0.02, 0.03])
    g = np.asarray(jax.grad(ch.energy)(th, 2000.0, 0.05, f, c))
    e = 1e-6
    for i in range(3):
        d = jnp.zeros(3).at[i].set(e)
        fd = (ch.energy(th + d, 2000.0, 0.05, f, c) - ch.energy(th - d, 2000.0, 0.05, f, c)) / (2 * e)
        assert g[i] == pytest.approx(float(fd), rel=1e-6, abs=1e-12)


def test_tip_force_and_equivalent_weight_agree():
    """A tip load of weight W and a tip force (0, 0, −W) are the same thing."""
    c = chain_of([63, 35, 4])
    W = 0.1
    r1 = solve_chain(c, jnp.asarray(1000.0), jnp.asarray(W))
    r2 = solve_chain(c, jnp.asarray(1000.0), jnp.asarray(0.0), force=jnp.array([0.0, 0.0, -W]))
    np.testing.assert_allclose(np.asarray(r1.x), np.asarray(r2.x), atol=1e-11)


def test_sweep_chain_of_six():
    c = chain_of([63, 43, 39, 22, 15, 4])
    r = sweep_chain(c, np.linspace(0, 2.8e3, 5), 3e-3 * blk.G)
    assert r.valid.all() and r.theta.shape == (5, 6)
    tot = r.theta.sum(axis=1)
    assert np.all(np.diff(tot) < 0)  # voltage straightens the chain
