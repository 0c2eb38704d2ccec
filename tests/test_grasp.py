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


def test_paper_gripper_holds_with_identified_defaults_but_not_with_the_earlier_ones():
    """The paper's experiment picks up and holds the 8 g object (Section 4.3)."""
    from softbot.studies.papers.gripper_check import RAMP, paper_gripper

    r = grasp(paper_gripper(), RAMP)
    assert r.converged and not r.separated and r.reaches_required
    assert 1.05 < r.grasp_force / r.required_force < 1.3  # margin about +14 %: a close call, not a landslide
    old = grasp(paper_gripper({"t0": 50e-6, "h_c": 8e-3}), RAMP)
    assert old.converged and not old.reaches_required and old.grasp_force < 0.8 * old.required_force


def test_friction_threshold_and_base_gap_decide_the_grasp():
    from softbot.studies.papers.gripper_check import RAMP, _with, paper_gripper

    g = paper_gripper()
    r = grasp(g, RAMP)
    mu_min = g.object_mass * blk.G / (g.n_fingers * r.grasp_force)
    assert grasp(_with(g, friction=1.01 * mu_min), RAMP).reaches_required
    assert not grasp(_with(g, friction=0.99 * mu_min), RAMP).reaches_required
    # closer bases press harder; farther ones less (the face is met later on the ramp)
    f_near = grasp(_with(g, base_x=g.base_x - 1e-3), RAMP).grasp_force
    f_far = grasp(_with(g, base_x=g.base_x + 1e-3), RAMP).grasp_force
    assert f_near > r.grasp_force > f_far > 0


def test_bases_inside_the_reach_report_no_force_instead_of_failing():
    # bases 2 mm apart: the fingertips start deep inside the object; no constrained equilibrium exists
    g = paper_gripper(base_x=1e-3)
    r = grasp(g, np.linspace(0, 2.8e3, 8))
    assert not r.converged and not r.reaches_required and np.isnan(r.grasp_force)
