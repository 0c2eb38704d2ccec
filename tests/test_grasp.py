import jax.numpy as jnp
import numpy as np
import pytest

from softbot.analyses.bending import solve_chain
from softbot.analyses.grasp import auto_base_x, grasp
from softbot.components import dea_block as blk
from softbot.models import chain as ch
from softbot.models.designs import design
from softbot.models.gripper import Gripper, finger_frame, make_finger, required_force, tip_world


def paper_gripper(base_x=None, mass=8e-3, mu=0.5):
    D, L, lam = design(36)
    p = blk.make_block({"D": D, "L": L, "lambda1": lam})
    beta = np.radians(45)
    finger = make_finger([p, p], beta)
    if base_x is None:
        base_x = auto_base_x(finger, beta, 2.8e3, 10e-3)
    return Gripper(finger=finger, n_fingers=2, base_angle=beta, base_x=base_x, object_half_width=10e-3,
                   object_mass=mass, friction=mu)


def test_required_force_eq44():
    g = paper_gripper(base_x=0.02)
    assert required_force(g) == pytest.approx(8e-3 * blk.G / (2 * 0.5))


def test_grasp_force_rises_after_touch_and_is_a_true_contact_force():
    g = paper_gripper()
    v = np.linspace(0, 2.8e3, 29)
    r = grasp(g, v)
    assert r.converged and r.touch_voltage is not None and 0 < r.touch_voltage < 2.8e3
    assert not r.in_contact[v < r.touch_voltage].any() and r.in_contact[v > r.touch_voltage].all()
    f = r.normal_force[r.in_contact]
    assert np.all(f > 0) and np.all(np.diff(f) > 0)
    assert r.grasp_force == pytest.approx(f[-1])
    # independent check: the free finger loaded at its tip by the contact force found ends exactly at
    # the contact point (tip force in the finger frame = R^T (Fx, 0, Fz))
    R = finger_frame(g.base_angle)
    F_world = np.array([r.normal_force[-1], 0.0, r.tangential_force[-1]])
    F_finger = R.T @ F_world
    sol = solve_chain(g.finger, jnp.asarray(2.8e3), jnp.asarray(0.0), force=jnp.asarray(F_finger),
                      theta0=jnp.asarray(r.theta[-1]))
    assert bool(sol.converged and sol.stable)
    np.testing.assert_allclose(np.asarray(tip_world(sol.x, g)), r.tip[-1], atol=1e-9)


def test_no_contact_means_zero_force_and_no_grasp():
    g = paper_gripper(base_x=0.05)
    r = grasp(g, np.linspace(0, 2.8e3, 8))
    assert r.touch_voltage is None and r.grasp_force == 0.0 and not r.reaches_required
    assert not r.in_contact.any()


def test_light_object_is_held_heavy_is_not():
    g_light = paper_gripper(mass=1e-3)
    g_heavy = paper_gripper(mass=100e-3)
    v = np.linspace(0, 2.8e3, 15)
    assert grasp(g_light, v).reaches_required
    assert not grasp(g_heavy, v).reaches_required
    assert ch is not None
