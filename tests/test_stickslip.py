"""The stick–slip engine against closed forms, symmetry, energy balance and an event-driven reference."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import softbot  # noqa: F401  (x64)
import stickslip_examples as ex
from softbot.analyses import stickslip as ss
from softbot.laws.friction import friction_impulse
from stickslip_reference import reference_simulate

SIM = jax.jit(ss.simulate, static_argnums=(3, 4))
M = 0.01
A = 1e-3
F = 50.0
W = 2 * np.pi * F


def run_base(fr, amplitude=A, n=2000, cycles=6):
    system = ex.base_ratchet(M, amplitude, W, fr)
    _, saves = SIM(system, ss.init_fn(system, jnp.zeros(1)), 1.0 / (F * n), cycles, n)
    return np.concatenate([[0.0], np.asarray(saves.x[:, 0])]), saves


@pytest.mark.parametrize("mu_s,mu_k", [(0.4, 0.4), (0.4, 0.3)])
def test_ratchet_slip_per_cycle_matches_closed_form_first_order(mu_s, mu_k):
    exact, _, _ = ex.base_ratchet_closed_form(A, W, mu_s, mu_k)
    errs = []
    for n in (500, 2000):
        s, _ = run_base(ex.friction(mu_s, 50.0, mu_k, 50.0), n=n)
        steps = np.diff(s)
        assert np.allclose(steps, steps[-1], rtol=1e-9)  # every cycle starts stuck: identical cycles
        errs.append(abs(steps[-1] - exact) / exact)
    assert errs[1] < 2e-3
    # first order in dt (ratio 4 expected for 4x refinement), unless already at round-off-like level
    assert errs[1] < errs[0] / 2.5 or errs[1] < 1e-5


def test_no_net_motion_with_equal_forward_and_backward_friction():
    s, saves = run_base(ex.friction(8.0, 8.0, 7.0, 7.0), cycles=12)
    steps = np.diff(s)
    slid = np.asarray(saves.slip_steps)[-1, 0]
    assert slid > 0  # it does slide, both ways
    assert np.max(np.abs(steps[4:])) < 1e-9 * A
    # and the asymmetric one does move forward
    s2, _ = run_base(ex.friction(8.0, 9.5, 7.0, 8.5), cycles=12)
    assert np.diff(s2)[-1] > 1e-2 * A


def test_permanent_stick_below_static_friction():
    # drive peak a = A w^2 = 98.7 m/s^2; static bound 11 g = 107.9 > a > kinetic bound 5 g
    s, saves = run_base(ex.friction(11.0, 11.0, 5.0, 5.0), cycles=4)
    assert np.all(s == 0.0)
    assert np.all(np.asarray(saves.stuck))
    assert int(np.asarray(saves.slip_steps)[-1, 0]) == 0
    # just above the static bound it slips
    s2, _ = run_base(ex.friction(9.0, 9.0, 5.0, 5.0), cycles=4)
    assert np.max(np.abs(s2)) > 0


def test_friction_law_holds_exactly_and_slides_kinetically():
    fr = ex.friction(0.5, 1.0, 0.4, 0.8)
    # stuck contact pushed forward by 0.49 N s / (N s normal): holds, velocity exactly 0
    p, v, st = friction_impulse(fr, jnp.array([0.49]), jnp.array([1.0]), jnp.array([1.0]), jnp.array([True]))
    assert float(v[0]) == 0.0 and bool(st[0]) and float(p[0]) == pytest.approx(-0.49)
    # pushed forward beyond the static bound: kinetic forward impulse
    p, v, st = friction_impulse(fr, jnp.array([0.6]), jnp.array([1.0]), jnp.array([1.0]), jnp.array([True]))
    assert float(p[0]) == pytest.approx(-0.4) and float(v[0]) == pytest.approx(0.2) and not bool(st[0])
    # pushed backward 0.9: held by the backward static bound 1.0
    p, v, st = friction_impulse(fr, jnp.array([-0.9]), jnp.array([1.0]), jnp.array([1.0]), jnp.array([True]))
    assert float(v[0]) == 0.0 and float(p[0]) == pytest.approx(0.9)
    # sliding backward at 0.9: kinetic 0.8 cannot stop it
    p, v, st = friction_impulse(fr, jnp.array([-0.9]), jnp.array([1.0]), jnp.array([1.0]), jnp.array([False]))
    assert float(v[0]) == pytest.approx(-0.1)


def _spring_drive_energy(n):
    """Block on a spring whose far end moves as A sin wt; friction asymmetric; one cycle in steady state."""
    k = 400.0
    from softbot.pytree import pytree_dataclass

    @pytree_dataclass
    class P:
        k: object

    def force(t, x, v, p):
        return jnp.stack([p.k * (A * jnp.sin(W * t) - x[0])])

    def normal(t, x, v, p):
        return jnp.stack([M * ex.G])

    system = ss.ContactSystem(
        mass=jnp.array([M]), friction=ex.friction(0.3, 0.9, 0.2, 0.7), params=P(jnp.asarray(k)),
        force=force, tangent_dof=(0,), normal_dof=(-1,), normal_force=normal,
    )
    dt = 1.0 / (F * n)
    state = ss.init_fn(system, jnp.zeros(1))
    state, _ = SIM(system, state, dt, 3, n)  # transient
    d0 = float(state.dissipated)
    final, ts, xs = jax.jit(ss.simulate_dense, static_argnums=(3,))(system, state, dt, n)
    t = np.concatenate([[float(state.t)], np.asarray(ts)])
    x = np.concatenate([[float(state.x[0])], np.asarray(xs[:, 0])])
    v = np.concatenate([[float(state.v[0])], np.diff(x) / dt])
    xb, vb = A * np.sin(W * t), A * W * np.cos(W * t)
    fspring = k * (xb - x)
    drive_work = np.trapezoid(fspring * vb, t)
    energy = 0.5 * M * v**2 + 0.5 * k * (xb - x) ** 2
    lost = float(final.dissipated) - d0
    assert lost > 0.1 * drive_work  # friction matters in this case
    return abs(drive_work - (energy[-1] - energy[0]) - lost) / drive_work


def test_energy_balance_over_a_cycle_converges():
    e1 = _spring_drive_energy(1000)
    e2 = _spring_drive_energy(4000)
    assert e2 < 5e-3
    assert e2 < e1 / 2.5


def test_agrees_with_event_driven_solve_ivp_reference():
    f = 240.0
    w = 2 * np.pi * f
    mu = (0.6249, 2.05, 0.6249, 2.05)
    args = dict(stroke=20e-6, omega=w, stiffness=2000.0, damping=0.05, normal=0.025)
    force, normal = ex.two_feet_numpy(**args)
    t_eval = np.arange(13) / f
    ref = reference_simulate(
        np.array([5e-3, 5e-4, 5e-4]), force, normal, mu, (1, 2), np.zeros(3), np.zeros(3), t_eval
    )
    assert ref.events > 20  # it is a real stick–slip case
    errs = []
    for n in (1000, 4000):
        system = ex.two_feet((5e-3, 5e-4), fr=ex.friction(*mu, n=2), **args)
        _, saves = SIM(system, ss.init_fn(system, jnp.zeros(3)), 1.0 / (f * n), 12, n)
        body = np.asarray(saves.x[:, 0])
        errs.append(np.max(np.abs(body - ref.x[1:, 0])) / abs(ref.x[-1, 0]))
    assert errs[1] < 5e-3
    assert errs[1] < errs[0] / 2.5


def test_ground_contact_lift_off_and_touch_down():
    """A block on a vertical spring to a shaken point: it leaves the ground when the shake exceeds g."""
    from softbot.pytree import pytree_dataclass

    @pytree_dataclass
    class P:
        amp: object

    k, mb, mf = 1e4, 0.01, 1e-3

    def force(t, x, v, p):
        # x = [foot height, foot horizontal, body height above its rest]; body driven through spring
        y0 = p.amp * jnp.sin(W * t)
        fs = k * (x[2] - x[0] - y0)
        return jnp.stack([fs - mf * ex.G, 0.0 * x[1], -fs - mb * ex.G])

    def run(amp):
        system = ss.ContactSystem(
            mass=jnp.array([mf, mf, mb]), friction=ex.friction(0.5, 0.5, 0.5, 0.5),
            params=P(jnp.asarray(amp)),
            force=force, tangent_dof=(1,), normal_dof=(0,),
        )
        x0 = jnp.array([0.0, 0.0, -mb * ex.G / k])
        final, saves = SIM(system, ss.init_fn(system, x0), 1.0 / (F * 2000), 6, 2000)
        return final

    low = run(1e-6)
    assert int(low.airborne_steps[0]) == 0
    high = run(3e-4)
    assert int(high.airborne_steps[0]) > 0
    assert float(high.x[0]) >= 0.0


def test_vmap_over_frequencies_matches_single_runs():
    freqs = jnp.array([40.0, 50.0, 60.0])
    fr = ex.friction(0.4, 50.0, 0.3, 50.0)
    n = 1000

    def one(f):
        system = ex.base_ratchet(M, A, 2 * jnp.pi * f, fr)
        final, _ = ss.simulate(system, ss.init_fn(system, jnp.zeros(1)), 1.0 / (f * n), 3, n)
        return final.x[0]

    batched = np.asarray(jax.jit(jax.vmap(one))(freqs))
    single = np.array([float(jax.jit(one)(f)) for f in freqs])
    assert np.allclose(batched, single, rtol=1e-12, atol=0)
    assert batched[0] < batched[1] < batched[2]
