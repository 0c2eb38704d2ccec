"""Frame FEM against closed forms: beam eigenvalues with their convergence rate, element energies,
Timoshenko theory, spring-mass systems, rigid members and symmetry classification."""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.linalg import null_space

import softbot  # noqa: F401  (x64)
from softbot.analyses.modes import MechanismError, modes
from softbot.components.beam import element_matrices, kinetic_energy, strain_energy
from softbot.errors import InputError
from softbot.models.frame import FrameBuilder, Section

E, RHO, B, T, L = 2.0e11, 7800.0, 0.01, 0.005, 1.0
SEC = Section.rectangle(B, T, E, 0.3, RHO)
EI, MU = E * B * T**3 / 12, RHO * B * T

# βL of the first three bending modes (Euler–Bernoulli): standard tables (e.g. Blevins, Table 8-1).
BETA_L = {
    "cantilever": (1.8751040687, 4.6940911330, 7.8547574382),
    "clamped-clamped": (4.7300407449, 7.8532046241, 10.9956078380),
    "pinned-pinned": (math.pi, 2 * math.pi, 3 * math.pi),
}


def straight_beam(bc: str, n: int, theory: str = "euler_bernoulli", sec: Section = SEC, length: float = L):
    fb = FrameBuilder()
    fb.node("A", 0.0, 0.0)
    fb.node("B", length, 0.0)
    fb.beam("A", "B", sec, elements=n, theory=theory)
    if bc == "cantilever":
        fb.support("A", "x", "y", "rotation")
    elif bc == "clamped-clamped":
        fb.support("A", "x", "y", "rotation")
        fb.support("B", "x", "y", "rotation")
    else:
        fb.support("A", "x", "y")
        fb.support("B", "y")
    return fb.build()


def bending_frequencies(model, k: int = 3) -> np.ndarray:
    """The lowest k bending frequencies (axial modes of these beams are far above)."""
    return modes(model, n=k).frequencies_hz


@pytest.mark.parametrize("bc", list(BETA_L))
def test_beam_eigenvalues_and_convergence_rate(bc: str) -> None:
    exact = np.array([bl**2 / (2 * np.pi) * np.sqrt(EI / (MU * L**4)) for bl in BETA_L[bc]])
    errs = []
    for n in (4, 8, 16):
        f = bending_frequencies(straight_beam(bc, n))
        errs.append(np.abs(f / exact - 1))
    errs = np.array(errs)
    # cubic Hermite elements: eigenvalue error O(h^4), so halving h divides it by ~16
    rate = np.log2(errs[0, 0] / errs[1, 0]), np.log2(errs[1, 0] / errs[2, 0])
    assert min(rate) > 3.7, rate
    assert np.all(errs[2] < 2e-4), errs[2]  # 16 elements: all three modes within 0.02 %


def test_element_matrices_are_the_hessians_of_the_energies() -> None:
    rng = np.random.default_rng(0)
    Ls, EA, EIv, phi, rA, rI = 0.3, 2.0, 3.0, 0.4, 5.0, 0.7
    K, M = element_matrices(
        np.array([Ls]), np.array([EA]), np.array([EIv]), np.array([phi]), np.array([rA]), np.array([rI])
    )
    for _ in range(3):
        q = rng.normal(size=6)
        assert 0.5 * q @ K[0] @ q == pytest.approx(
            float(strain_energy(jnp.asarray(q), Ls, EA, EIv, phi)), rel=1e-12
        )
        assert 0.5 * q @ M[0] @ q == pytest.approx(
            float(kinetic_energy(jnp.asarray(q), Ls, rA, rI, phi)), rel=1e-12
        )
        # the force is the gradient of the energy: K q against central finite differences
        g = np.array(jax.grad(strain_energy)(jnp.asarray(q), Ls, EA, EIv, phi))
        h = 1e-6
        fd = np.array(
            [
                (
                    float(strain_energy(jnp.asarray(q + h * e), Ls, EA, EIv, phi))
                    - float(strain_energy(jnp.asarray(q - h * e), Ls, EA, EIv, phi))
                )
                / (2 * h)
                for e in np.eye(6)
            ]
        )
        np.testing.assert_allclose(K[0] @ q, g, rtol=1e-12)
        np.testing.assert_allclose(fd, g, rtol=1e-7, atol=1e-9)


def test_euler_bernoulli_element_is_the_classic_one() -> None:
    Ls, EIv, rA = 2.0, 5.0, 7.0
    K, M = element_matrices(
        np.array([Ls]), np.array([3.0]), np.array([EIv]), np.array([0.0]), np.array([rA]), np.array([0.0])
    )
    Lc = Ls
    kb = (
        EIv
        / Lc**3
        * np.array(
            [
                [12, 6 * Lc, -12, 6 * Lc],
                [6 * Lc, 4 * Lc**2, -6 * Lc, 2 * Lc**2],
                [-12, -6 * Lc, 12, -6 * Lc],
                [6 * Lc, 2 * Lc**2, -6 * Lc, 4 * Lc**2],
            ]
        )
    )
    mb = (
        rA
        * Lc
        / 420
        * np.array(
            [
                [156, 22 * Lc, 54, -13 * Lc],
                [22 * Lc, 4 * Lc**2, 13 * Lc, -3 * Lc**2],
                [54, 13 * Lc, 156, -22 * Lc],
                [-13 * Lc, -3 * Lc**2, -22 * Lc, 4 * Lc**2],
            ]
        )
    )
    idx = [1, 2, 4, 5]
    np.testing.assert_allclose(K[0][np.ix_(idx, idx)], kb, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(M[0][np.ix_(idx, idx)], mb, rtol=1e-12, atol=1e-12)
    assert K[0][0, 0] == pytest.approx(3.0 / Lc)


def timoshenko_pinned(n_mode: int, sec: Section, length: float) -> float:
    """Exact Timoshenko frequency of a simply supported beam (shear + rotary inertia), in Hz."""
    k = n_mode * math.pi / length
    kGA = sec.shear_coefficient * sec.G * sec.A
    EIv, rA, rI = sec.E * sec.I, sec.rho * sec.A, sec.rho * sec.I
    # rI rA/kGA ω⁴ − (rA + rI k² + EI k² rA / kGA) ω² + EI k⁴ = 0  (lowest root)
    a = rI * rA / kGA
    b = -(rA + rI * k**2 + EIv * k**2 * rA / kGA)
    c = EIv * k**4
    w2 = (-b - math.sqrt(b * b - 4 * a * c)) / (2 * a)
    return math.sqrt(w2) / (2 * math.pi)


def test_timoshenko_thick_beam_against_exact_theory() -> None:
    thick = Section.rectangle(0.05, 0.1, E, 0.3, RHO)  # L/t = 5: shear matters (~10 %)
    f = bending_frequencies(straight_beam("pinned-pinned", 32, "timoshenko", thick, 0.5), 3)
    exact = np.array([timoshenko_pinned(m, thick, 0.5) for m in (1, 2)])
    eb = np.array(
        [
            (m * math.pi) ** 2 / (2 * math.pi) * math.sqrt(thick.E * thick.I / (thick.rho * thick.A * 0.5**4))
            for m in (1, 2)
        ]
    )
    bend = f[np.argsort(np.abs(f[:, None] - exact[None, :]).min(axis=1))[:2]]
    bend = np.sort(bend)
    np.testing.assert_allclose(bend, exact, rtol=2e-3)
    assert np.all(bend < 0.95 * eb)  # and clearly below Euler–Bernoulli


def test_timoshenko_tends_to_euler_bernoulli_for_slender_beams() -> None:
    fe = bending_frequencies(straight_beam("cantilever", 16))
    ft = bending_frequencies(straight_beam("cantilever", 16, "timoshenko"))
    # L/t = 200: shear and rotary inertia lower f by ~(βL)²(t/L)²/12·(1 + E/κG), ≲ 5e-4 up to mode 3
    np.testing.assert_allclose(ft, fe, rtol=1e-3)
    assert ft[0] / fe[0] - 1 > -5e-5
    assert np.all(ft < fe)


def test_single_spring_mass() -> None:
    fb = FrameBuilder()
    fb.node("m", 0.0, 0.0)
    fb.spring("m", None, k=100.0, direction="x")
    fb.spring("m", None, k=1.0e9, direction="y")  # hold y (the frame has 2-D nodes)
    fb.mass("m", 0.2)
    r = modes(fb.build(), n=1)
    assert r.frequencies_hz[0] == pytest.approx(math.sqrt(100.0 / 0.2) / (2 * math.pi), rel=1e-12)


def test_axial_spring_chain_closed_form() -> None:
    fb = FrameBuilder()
    fb.node("g", 0.0, 0.0)
    fb.node("a", 0.3, 0.4)
    fb.node("b", 0.6, 0.8)
    fb.support("g", "x", "y")
    fb.mass("a", 0.5)
    fb.mass("b", 0.5)
    fb.spring("g", "a", k=200.0)
    fb.spring("a", "b", k=200.0)
    for node in ("a", "b"):  # an isotropic 1 N/m restraint at each mass (x and y springs)
        fb.spring(node, None, k=1.0, direction="x")
        fb.spring(node, None, k=1.0, direction="y")
    model = fb.build()
    r = modes(model, n=4)
    # axial chain k[[2,-1],[-1,1]] has eigenvalues k(3 ∓ √5)/2; the restraint adds 1 N/m to every mode
    w_axial = np.sqrt((200.0 * np.array([(3 - math.sqrt(5)) / 2, (3 + math.sqrt(5)) / 2]) + 1.0) / 0.5)
    w_trans = math.sqrt(1.0 / 0.5)
    np.testing.assert_allclose(np.sort(r.omega), np.sort(np.r_[w_trans, w_trans, w_axial]), rtol=1e-9)


def test_rigid_member_pendulum_on_rotational_spring() -> None:
    """A rigid bar (mass per length μ, length a) pinned at O, held by a rotational spring k_θ:
    ω² = k_θ / (μ a³ / 3)."""
    mu, a, kt = 0.3, 0.2, 0.05
    fb = FrameBuilder()
    fb.node("O", 0.0, 0.0)
    fb.node("P", a * 0.6, a * 0.8)
    fb.support("O", "x", "y")
    fb.rigid("O", "P", mass_per_length=mu)
    fb.spring("O", None, k=kt, direction="rotation")
    r = modes(fb.build(), n=1)
    assert r.omega[0] ** 2 == pytest.approx(kt / (mu * a**3 / 3), rel=1e-12)


def test_portal_frame_modes_are_classified_by_symmetry() -> None:
    fb = FrameBuilder()
    for name, x, y in (("A", 0, 0), ("B", 0, 1), ("C", 1, 1), ("D", 1, 0)):
        fb.node(name, x, y)
    for a, b in (("A", "B"), ("B", "C"), ("C", "D")):
        fb.beam(a, b, SEC, elements=6)
    fb.support("A", "x", "y", "rotation")
    fb.support("D", "x", "y", "rotation")
    fb.symmetry(x=0.5)
    r = modes(fb.build(), n=4)
    # the sway mode of a portal frame is antisymmetric and comes first
    assert r.symmetry[0] == "antisymmetric"
    assert set(r.symmetry) <= {"symmetric", "antisymmetric"}
    assert "symmetric" in r.symmetry
    assert np.all(np.abs(np.abs(r.symmetry_score) - 1) < 1e-8)
    assert r.converged


def test_half_model_with_imposed_symmetry_matches_full_model() -> None:
    full = modes(straight_beam("clamped-clamped", 16), n=4)
    fb = FrameBuilder()
    fb.node("A", 0.0, 0.0)
    fb.node("M", 0.5, 0.0)
    fb.beam("A", "M", SEC, elements=8)
    fb.support("A", "x", "y", "rotation")
    fb.symmetry(x=0.5, impose="symmetric")
    half_s = modes(fb.build(), n=2)
    fb2 = FrameBuilder()
    fb2.node("A", 0.0, 0.0)
    fb2.node("M", 0.5, 0.0)
    fb2.beam("A", "M", SEC, elements=8)
    fb2.support("A", "x", "y", "rotation")
    fb2.symmetry(x=0.5, impose="antisymmetric")
    half_a = modes(fb2.build(), n=1)
    assert half_s.frequencies_hz[0] == pytest.approx(full.frequencies_hz[0], rel=1e-10)
    assert half_a.frequencies_hz[0] == pytest.approx(full.frequencies_hz[1], rel=1e-10)
    assert full.symmetry[:2] == (None, None)


def test_sparse_and_dense_eigensolvers_agree() -> None:
    m = straight_beam("cantilever", 120)
    d = modes(m, n=5, method="dense")
    s = modes(m, n=5, method="sparse")
    np.testing.assert_allclose(s.frequencies_hz, d.frequencies_hz, rtol=1e-8)
    assert "ARPACK" in s.method and "eigh" in d.method


def test_mechanism_and_bad_parts_are_reported() -> None:
    fb = FrameBuilder()
    fb.node("A", 0.0, 0.0)
    fb.node("B", 1.0, 0.0)
    fb.beam("A", "B", SEC, elements=4)
    fb.support("A", "y")  # free to slide and rotate
    with pytest.raises(MechanismError, match="mechanism"):
        modes(fb.build(), n=2)
    fb = FrameBuilder()
    fb.node("A", 0.0, 0.0)
    with pytest.raises(InputError, match="does not exist"):
        fb.beam("A", "Z", SEC)
        fb.build()
    with pytest.raises(InputError, match="negative"):
        fb.mass("A", -1.0)
    with pytest.raises(InputError, match="positive"):
        fb.spring("A", None, k=0.0, direction="x")


def test_free_frame_has_exactly_three_rigid_body_modes() -> None:
    """Invariants of assembly: K, M symmetric; M positive definite; an unsupported planar frame (curved
    and straight members, springs between its nodes) stores no energy in the 3 rigid-body motions."""
    fb = FrameBuilder()
    fb.curve("arch", "sinusoidal arch", (-0.05, 0.0), 0.1, 0.03)
    fb.node("D", -0.05, 0.0)
    fb.node("D2", 0.05, 0.0)
    fb.node("B", -0.06, -0.01)
    fb.beam("D", "D2", SEC, elements=10, along="arch")
    fb.beam("B", "D", SEC, elements=2, theory="timoshenko")
    fb.spring("D", "D2", k=50.0)
    fb.mass("B", 1e-3, inertia=1e-8)
    m = fb.build()
    K, M = m.K.toarray(), m.M.toarray()
    np.testing.assert_allclose(K, K.T, atol=1e-9 * np.abs(K).max())
    np.testing.assert_allclose(M, M.T, atol=1e-12 * np.abs(M).max())
    assert np.linalg.eigvalsh(M).min() > 0
    xy = m.xy
    rigid = np.zeros((3, m.n_dof))
    rigid[0, 0::3] = 1.0
    rigid[1, 1::3] = 1.0
    rigid[2, 0::3], rigid[2, 1::3], rigid[2, 2::3] = -xy[:, 1], xy[:, 0], 1.0  # small rotation about O
    assert np.abs(rigid @ K @ rigid.T).max() < 1e-9 * np.abs(K).max()
    w = np.linalg.eigvalsh(
        np.linalg.solve(np.linalg.cholesky(M), np.linalg.solve(np.linalg.cholesky(M), K).T)
    )
    assert np.sum(np.abs(w) < 1e-8 * w.max()) == 3


def test_element_invariants_for_random_sections() -> None:
    """For any length and section: K is symmetric positive semi-definite with exactly the 3 planar
    rigid-body motions in its null space, M is positive definite, and shear flexibility (Φ > 0) only
    softens the element (energy of every deformation ≤ the Euler–Bernoulli one)."""
    from hypothesis import given, settings
    from hypothesis import strategies as st

    @settings(max_examples=25, deadline=None)
    @given(
        L=st.floats(1e-3, 1.0),
        EA=st.floats(1e2, 1e8),
        EI=st.floats(1e-4, 1e2),
        phi=st.floats(1e-3, 5.0),
        seed=st.integers(0, 2**31 - 1),
    )
    def check(L: float, EA: float, EI: float, phi: float, seed: int) -> None:
        K, M = element_matrices(
            np.array([L, L]),
            np.array([EA, EA]),
            np.array([EI, EI]),
            np.array([0.0, phi]),
            np.array([1.0, 1.0]),
            np.array([1e-3, 1e-3]),
        )
        for k in K:
            np.testing.assert_allclose(k, k.T, rtol=1e-10, atol=1e-12 * np.abs(k).max())
        rigid = np.array([[1, 0, 0, 1, 0, 0], [0, 1, 0, 0, 1, 0], [0, 0, 1, 0, L, 1]], dtype=float)
        for k in K:
            assert np.abs(rigid @ k @ rigid.T).max() <= 1e-9 * np.abs(k).max()
            # positive definite on the complement of the rigid motions (Cholesky succeeds)
            Q = null_space(rigid)
            np.linalg.cholesky(Q.T @ k @ Q)
        assert np.linalg.eigvalsh(M[0]).min() > 0
        q = np.random.default_rng(seed).normal(size=6)
        assert q @ K[1] @ q <= q @ K[0] @ q * (1 + 1e-9)

    check()
