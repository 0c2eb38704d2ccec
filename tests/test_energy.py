"""Energies as values, a pure ``minimize``, chains as arguments, and the Result members of the
equilibrium, path, bending and grasp results."""

import gc
import json
import weakref

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from softbot.analyses import bending, equilibrium, grasp
from softbot.analyses.bending import solve_chain, solve_chains, sweep_block, sweep_chain
from softbot.analyses.equilibrium import FixedNewton, LocalNewton, Newton, follow, jit_minimize, minimize
from softbot.components import dea_block as blk
from softbot.energy import Energy, as_energy, autodiff_derivatives
from softbot.laws.hyperelastic import NeoHookean
from softbot.models import chain as ch
from softbot.models import single_block as sb
from softbot.models.designs import design
from softbot.models.gripper import Gripper, make_finger
from softbot.results import Result

# the reference derivatives jitted: dispatched op by op they took 15-25 s a case (issue 17)
AUTODIFF = jax.jit(autodiff_derivatives, static_argnums=0)
# and the structured ones compared with them, jitted too, as every solver calls them (inside its jitted
# solve): dispatched op by op each case compiled some hundreds of one-op programs, 13-15 s (issue 17). The
# same functions and numbers; an Energy is hashable, so it is a static argument
STRUCTURED = jax.jit(ch.energy_derivatives)
GRADIENT_AND_HESSIAN = jax.jit(lambda e, x, args: e.gradient_and_hessian(x, args), static_argnums=0)


def chain_of(ids, phi=None):
    blocks = [blk.make_block(dict(zip(("D", "L", "lambda1"), design(i), strict=True))) for i in ids]
    return ch.make_chain(blocks, phi=phi)


def test_energy_is_a_hashable_value_without_leaves():
    e1, e2 = Energy(sb.energy), Energy(sb.energy)
    assert e1 == e2 and hash(e1) == hash(e2) and as_energy(sb.energy) == e1 and as_energy(e1) is e1
    assert jax.tree_util.tree_leaves(ch.ENERGY) == []
    assert ch.ENERGY != Energy(ch.energy)  # the structured derivatives are part of the value
    p = blk.make_block({"D": 0.31e-3, "L": 10e-3, "lambda1": 1.8})
    args = (jnp.asarray(2000.0), jnp.asarray(0.05), p)
    assert float(e1(jnp.asarray(0.3), *args)) == float(sb.energy(jnp.asarray(0.3), *args))


def test_no_module_level_caches_on_the_solver_path():
    for mod in (equilibrium, bending, grasp, ch):
        dicts = [k for k, v in vars(mod).items() if isinstance(v, dict) and not k.startswith("__")]
        assert dicts == [], f"{mod.__name__} keeps {dicts}"


@pytest.mark.parametrize("force", [jnp.zeros(3), jnp.array([0.01, -0.02, 0.03])])
def test_structured_chain_derivatives_equal_autodiff(force):
    c = chain_of([63, 43, 39, 22], phi=[0.0, np.pi / 2, 0.0, -np.pi / 3])
    th = jnp.array([0.3, -0.2, 0.5, 0.1])
    args = (jnp.asarray(1800.0), jnp.asarray(0.04), force, c)
    g, H = STRUCTURED(th, *args)
    g_ad, H_ad = AUTODIFF(ch.energy, th, args)
    np.testing.assert_allclose(np.asarray(g), np.asarray(g_ad), rtol=1e-10, atol=1e-10 * float(jnp.max(jnp.abs(g_ad))))
    np.testing.assert_allclose(np.asarray(H), np.asarray(H_ad), rtol=1e-10, atol=1e-10 * float(jnp.max(jnp.abs(H_ad))))
    # and the Energy value hands the solvers exactly the structured ones
    g2, H2 = GRADIENT_AND_HESSIAN(ch.ENERGY, th, args)
    np.testing.assert_array_equal(np.asarray(g2), np.asarray(g))
    np.testing.assert_array_equal(np.asarray(H2), np.asarray(H))


def test_finger_energy_derivatives_equal_autodiff():
    c = chain_of([36, 36])
    th, args = jnp.array([0.4, 0.2]), (jnp.asarray(1500.0), c)
    g, H = GRADIENT_AND_HESSIAN(grasp.FINGER_ENERGY, th, args)
    g_ad, H_ad = AUTODIFF(grasp.FINGER_ENERGY.fn, th, args)
    np.testing.assert_allclose(np.asarray(g), np.asarray(g_ad), rtol=1e-10, atol=1e-10 * float(jnp.max(jnp.abs(g_ad))))
    np.testing.assert_allclose(np.asarray(H), np.asarray(H_ad), rtol=1e-10, atol=1e-10 * float(jnp.max(jnp.abs(H_ad))))


@pytest.mark.parametrize("solver", [Newton(), FixedNewton(iters=8), LocalNewton()])
def test_minimize_under_jit_equals_eager(solver):
    """Called outside jit, ``minimize`` runs compiled (once per energy, solver and shapes); inside a
    jitted function it is traced into it; under ``jax.disable_jit()`` it runs op by op. The three are one
    computation: the same iterate to round-off, the same iterations and verdicts."""
    c = chain_of([63, 35, 4], phi=[0.0, 0.3, 0.0])
    x0 = bending.decoupled_guess(c, jnp.asarray(1200.0))
    args = (jnp.asarray(1200.0), jnp.asarray(0.03), jnp.zeros(3), c)
    compiled = minimize(ch.ENERGY, x0, args, solver)
    n = jit_minimize._cache_size()
    again = minimize(ch.ENERGY, x0 + 1e-3, (jnp.asarray(1100.0), *args[1:]), solver)
    assert jit_minimize._cache_size() == n  # new numbers, same shapes: nothing compiled
    assert bool(again.converged) and float(jnp.max(jnp.abs(again.x - compiled.x))) > 1e-6  # its own answer
    # the Energy flattens to no leaves, so it may also be an ordinary (non-static) argument
    plain = jax.jit(minimize, static_argnames=("solver",))(ch.ENERGY, x0, args, solver)
    with jax.disable_jit():
        eager = minimize(ch.ENERGY, x0, args, solver)
    assert bool(eager.converged) and bool(eager.stable)
    for r in (compiled, plain):
        np.testing.assert_allclose(np.asarray(r.x), np.asarray(eager.x), rtol=0, atol=1e-12)
        assert bool(r.converged) == bool(eager.converged) and bool(r.stable) == bool(eager.stable)
        assert int(r.iterations) == int(eager.iterations) and r.method == eager.method == solver.method


def test_two_chains_of_one_shape_share_one_compiled_batched_solve():
    a = chain_of([63, 43])
    b = chain_of([22, 4], phi=[0.0, 0.4])  # other blocks, other directions: same shape
    V, W = jnp.array([0.0, 1e3, 2e3, 2.8e3]), jnp.array([0.0, 0.01, 0.05, 0.1])
    n0 = bending._solve_chains._cache_size()
    xa, oka = solve_chains(a, V, W, batch_size=4)
    n1 = bending._solve_chains._cache_size()
    xb, okb = solve_chains(b, V, W, batch_size=4)
    assert n1 - n0 <= 1 and bending._solve_chains._cache_size() == n1  # b compiled nothing new
    # and b's numbers are b's, not a's baked in
    assert bool(oka.all()) and bool(okb.all())
    for k in range(len(V)):
        for c, x in ((a, xa), (b, xb)):
            ref = solve_chain(c, V[k], W[k], solver=bending.CHAIN_BATCH_SOLVER)
            np.testing.assert_allclose(np.asarray(x[k]), np.asarray(ref.x), atol=1e-12)
    assert float(jnp.max(jnp.abs(xa - xb))) > 1e-3


def test_a_solved_chain_is_not_kept_alive():
    c = chain_of([63, 43])
    ref = weakref.ref(c)
    solve_chains(c, jnp.array([1e3, 2e3]), jnp.array([0.0, 0.01]), batch_size=2)
    solve_chain(c, jnp.asarray(1e3), jnp.asarray(0.01))
    del c
    gc.collect()
    assert ref() is None


def _check_result(r):
    assert isinstance(r, Result)
    d = r.to_json()
    text = json.dumps(d, allow_nan=False)
    assert {"method", "converged", "flags"} <= set(json.loads(text))
    assert d["method"] == r.method and isinstance(r.flags, tuple)
    ds = r.to_dataset()
    assert ds.attrs["method"] == r.method
    for k in (*ds.data_vars, *ds.coords):
        assert "units" in ds[k].attrs, k


def test_results_satisfy_the_result_protocol():
    c = chain_of([63, 43, 39])
    eq = solve_chain(c, jnp.asarray(1500.0), jnp.asarray(0.02))
    _check_result(eq)
    batch = jax.vmap(lambda v: solve_chain(c, v, jnp.asarray(0.02)))(jnp.array([0.0, 1e3, 2e3]))
    _check_result(batch)
    assert batch.to_dataset()["x"].dims == ("point_0", "dof")
    # soft rods and a soft film: the branch ends inside the ramp
    p = blk.make_block({"D": 0.31e-3, "L": 15e-3, "lambda1": 1.8, "t0": 30e-6}, film=NeoHookean(mu=jnp.asarray(3e4)))
    path = follow(sb.energy, 0.0, np.linspace(0, 6e3, 9), (jnp.asarray(0.0), p))
    assert path.lost_at is not None  # NaNs past the fold must still give valid JSON
    _check_result(path)
    _check_result(sweep_block(p, np.linspace(0, 6e3, 9), 0.0))
    _check_result(sweep_chain(c, np.linspace(0, 2.8e3, 3), 0.01))
    D, L, lam = design(36)
    pb = blk.make_block({"D": D, "L": L, "lambda1": lam})
    beta = np.radians(45)
    finger = make_finger([pb, pb], beta)
    g = Gripper(finger=finger, n_fingers=2, base_angle=beta, base_x=grasp.auto_base_x(finger, beta, 2.8e3, 10e-3),
                object_half_width=10e-3, object_mass=8e-3, friction=0.5)
    _check_result(grasp.grasp(g, np.linspace(0, 2.8e3, 5)))
