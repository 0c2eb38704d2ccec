import jax
import jax.numpy as jnp
import numpy as np
import pytest

from softbot.laws.hyperelastic import Gent, NeoHookean, Ogden, law_from_material


def test_one_term_ogden_alpha2_is_neo_hookean():
    og = Ogden(mu=jnp.array([2.0e5]), alpha=jnp.array([2.0]))
    nh = NeoHookean(mu=jnp.asarray(2.0e5))
    for l1, l2 in [(1.0, 1.0), (1.5, 1.2), (2.3, 0.9)]:
        assert float(og.density(jnp.asarray(l1), jnp.asarray(l2))) == pytest.approx(
            float(nh.density(jnp.asarray(l1), jnp.asarray(l2))), rel=1e-12
        )


def test_ogden_stress_matches_paper_eq14():
    og = law_from_material("ELASTOSIL_2030")
    assert isinstance(og, Ogden)
    mu, a = np.asarray(og.mu), np.asarray(og.alpha)
    for l1, l2 in [(1.4, 1.5), (1.9, 1.2)]:
        s1_ad = l1 * float(jax.grad(og.density, 0)(jnp.asarray(l1), jnp.asarray(l2)))
        s1_eq14 = float(np.sum(mu * (l1**a - (1 / (l1 * l2)) ** a)))
        assert s1_ad == pytest.approx(s1_eq14, rel=1e-12)
    # small-strain shear modulus of the Table 3 fit
    assert float(og.shear_modulus) == pytest.approx(0.5 * np.sum(mu * a))


def test_energies_vanish_unstretched_and_gent_locks():
    one = jnp.asarray(1.0)
    for law in (law_from_material("ELASTOSIL_2030"), NeoHookean(mu=jnp.asarray(1e5)),
                Gent(mu=jnp.asarray(1e5), Jm=jnp.asarray(50.0))):
        assert abs(float(law.density(one, one))) < 1e-9
        g = jax.grad(law.density, 0)(one, one)
        assert abs(float(g)) < 1e-6
    gent = Gent(mu=jnp.asarray(1e5), Jm=jnp.asarray(10.0))
    assert not np.isfinite(float(gent.density(jnp.asarray(4.0), jnp.asarray(1.0))))  # past locking: NaN, not a number
