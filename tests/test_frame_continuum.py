"""Independent cross-check: the sinusoidal arch's first frequencies from softbot's frame elements
against a 2-D plane-stress continuum model of the same beam, built here with scikit-fem (biquadratic
quadrilaterals, 3 through the 1.5 mm thickness). Tolerance 3 % (issue)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

import softbot  # noqa: F401
from softbot.analyses.modes import modes
from softbot.components.curves import ArchCurve
from softbot.models.frame import FrameBuilder, Section

skfem = pytest.importorskip("skfem")

E, NU, RHO, T, B, SPAN, RISE = 1.172e9, 0.32, 1050.0, 1.5e-3, 0.020, 0.110, 0.025
K_DEA = 29.85


def continuum(supports: str, ns: int = 200, nt: int = 3, n: int = 3) -> np.ndarray:
    from skfem import Basis, BilinearForm, ElementQuad2, ElementVector, MeshQuad, asm
    from skfem.helpers import dot
    from skfem.models.elasticity import lame_parameters, linear_elasticity

    c = ArchCurve("sinusoidal arch", -SPAN / 2, 0.0, SPAN, RISE)
    m0 = MeshQuad.init_tensor(np.linspace(0, 1, ns + 1), np.linspace(-0.5, 0.5, nt + 1))
    xi, eta = m0.p
    x = c.x_at_arc(xi * c.length)
    sl = c.slope(x)
    nrm = np.sqrt(1 + sl**2)
    mesh = MeshQuad(np.vstack([x - eta * T * sl / nrm, c.y(x) + eta * T / nrm]), m0.t)
    basis = Basis(mesh, ElementVector(ElementQuad2()))
    lam, mu = lame_parameters(E, NU)
    lam_ps = 2 * lam * mu / (lam + 2 * mu)  # plane stress
    K = asm(linear_elasticity(lam_ps, mu), basis) * B
    M = asm(BilinearForm(lambda u, v, w: RHO * dot(u, v)), basis) * B
    locs = basis.doflocs
    if supports == "clamped":
        fixed = basis.get_dofs(lambda X: np.abs(X[0]) > SPAN / 2 - 1e-4).all()
    else:  # the paper's scheme: rollers at the feet' centre lines, crown held in x, DEA spring k
        ux = np.arange(0, basis.N, 2)
        uy = np.arange(1, basis.N, 2)

        def nearest(dofs: np.ndarray, px: float, py: float) -> int:
            d = (locs[0, dofs] - px) ** 2 + (locs[1, dofs] - py) ** 2
            return int(dofs[np.argmin(d)])

        assert np.allclose(locs[:, ux], locs[:, uy])  # u and v of a node are neighbours
        dL, dR = nearest(uy, -SPAN / 2, 0.0), nearest(uy, SPAN / 2, 0.0)
        fx = nearest(ux, 0.0, RISE)
        fixed = np.array([dL, dR, fx])
        a, b = nearest(ux, -SPAN / 2, 0.0), nearest(ux, SPAN / 2, 0.0)
        spring = sp.coo_matrix(
            (K_DEA * np.array([1.0, -1.0, -1.0, 1.0]), ([a, a, b, b], [a, b, a, b])), shape=K.shape
        )
        K = K + spring
    free = np.setdiff1d(np.arange(basis.N), fixed)
    Kc, Mc = K[free][:, free].tocsc(), M[free][:, free].tocsc()
    w = spla.eigsh(Kc, k=n, M=Mc, sigma=0.0, which="LM", return_eigenvectors=False)
    return np.sort(np.sqrt(w)) / (2 * np.pi)


def frame(supports: str, theory: str, n_el: int = 60, n: int = 3) -> np.ndarray:
    fb = FrameBuilder()
    fb.curve("arch", "sinusoidal arch", (-SPAN / 2, 0.0), SPAN, RISE)
    fb.node("D", -SPAN / 2, 0.0)
    fb.node_on("F", "arch", x=0.0)
    fb.node("D2", SPAN / 2, 0.0)
    sec = Section.rectangle(B, T, E, NU, RHO)
    fb.beam("D", "F", sec, elements=n_el // 2, along="arch", theory=theory)
    fb.beam("F", "D2", sec, elements=n_el // 2, along="arch", theory=theory)
    if supports == "clamped":
        fb.support("D", "x", "y", "rotation")
        fb.support("D2", "x", "y", "rotation")
    else:
        fb.support("D", "y")
        fb.support("D2", "y")
        fb.support("F", "x")
        fb.spring("D", "D2", k=K_DEA)
    return modes(fb.build(), n=n).frequencies_hz


@pytest.mark.parametrize("supports", ["clamped", "paper"])
@pytest.mark.parametrize("theory", ["euler_bernoulli", "timoshenko"])
def test_arch_frequencies_match_plane_stress_continuum(supports: str, theory: str) -> None:
    ref = _reference(supports)
    f = frame(supports, theory)
    np.testing.assert_allclose(f, ref, rtol=0.03)


_CACHE: dict[str, np.ndarray] = {}


def _reference(supports: str) -> np.ndarray:
    if supports not in _CACHE:
        _CACHE[supports] = continuum(supports)
    return _CACHE[supports]
