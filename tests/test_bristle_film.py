"""The bristle robot's DEA from a fitted law (issue 22): the small-amplitude dynamic modulus about a
relaxed pre-stretch, its limits, and the flag on the drive's rate."""

from __future__ import annotations

import math

import jax.numpy as jnp
import numpy as np
import pytest

from softbot.laws import viscoelastic as ve
from softbot.laws.hyperelastic import NeoHookean
from softbot.studies.papers import bristle_film as bf

MU_EQ, MU_B, TAU = 10e3, 17e3, 2.0
FITTED = {"stretch_min": 1.0, "stretch_max": 4.0, "rate_min_per_s": 0.02, "rate_max_per_s": 0.1}


@pytest.fixture(scope="module")
def law():
    return ve.ViscoHyperelastic(NeoHookean(mu=jnp.asarray(MU_EQ)),
                                (ve.Maxwell(NeoHookean(mu=jnp.asarray(MU_B)), jnp.asarray(TAU)),))


def _nh_tangent(mu, l1, l2):
    # d²/dλ1² of μ/2 (λ1² + λ2² + (λ1 λ2)⁻² − 3) at fixed λ2 (plane stress, incompressible)
    return mu * (1.0 + 3.0 / (l1**4 * l2**2))


@pytest.mark.parametrize("l1,l2", [(1.5, 1.0), (6.29, 4.0)])
def test_dynamic_modulus_limits(law, l1, l2):
    relaxed = _nh_tangent(MU_EQ, l1, l2)
    assert bf.relaxed_tangent(law, l1, l2) == pytest.approx(relaxed, rel=1e-12)
    # ω → 0: the branch relaxes fully, the equilibrium network alone
    assert complex(bf.dynamic_modulus(law, l1, l2, 0.0)) == pytest.approx(relaxed, rel=1e-10)
    # ω → ∞: the branch elastic about its relaxed viscous stretch λv = λ: its tangent at λe = 1 is 4 μb,
    # per (λv1)² in the reference stretch
    inst = relaxed + 4.0 * MU_B / l1**2
    E = complex(bf.dynamic_modulus(law, l1, l2, 1e9))
    assert E.real == pytest.approx(inst, rel=1e-8) and abs(E.imag) < 1e-6 * inst
    # in between: a positive loss (the second law), storage rising monotonically from one limit to the other
    w = np.geomspace(1e-4, 1e4, 41) / TAU
    Es = bf.dynamic_modulus(law, l1, l2, w)
    assert np.all(Es.imag > 0) and np.all(np.diff(Es.real) > 0)
    assert relaxed < Es.real.min() and Es.real.max() < inst


def test_loss_peak_of_one_branch_is_a_debye_peak(law):
    # one Maxwell branch in parallel with a spring: the loss factor tan δ = Im/Re peaks once, at the
    # geometric mean of the relaxed and instantaneous time scales (a standard linear solid)
    l1, l2 = 6.29, 4.0
    w = np.geomspace(1e-3, 1e3, 2001) / TAU
    Es = bf.dynamic_modulus(law, l1, l2, w)
    tan = Es.imag / Es.real
    k = int(np.argmax(tan))
    assert 0 < k < len(w) - 1
    Er, Eu = Es.real[0], Es.real[-1]
    # E* = Er + (Eu − Er) iωτ/(1 + iωτ): Im E* peaks at ωτ = 1, tan δ at ωτ = sqrt(Er/Eu)
    tau_r = 1.0 / w[np.argmax(Es.imag)]
    assert w[k] == pytest.approx(math.sqrt(Er / Eu) / tau_r, rel=1e-2)
    assert tan[k] == pytest.approx((Eu - Er) / (2.0 * math.sqrt(Eu * Er)), rel=1e-4)


def test_rate_flag_fires_outside_the_fitted_rates():
    assert bf.rate_flag(0.05, FITTED) is None
    fast = bf.rate_flag(5.0, FITTED)
    assert fast is not None and fast.name == "outside_fitted_rate"
    assert fast.value == pytest.approx(50.0, rel=1e-12) and fast.limit == 1.0
    slow = bf.rate_flag(0.002, FITTED)
    assert slow is not None and slow.value == pytest.approx(10.0, rel=1e-12)


def test_film_dea_at_the_drive(law):
    d = bf.film_dea(law, FITTED, 23.0, 1e-3)
    assert d.stretch == pytest.approx((110.0 / 17.5, 4.0), rel=1e-12)
    # the drive: (1 mm / 17.5 mm) · 2π 23 Hz, far beyond 0.1/s
    rate = 1e-3 / 17.5e-3 * 2 * math.pi * 23.0
    assert d.drive_rate == pytest.approx(rate, rel=1e-12)
    names = {f.name: f for f in d.flags}
    assert names["outside_fitted_rate"].value == pytest.approx(rate / 0.1, rel=1e-12)
    assert "outside_fitted_stretch" in names
    assert d.k_relaxed < d.k < d.k_instantaneous and d.c > 0
    s = bf.area_over_length()
    E = complex(bf.dynamic_modulus(law, *d.stretch, 2 * math.pi * 23.0))
    assert d.k == pytest.approx(s * E.real, rel=1e-12) and d.c * 2 * math.pi * 23.0 == pytest.approx(s * E.imag)
    doc = bf.film_doc(d)
    dea = [x for x in doc["springs"] if x["name"] == "DEA"][0]
    assert dea["kelvin_voigt"].keys() == {"c"} and doc["parameters"]["k_DEA"].endswith("N/m")


def test_tensile_test_lies_between_the_limits(law):
    # a 3 mm/s pull from the relaxed λ1 = 4: stiffer than the relaxed law, softer than the instantaneous one
    k = bf.tensile_test_k(law, steps=100)
    s = bf.area_over_length()
    lo = s * bf.relaxed_tangent(law, 4.0, 4.0)
    hi = s * complex(bf.dynamic_modulus(law, 4.0, 4.0, 1e9)).real
    assert lo * 0.95 < k < hi  # the secant over 10 mm also softens with stretch: a margin below the relaxed tangent
