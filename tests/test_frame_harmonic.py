"""Harmonic response: static limit, modal vs direct solvers, loss factor and dashpot on a 1-DOF
resonance against closed forms, the square-wave harmonics, and v = δx·f."""

from __future__ import annotations

import math

import numpy as np
import pytest

import softbot  # noqa: F401
from softbot.analyses.harmonic import frequency_response, locomotion, square_wave_peak_to_peak, static
from softbot.errors import InputError
from softbot.laws.damping import ConstantTau, RateDependentTau, ViscousDashpot, sdof_amplitude
from softbot.models.frame import FrameBuilder, Section

SEC = Section.rectangle(0.02, 1.5e-3, 1.172e9, 0.32, 1050.0, loss_factor=0.04)


def sdof(k: float = 400.0, m: float = 0.01, eta: float = 0.0, damping=None):
    """One mass on a grounded spring in x (y held), with a loss factor carried by a stub beam."""
    fb = FrameBuilder()
    fb.node("m", 0.0, 0.0)
    fb.spring("m", None, k=k, direction="x", damping=damping)
    fb.spring("m", None, k=1e12, direction="y")
    fb.mass("m", m)
    model = fb.build()
    if eta:
        # the loss factor of the law K(1 + iη), here on the spring itself
        from dataclasses import replace

        model = replace(model, Klr=eta * model.Kr * (np.abs(np.diag(model.Kr))[:, None] < 1e6))
    return model


def cantilever(n: int = 10):
    fb = FrameBuilder()
    fb.node("A", 0.0, 0.0)
    fb.node("B", 0.1, 0.0)
    fb.beam("A", "B", SEC, elements=n)
    fb.support("A", "x", "y", "rotation")
    fb.mass("B", 2e-3)
    fb.spring("B", None, k=30.0, direction="x", damping=RateDependentTau(A=2.94, B=1.12))
    return fb.build()


def test_low_frequency_response_equals_static() -> None:
    m = cantilever()
    f = m.load({("B", "y"): 0.1, ("B", "x"): 0.05})
    u0 = static(m, f).u
    for method in ("modal", "direct"):
        r = frequency_response(m, np.array([1e-3]), f, method=method)
        # at 1 mHz inertia is ~1e-10 of stiffness; the loss factor adds iη: |u| = |u0|/|1 + iη|-ish
        np.testing.assert_allclose(
            np.abs(r.u[0, m.dof("B", "y")]), abs(u0[m.dof("B", "y")]) / abs(1 + 0.04j), rtol=1e-3
        )


def test_static_limit_without_damping_is_exact() -> None:
    fb = FrameBuilder()
    fb.node("A", 0.0, 0.0)
    fb.node("B", 0.1, 0.02)
    fb.beam("A", "B", Section.rectangle(0.02, 1.5e-3, 1.172e9, 0.32, 1050.0), elements=8)
    fb.support("A", "x", "y", "rotation")
    m = fb.build()
    f = m.load({("B", "y"): -0.2})
    u0 = static(m, f).u
    for method in ("modal", "direct"):
        r = frequency_response(m, np.array([0.0, 1e-4]), f, method=method)
        np.testing.assert_allclose(r.u[0].real, u0, rtol=1e-10, atol=1e-14)
        np.testing.assert_allclose(r.u[1].real, u0, rtol=1e-6, atol=1e-12)
    # cantilever tip deflection P L³/(3EI) along the member's normal (Euler–Bernoulli, exact for cubics)
    Lm = math.hypot(0.1, 0.02)
    EI = 1.172e9 * 0.02 * 1.5e-3**3 / 12
    n = np.array([-0.02, 0.1]) / Lm
    tip = np.array([m.value(u0, "B", "x"), m.value(u0, "B", "y")])
    assert tip @ n == pytest.approx(-0.2 * (0.1 / Lm) * Lm**3 / (3 * EI), rel=1e-3)


def test_modal_and_direct_solvers_agree() -> None:
    m = cantilever(12)
    f = m.load({("B", "y"): 0.1})
    freq = np.linspace(1.0, 200.0, 80)
    a = frequency_response(m, freq, f, method="modal", n_modes=12)
    b = frequency_response(m, freq, f, method="direct")
    dof = m.dof("B", "y")
    np.testing.assert_allclose(a.u[:, dof], b.u[:, dof], rtol=2e-3, atol=1e-9 * np.abs(b.u[:, dof]).max())


def test_loss_factor_limits_the_resonance_peak_to_one_over_eta() -> None:
    k, mass, eta = 400.0, 0.01, 0.05
    m = sdof(k, mass, eta)
    fn = math.sqrt(k / mass) / (2 * math.pi)
    f = m.load({("m", "x"): 1.0})
    freq = np.array([0.3 * fn, fn, 2.0 * fn])
    for method in ("modal", "direct"):
        r = frequency_response(m, freq, f, method=method)
        amp = np.abs(r.u[:, m.dof("m", "x")])
        np.testing.assert_allclose(amp, sdof_amplitude(k, mass, 2 * np.pi * freq, eta=eta), rtol=1e-9)
        assert amp[1] == pytest.approx(1.0 / (k * eta), rel=1e-9)  # the peak: static/η


@pytest.mark.parametrize(
    "law", [ViscousDashpot(c=0.8), ConstantTau(tau=2e-3), RateDependentTau(A=2.94, B=1.12)]
)
def test_dashpot_resonance_matches_closed_form(law) -> None:
    k, mass = 400.0, 0.01
    m = sdof(k, mass, damping=law)
    fn = math.sqrt(k / mass) / (2 * math.pi)
    freq = np.linspace(0.2 * fn, 3 * fn, 57)
    c = np.asarray(law.coefficient(freq, k))
    exact = sdof_amplitude(k, mass, 2 * np.pi * freq, c=c)
    for method in ("modal", "direct"):
        r = frequency_response(m, freq, m.load({("m", "x"): 1.0}), method=method)
        np.testing.assert_allclose(np.abs(r.u[:, m.dof("m", "x")]), exact, rtol=1e-9)
    # and damping lowers the peak: at resonance |u| = 1/(ω c) < the undamped infinity
    i = int(np.argmin(np.abs(freq - fn)))
    assert exact[i] < 1.0 / (2 * np.pi * freq[i] * c[i]) * 1.01


def test_kelvin_voigt_relaxation_time_law() -> None:
    law = RateDependentTau(A=2.94, B=1.12)
    assert float(law.tau(23.0)) == pytest.approx(2.94 * 23.0**-1.12, rel=1e-14)
    assert float(law.coefficient(23.0, 59.70)) == pytest.approx(59.70 * 2.94 * 23.0**-1.12, rel=1e-14)
    omega = RateDependentTau(A=2.94, B=1.12, rate_per_hz=2 * math.pi)
    assert float(omega.tau(1.0)) == pytest.approx(2.94 * (2 * math.pi) ** -1.12)


def _square_wave_exact_pp(k: float, mass: float, c: float, fd: float, n_t: int = 4000) -> float:
    """Peak-to-peak of the periodic steady state of m x'' + c x' + k x = F(t), F a 0/1 square wave,
    from the exact piecewise solution (matrix exponentials), no Fourier series involved."""
    from scipy.linalg import expm

    A = np.array([[0.0, 1.0], [-k / mass, -c / mass]])
    b = np.array([0.0, 1.0 / mass])
    T = 1.0 / fd
    ts = np.linspace(0.0, T / 2, n_t)

    def flow(t: float, force: float) -> tuple[np.ndarray, np.ndarray]:
        P = expm(A * t)
        return P, np.linalg.solve(A, (P - np.eye(2)) @ b) * force

    P1, q1 = flow(T / 2, 1.0)  # force on for the first half period
    P0, q0 = flow(T / 2, 0.0)
    z0 = np.linalg.solve(np.eye(2) - P0 @ P1, P0 @ q1 + q0)  # periodic: z0 = P0 (P1 z0 + q1) + q0
    z_half = P1 @ z0 + q1
    xs = [(flow(t, 1.0)[0] @ z0 + flow(t, 1.0)[1])[0] for t in ts]
    xs += [(flow(t, 0.0)[0] @ z_half + flow(t, 0.0)[1])[0] for t in ts]
    return float(max(xs) - min(xs))


@pytest.mark.parametrize("ratio", [0.2, 1.0 / 3.0, 0.8])
def test_square_wave_harmonics_match_the_exact_periodic_solution(ratio: float) -> None:
    k, mass, c = 400.0, 0.01, 0.5
    m = sdof(k, mass, damping=ViscousDashpot(c=c))
    fn = math.sqrt(k / mass) / (2 * math.pi)
    dof = m.dof("m", "x")
    pp = square_wave_peak_to_peak(
        m, np.array([ratio * fn]), m.load({("m", "x"): 1.0}), dof, n_harmonics=150, n_time=4000
    )
    exact = _square_wave_exact_pp(k, mass, c, ratio * fn, n_t=800)
    assert pp[0] == pytest.approx(exact, rel=5e-3)
    # a sine drive of the same 0 -> F swing misses the harmonics' contribution below resonance
    sine = float(sdof_amplitude(k, mass, 2 * np.pi * ratio * fn, c=c))
    if ratio < 0.5:
        assert pp[0] > 1.2 * sine


def test_locomotion_speed_is_stroke_times_frequency() -> None:
    k, mass = 400.0, 0.01
    m = sdof(k, mass, damping=ViscousDashpot(c=0.3))
    fn = math.sqrt(k / mass) / (2 * math.pi)
    freq = np.linspace(1.0, 3 * fn, 300)
    loc = locomotion(m, freq, m.load({("m", "x"): 1.0}), m.dof("m", "x"), static_stroke=1e-3)
    assert loc.force_n == pytest.approx(k * 1e-3, rel=1e-12)
    np.testing.assert_allclose(loc.speed_m_s, loc.displacement_m * freq, rtol=1e-14)
    exact = loc.force_n * sdof_amplitude(k, mass, 2 * np.pi * freq, c=0.3) * freq
    np.testing.assert_allclose(loc.speed_m_s, exact, rtol=1e-9)
    # v = δx f peaks slightly above the resonance (the paper's remark, sec. 3)
    assert fn < loc.peak_freq_hz < 1.1 * fn
    assert not loc.peak_at_edge


def test_bad_frequency_ranges() -> None:
    m = cantilever(4)
    f = m.load({("B", "y"): 1.0})
    with pytest.raises(InputError, match="empty"):
        frequency_response(m, np.array([]), f)
    with pytest.raises(InputError, match="0 Hz: a dashpot"):
        frequency_response(m, np.array([0.0, 1.0]), f)
