"""The walking engine (softbot.analyses.walking) against the exact stick–slip engine, closed forms
(Den Hartog's friction-damped resonance, the weak-friction speed law), convergence and energy."""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import softbot  # noqa: F401  (x64)
import stickslip_examples as ex
from softbot.analyses import stickslip as ss
from softbot.analyses import walking as wk
from softbot.laws.friction import DirectionalFriction
from softbot.units import G


def _fr(sf, sb, kf, kb, n):
    return DirectionalFriction(*(jnp.full(n, v) for v in (sf, sb, kf, kb)))


@jax.jit
def _normal(t, p):
    return p


def linear_system(M, C, K, b, amp, omega, Wt, normal, fr, f0=None, Wn=None, drive=wk.Sine()):
    n = M.shape[0]
    nc = Wt.shape[0]
    return wk.WalkingSystem(
        M=jnp.asarray(M), C=jnp.asarray(C), K=jnp.asarray(K), f0=jnp.zeros(n) if f0 is None else jnp.asarray(f0),
        b=jnp.asarray(b), amplitude=jnp.asarray(amp), omega=jnp.asarray(omega),
        Wn=jnp.zeros((nc, n)) if Wn is None else jnp.asarray(Wn), Wt=jnp.asarray(Wt), gap0=jnp.zeros(nc),
        friction=fr, contact=wk.ImpactLaw(restitution=jnp.zeros(nc)), params=jnp.asarray(normal),
        drive=drive, prescribed=(True,) * nc, normal_force=_normal,
    )


TWO_FEET = dict(mb=0.01, mf=0.002, k=2000.0, c=0.2, u0=20e-6, N=0.03, f=150.0)


def two_feet_matrices(p=TWO_FEET):
    k, c = p["k"], p["c"]
    S = np.array([[2.0, -1, -1], [-1, 1, 0], [-1, 0, 1]])
    M = np.diag([p["mb"], p["mf"], p["mf"]])
    b = k * np.array([0.0, -1.0, 1.0])  # the drive lengthens the right spring and shortens the left
    Wt = np.array([[0.0, 1, 0], [0, 0, 1]])
    return M, c * S, k * S, b, Wt


@pytest.mark.parametrize("modal", [False, True])
def test_equals_exact_stickslip_engine_on_two_feet(modal):
    """With the same (symplectic) scheme the engine is the old exact engine, in physical or in modal
    coordinates (one rigid-body mode + two elastic modes: a complete basis)."""
    p = TWO_FEET
    fr_old = ex.friction(0.3, 0.9, 0.25, 0.8, n=2)
    omega = 2 * math.pi * p["f"]
    old = ex.two_feet((p["mb"], p["mf"]), p["u0"], omega, p["k"], p["c"], p["N"], fr_old)
    n_steps, cycles = 400, 6
    dt = 1.0 / (p["f"] * n_steps)
    _, saves = jax.jit(ss.simulate, static_argnums=(3, 4))(old, ss.init_fn(old, jnp.zeros(3)), dt, cycles, n_steps)
    x_old = np.asarray(saves.x)

    M, C, K, b, Wt = two_feet_matrices()
    Phi = np.eye(3)
    if modal:
        import scipy.linalg as sla

        _, Phi = sla.eigh(K, M)  # mass-normalised: one zero (rigid) and two elastic modes
        M, C, K, b, Wt = Phi.T @ M @ Phi, Phi.T @ C @ Phi, Phi.T @ K @ Phi, Phi.T @ b, Wt @ Phi
    sys_ = linear_system(M, C, K, b, p["u0"], omega, Wt, np.array([p["N"], p["N"]]), _fr(0.3, 0.9, 0.25, 0.8, 2))
    solver = wk.MoreauJean(steps_per_cycle=n_steps, scheme=wk.SymplecticEuler(), iterations=3)
    _, hist = jax.jit(wk.simulate, static_argnums=(2, 3, 4))(sys_, wk.init_fn(sys_, jnp.zeros(3)), solver, cycles, 1)
    x_new = np.asarray(hist.q) @ Phi.T
    assert np.max(np.abs(x_old[:, 1:] - x_new[:, 1:])) < 1e-9 * p["u0"]
    assert np.max(np.abs(x_old[-1] - x_old[0])) > 0.5 * p["u0"]  # it does walk


def test_rigid_body_only_equals_the_ratchet():
    """A single rigid-body mode (a block) with a frame force: the old engine's base ratchet."""
    m, A, f = 0.01, 1e-3, 50.0
    omega = 2 * math.pi * f
    fr_old = ex.friction(0.4, 50.0, 0.3, 50.0)
    old = ex.base_ratchet(m, A, omega, fr_old)
    n = 1000
    _, saves = jax.jit(ss.simulate, static_argnums=(3, 4))(old, ss.init_fn(old, jnp.zeros(1)), 1.0 / (f * n), 5, n)
    s = linear_system(np.array([[m]]), np.zeros((1, 1)), np.zeros((1, 1)), np.array([m * A * omega**2]), 1.0,
                      omega, np.array([[1.0]]), np.array([m * G]), _fr(0.4, 50.0, 0.3, 50.0, 1))
    solver = wk.MoreauJean(steps_per_cycle=n, scheme=wk.SymplecticEuler(), iterations=1)
    _, hist = wk.simulate(s, wk.init_fn(s, jnp.zeros(1)), solver, 5, 1)
    assert np.allclose(np.asarray(hist.q)[:, 0], np.asarray(saves.x)[:, 0], rtol=1e-10, atol=1e-15)
    exact, _, _ = ex.base_ratchet_closed_form(A, omega, 0.4, 0.3)
    assert np.diff(np.asarray(hist.q)[:, 0])[-1] == pytest.approx(exact, rel=5e-3)


def _oscillator(u, Q, F, theta_scheme=True, cycles=200, n=200):
    m, k = 0.01, 4000.0
    wn = math.sqrt(k / m)
    c = math.sqrt(k * m) / Q
    # base excitation through the spring: force k u sin(wt) on the mass
    s = linear_system(np.array([[m]]), np.array([[c]]), np.array([[k]]), np.array([k]), u, wn,
                      np.array([[1.0]]), np.array([F / 0.5]), _fr(0.5, 0.5, 0.5, 0.5, 1))
    solver = wk.MoreauJean(steps_per_cycle=n, iterations=1) if theta_scheme else wk.MoreauJean(
        steps_per_cycle=n, scheme=wk.SymplecticEuler(), iterations=1)
    s1, _ = wk.simulate(s, wk.init_fn(s, jnp.zeros(1)), solver, cycles)
    _, hist = wk.simulate(s, s1, solver, 4, n)
    x = np.asarray(hist.q)[:, 0]
    return 0.5 * (x.max() - x.min()), k


@pytest.mark.parametrize("Q", [10.0, 25.0])
def test_den_hartog_friction_damped_resonance(Q):
    """At resonance, energy balance of the continuous-slip solution: A = Q (u - 4F/(pi k))."""
    F = 0.02
    u = 4e-5
    A, k = _oscillator(u, Q, F)
    expect = Q * (u - 4 * F / (math.pi * k))
    assert A == pytest.approx(expect, rel=0.03)
    # below the static threshold (k u < F) the mass never moves: zero to round-off (no creep)
    A0, _ = _oscillator(0.5 * F / 4000.0, Q, F, cycles=20)
    assert A0 < 1e-12 * u


def test_weak_friction_speed_law():
    """A heavy body with a foot oscillating against it, weak friction: V = c w A with
    c = -cos(pi mu_b / (mu_f + mu_b))."""
    mb, mf, k = 1.0, 1e-3, 1e5  # foot mode at 1.6 kHz >> drive: the foot follows the drive
    f = 50.0
    omega = 2 * math.pi * f
    A = 50e-6
    muf, mub = 0.3, 0.9
    N = 1e-3
    M = np.diag([mb, mf])
    K = k * np.array([[1.0, -1], [-1, 1]])
    b = k * np.array([-1.0, 1.0])  # the foot's rest position relative to the body moves A sin wt
    C = 2 * 0.05 * math.sqrt(k * mf) * np.array([[1.0, -1], [-1, 1]])
    s = linear_system(M, C, K, b, A, omega, np.array([[0.0, 1.0]]), np.array([N]), _fr(muf, mub, muf, mub, 1))
    solver = wk.MoreauJean(steps_per_cycle=2000, iterations=1)
    s1, _ = wk.simulate(s, wk.init_fn(s, jnp.zeros(2)), solver, 30)
    s2, _ = wk.simulate(s, s1, solver, 10)
    V = float(s2.q[0] - s1.q[0]) / (10 / f)
    c = -math.cos(math.pi * mub / (muf + mub))
    assert c > 0
    # the body starts at rest and takes ~ mb A w / (mean friction) to reach V; start it there
    s0 = wk.init_fn(s, jnp.zeros(2), v0=jnp.array([c * omega * A, c * omega * A]))
    s1, _ = wk.simulate(s, s0, solver, 10)
    s2, _ = wk.simulate(s, s1, solver, 10)
    V = float(s2.q[0] - s1.q[0]) / (10 / f)
    assert V == pytest.approx(c * omega * A, rel=0.02)
    # and with equal friction the body stays put (symmetry)
    s = linear_system(M, C, K, b, A, omega, np.array([[0.0, 1.0]]), np.array([N]), _fr(0.6, 0.6, 0.6, 0.6, 1))
    s1, _ = wk.simulate(s, wk.init_fn(s, jnp.zeros(2)), solver, 10)
    assert abs(float(s1.q[0])) < 1e-3 * A


def test_energy_balance_and_first_order_convergence():
    """Drive work = change of energy + damping, friction and impact losses, to O(h)."""
    M, C, K, b, Wt = two_feet_matrices()
    p = TWO_FEET
    omega = 2 * math.pi * p["f"]
    res = []
    x_end = []
    for n in (200, 800, 3200):
        s = linear_system(M, C, K, b, p["u0"], omega, Wt, np.array([p["N"], p["N"]]), _fr(0.3, 0.9, 0.25, 0.8, 2))
        solver = wk.MoreauJean(steps_per_cycle=n, scheme=wk.SymplecticEuler(), iterations=3)
        s0 = wk.init_fn(s, jnp.zeros(3))
        s1, _ = wk.simulate(s, s0, solver, 8)
        e = float(wk.energy(s, s1) - wk.energy(s, s0))
        losses = float(s1.damping_loss + s1.friction_loss + s1.impact_loss)
        res.append(abs(e - float(s1.drive_work) + losses) / float(s1.drive_work))
        x_end.append(float(s1.q[0]))
    assert res[-1] < 0.02
    assert res[2] < res[1] < res[0]
    # cycle-end position converges at first order (Moreau's scheme with exact friction law)
    e1, e2 = abs(x_end[0] - x_end[2]), abs(x_end[1] - x_end[2])
    assert e2 < e1 / 2.5


def test_waveforms():
    ph = jnp.linspace(0.0, 2 * math.pi, 9)[:-1]
    assert np.allclose(wk.Sine()(ph), np.sin(ph))
    assert np.array_equal(np.asarray(wk.Square()(ph)), np.where(np.sin(ph) >= 0, 1.0, -1.0))
    assert np.array_equal(np.asarray(wk.OnOff()(ph)), np.where(np.sin(ph) >= 0, 1.0, 0.0))
    dea = np.asarray(wk.DeaSine()(ph))  # F ∝ V², V = (1 + sin)/2: between 0 and 1, mean 3/8
    assert dea.min() >= 0 and dea.max() == pytest.approx(1.0) and np.mean(dea) == pytest.approx(3 / 8)


def test_robot_file_words_name_engine_values():
    """The robot file's words (walk.waveform, walk.contact) become the engine's values, and a word
    the engine does not know is refused with the ones it does."""
    assert wk.waveform_of("dea_sine") == wk.DeaSine() and wk.waveform_of(wk.Square()) == wk.Square()
    assert set(wk.WAVEFORMS) == {"sine", "square", "onoff", "dea_sine"}
    with pytest.raises(ValueError, match="one of"):
        wk.waveform_of("triangle")
    law = wk.contact_law_of("compliant", jnp.zeros(2), jnp.full(2, 1e3))
    assert isinstance(law, wk.CompliantLaw) and float(law.stiffness[0]) == 1e3
    assert isinstance(wk.contact_law_of("impact", jnp.zeros(2)), wk.ImpactLaw)
    with pytest.raises(ValueError, match="one of"):
        wk.contact_law_of("sticky", jnp.zeros(2))
    with pytest.raises(TypeError):
        wk.WAVEFORMS["saw"] = wk.Sine()  # type: ignore[index]  (the registry is read-only)


@pytest.mark.parametrize("n", [1, 4, 30])
def test_spd_inverse_is_the_inverse_of_an_spd_matrix_like_the_step_matrix(n):
    """walking.spd_inverse (Gauss–Jordan, no pivoting, no LAPACK call) against NumPy's LU inverse, on
    M + θhC + θ²h²K-like matrices: a mass-like diagonal spread over two decades plus a stiff PSD part."""
    from softbot.analyses.walking import spd_inverse

    rng = np.random.default_rng(n)
    B = rng.normal(size=(n, n))
    A = np.diag(rng.uniform(1e-2, 1.0, n)) + 1e-3 * (B @ B.T)
    X = np.asarray(spd_inverse(jnp.asarray(A)))
    ref = np.linalg.inv(A)
    # inverses of the same matrix agree to a few ulps times its condition number
    assert np.abs(X - ref).max() <= 1e-13 * np.linalg.cond(A) * np.abs(ref).max()
    np.testing.assert_allclose(X @ A, np.eye(n), atol=1e-13 * np.linalg.cond(A))
