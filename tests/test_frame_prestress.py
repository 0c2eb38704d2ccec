"""Geometric stiffness: a pre-stressed pinned–pinned column against the closed form
f(P) = f₀ √(1 − P/P_cr) (the sine mode is exact for any axial force), and axial forces of a static state."""

from __future__ import annotations

import math

import numpy as np
import pytest

import softbot  # noqa: F401
from softbot.analyses.harmonic import static
from softbot.analyses.modes import modes
from softbot.analyses.prestress import axial_forces, with_prestress
from softbot.models.frame import FrameBuilder, Section

SEC = Section.rectangle(0.01, 0.005, 2.0e11, 0.3, 7800.0)
L = 1.0


def column(n: int = 16):
    fb = FrameBuilder()
    fb.node("A", 0.0, 0.0)
    fb.node("B", L, 0.0)
    fb.beam("A", "B", SEC, elements=n)
    fb.support("A", "x", "y")
    fb.support("B", "y")
    return fb.build()


def test_axial_forces_of_a_static_state() -> None:
    m = column()
    u = static(m, m.load({("B", "x"): -300.0})).u
    np.testing.assert_allclose(axial_forces(m, u), -300.0, rtol=1e-9)


@pytest.mark.parametrize("ratio", [-0.5, 0.3, 0.7, 0.95])
def test_column_frequency_under_axial_load(ratio: float) -> None:
    m = column()
    EI = SEC.E * SEC.I
    Pcr = math.pi**2 * EI / L**2
    f0 = modes(m, n=1).frequencies_hz[0]
    N = np.full(len(m.elements), -ratio * Pcr)  # compression for ratio > 0, tension for ratio < 0
    f = modes(with_prestress(m, N), n=1).frequencies_hz[0]
    # consistent K_G with 16 cubic elements: ~1e-5 relative, well inside 1e-3
    assert f == pytest.approx(f0 * math.sqrt(1.0 - ratio), rel=1e-3)
