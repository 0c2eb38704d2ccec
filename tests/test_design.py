"""``softbot design chain`` / ``design gripper``: planted designs come back first, every answer is verified by
a forward solve, bad targets are refused before JAX is imported."""

from __future__ import annotations

import contextlib
import io
import json
import os

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from softbot.analyses.bending import path_to, solve_chain, sweep_chain
from softbot.analyses.chain_batch import ldl_solve, solve_design_chains
from softbot.analyses.design.design_chain import design_chain, design_table
from softbot.analyses.design.design_gripper import design_gripper
from softbot.analyses.design.design_inputs import parse_target
from softbot.analyses.grasp import grasp
from softbot.components import dea_block as blk
from softbot.interfaces.cli.main import main
from softbot.models.chain import make_chain
from softbot.models.designs import design
from softbot.models.gripper import Gripper, make_finger
from softbot.results import Result, dumps
from test_cli_startup import _cli

IDS = [4, 21, 35, 36, 63]  # a subset of the table keeps the searches fast


def _chain(ids, phi=None):
    return make_chain([blk.make_block(dict(zip(("D", "L", "lambda1"), design(i), strict=True))) for i in ids], phi=phi)


def _tip(ids, voltage, load=0.0, phi=None):
    r = sweep_chain(_chain(ids, phi), path_to(np.array([voltage])), load)
    assert r.stable.all()
    return r.tip_position[-1]


def _target(tip, rest=""):
    return parse_target(",".join(f"{1e3 * x:.12f}" for x in tip) + "mm " + rest)


def test_batched_chains_equal_the_one_chain_solve_with_weights_and_load():
    table = design_table(IDS)
    index = np.array([[4, 2, 0], [1, 1, 1], [0, 3, 4]])
    phi = np.array([[0.0, 0.5, 0.0], [0.0, 0.0, 0.0], [1.0, -0.3, 0.2]])
    # the three chains solved in a batch of 125 rows, the whole 3-block space (the rest of it straight): a
    # batched solve compiles once per row count, and test_branch_and_bound_prunes_a_far_target's exhaustive
    # search then reuses this compilation instead of making its own (~4-5 s, issue 17); the extra rows cost
    # milliseconds. A row's numbers are its own whatever the batch, which is what is compared here
    rest = np.stack(np.meshgrid(*[np.arange(len(IDS))] * 3, indexing="ij"), -1).reshape(-1, 3)[3:]
    r = solve_design_chains(table, np.concatenate([index, rest]), np.concatenate([phi, np.zeros(rest.shape)]),
                            2000.0, 0.03)
    assert r.ok.shape == (len(IDS) ** 3,) and np.all(np.asarray(r.ok))
    for k in range(3):
        ref = solve_chain(_chain([IDS[i] for i in index[k]], phi[k]), 2000.0, 0.03)
        assert bool(ref.converged & ref.stable)
        np.testing.assert_allclose(np.asarray(r.theta[k]), np.asarray(ref.x), atol=1e-12)


def test_ldl_solve_and_its_pivots():
    H = jnp.array([[4.0, 1.0, 0.5], [1.0, 3.0, 0.2], [0.5, 0.2, 2.0]])
    g = jnp.array([1.0, -2.0, 0.5])
    x, piv = ldl_solve(H, g)
    np.testing.assert_allclose(np.asarray(x), np.linalg.solve(np.asarray(H), np.asarray(g)), rtol=1e-13)
    assert float(piv) > 0
    _, piv_bad = ldl_solve(H.at[2, 2].set(-1.0), g)  # not positive definite: a pivot says so
    assert float(piv_bad) < 0


def test_design_chain_recovers_a_planted_design_first():
    planted, V = (63, 35), 2000.0
    t = _target(_tip(planted, V), "@ 2kV")
    r = design_chain([t], 2, IDS, [[0.0], [0.0]], np.array([V]), top_k=3)
    assert r.search == "exhaustive" and r.evaluated == len(IDS) ** 2
    best = r.designs[0]
    assert best.ids == planted or best.error <= 1e-9
    assert best.error < 1e-9
    assert all(d.stable for d in r.designs) and r.converged
    assert [d.error for d in r.designs] == sorted(d.error for d in r.designs)
    assert isinstance(r, Result)
    assert json.loads(dumps(r))["designs"][0]["stable"] is True
    assert r.to_dataset()["error"].attrs["units"] == "m"


def test_free_voltage_and_free_phi_are_found_and_refined():
    planted, phi, V = (35, 63), np.array([0.0, np.pi / 2]), 1700.0
    t = _target(_tip(planted, V, phi=phi))  # no voltage: it is searched over the grid, then refined
    r = design_chain([t], 2, IDS, [[0.0, np.pi / 2]] * 2, np.arange(0.0, 2801.0, 400.0), top_k=1)
    best = r.designs[0]
    assert best.ids == planted
    np.testing.assert_allclose(best.phi, phi)
    assert best.search_error > 1e-5  # the grid alone misses (1.7 kV is not on it) ...
    assert best.error < 1e-7  # ... the gradient through the equilibrium finds the voltage
    assert abs(best.voltages[0] - V) < 1.0


def test_beam_search_states_its_bound_and_finds_the_planted_chain():
    planted, V = (63, 35, 4), 2500.0
    t = _target(_tip(planted, V, load=0.02), "@ 2.5kV load 0.02N")
    r = design_chain([t], 3, IDS, [[0.0]] * 3, np.array([V]), top_k=2, max_chains=50, beam=15)
    assert r.search == "beam" and r.pruned > 0 and r.bound is not None
    assert r.designs[0].ids == planted and r.designs[0].error < 1e-9
    assert r.gap is not None and r.gap < 1e-9  # the found error is at or below every pruned bound


def test_a_narrow_beam_states_a_rigorous_gap_and_branch_and_bound_closes_it():
    """Beam 3 keeps the wrong prefixes and misses the planted chain: its stated gap covers the miss (the
    bound is a real lower bound: at or below the planted error, 0); --prove then finds the planted chain
    and proves it optimal over the search."""
    planted, V = (63, 35, 4), 2500.0
    t = _target(_tip(planted, V, load=0.02), "@ 2.5kV load 0.02N")
    narrow = design_chain([t], 3, IDS, [[0.0]] * 3, np.array([V]), top_k=2, max_chains=50, beam=3)
    assert narrow.designs[0].ids != planted and narrow.designs[0].search_error > 1e-3
    assert narrow.bound is not None and narrow.bound <= 1e-12  # nothing claimed that the planted chain breaks
    assert narrow.gap == pytest.approx(narrow.designs[0].search_error)
    proven = design_chain([t], 3, IDS, [[0.0]] * 3, np.array([V]), top_k=2, max_chains=50, beam=3, prove=True)
    c = proven.certificate
    assert c is not None and c.proven and c.stopped_at is None
    assert proven.designs[0].ids == planted and proven.designs[0].error < 1e-9
    assert proven.gap is not None and proven.gap < 1e-12
    assert c.solved <= 5 ** 3  # (the whole space here; the bound prunes where the target is far)
    stopped = design_chain([t], 3, IDS, [[0.0]] * 3, np.array([V]), top_k=2, max_chains=50, beam=3, prove=True,
                           max_nodes=2)
    assert stopped.certificate is not None and not stopped.certificate.proven
    assert stopped.certificate.stopped_at is not None and stopped.bound is not None
    assert stopped.bound <= proven.designs[0].search_error + 1e-12  # what it reached is still a bound


def test_branch_and_bound_prunes_a_far_target():
    """A target no chain reaches: the bound proves most prefixes hopeless, fewer chains are solved than the
    space holds, and the proven optimum equals the exhaustive search's."""
    t = _target(np.array([60e-3, 0.0, -20e-3]), "@ 2kV")
    ex = design_chain([t], 3, IDS, [[0.0]] * 3, np.array([2000.0]), top_k=1, refine=False)
    bb = design_chain([t], 3, IDS, [[0.0]] * 3, np.array([2000.0]), top_k=1, max_chains=50, beam=2,
                      prove=True, refine=False)
    assert ex.search == "exhaustive" and bb.search == "beam" and bb.certificate is not None
    assert bb.certificate.proven and bb.certificate.solved < 5 ** 3
    assert bb.designs[0].ids == ex.designs[0].ids
    assert bb.designs[0].search_error == pytest.approx(ex.designs[0].search_error, rel=1e-12)
    assert bb.bound == pytest.approx(ex.designs[0].search_error, rel=1e-12)


def test_design_gripper_returns_only_candidates_that_hold_with_the_margin():
    volts = np.arange(0.0, 2801.0, 100.0)
    safety = 1.05
    # the two best-ranked candidates verified (verify=2, was 4): the first, 35,36, reaches too little force
    # and is rejected, the second, 36,36, holds and is the one design returned either way (the 3rd and 4th,
    # 36,35 and 35,35, were rejected too). Each verified candidate is a gripper of its own, whose forward
    # solve compiles anew (~3 s each, issue 17); one rejected and one kept still test that only holding
    # candidates come back, and the rejection is now asserted
    r = design_gripper(8e-3, 20e-3, 0.5, safety, [35, 36], 2, [2], [np.radians(45.0)], [None], volts,
                       top_k=3, verify=2)
    assert r.designs, r.rejected
    assert r.rejected  # a verified candidate that does not hold was left out
    assert isinstance(r, Result)
    for d in r.designs:
        blocks = [blk.make_block(dict(zip(("D", "L", "lambda1"), design(i), strict=True))) for i in d.ids]
        g = Gripper(finger=make_finger(blocks, d.base_angle), n_fingers=d.n_fingers, base_angle=d.base_angle,
                    base_x=d.base_gap / 2, object_half_width=10e-3, object_mass=8e-3, friction=0.5)
        fr = grasp(g, volts[volts <= d.voltage + 1e-9])  # the forward solve at the reported voltage
        assert fr.converged and not fr.separated
        assert fr.grasp_force >= safety * fr.required_force
        assert d.margin >= safety - 1
        np.testing.assert_allclose(fr.grasp_force, d.grasp_force, rtol=1e-9)


@pytest.mark.parametrize(("argv", "field"), [
    (["design", "chain", "--target", "1,2mm @ 2kV"], "--target position"),
    (["design", "chain", "--target", "1,2,3mm @ 5kV"], "--target voltage"),
    (["design", "chain", "--target", "1,2,3mm load 3kg dir 0,0,0"], "--target dir"),
    (["design", "chain", "--target", "1,2,3mm", "--target", "1,2,3 @ 1kV"], "--target 2 position"),
    (["design", "chain", "--target", "1,2,3mm", "--from", "0-3"], "--from"),
    (["design", "chain", "--target", "1,2,3mm", "--blocks", "0"], "--blocks"),
    (["design", "chain"], "--target"),
    (["design", "gripper", "--safety", "0.9"], "--safety"),
    (["design", "gripper", "--object-mass", "8mm"], "--object-mass"),
])
def test_bad_input_is_refused_in_one_line_before_jax(argv, field):
    r = _cli(argv)
    assert r["code"] == 2
    lines = r["stderr"].strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"softbot design: error: {field}:"), lines
    assert "jax" not in r["loaded"] and "jaxlib" not in r["loaded"]


def test_cli_json_lists_verified_designs():
    tip = _tip((63, 35), 2000.0)
    so = io.StringIO()
    # --from the module's IDS: the table and batch shapes test_design_chain_recovers_a_planted_design_first
    # compiled for the same planted target, so the command compiles nothing anew (~3.5 s, issue 17)
    with contextlib.redirect_stdout(so):
        code = main(["design", "chain", "--target", ",".join(f"{1e3 * x:.12f}" for x in tip) + "mm @ 2kV",
                     "--blocks", "2", "--from", ",".join(map(str, IDS)), "--top", "2", "--json"])
    assert code == 0
    out = json.loads(so.getvalue())
    assert {"method", "converged", "flags"} <= out.keys() and out["converged"] is True
    assert out["designs"][0]["ids"] == [63, 35] and out["designs"][0]["error_mm"] < 1e-6
    assert all(d["stable"] for d in out["designs"])


@pytest.mark.parametrize("m", [1, 3, 5])
def test_closed_form_kinematic_derivatives_equal_autodiff(m):
    import jax

    from softbot.models import chain as ch

    rng = np.random.default_rng(m)
    g = np.array([0.3, 0.1, -0.9])
    c = make_chain([blk.make_block(dict(zip(("D", "L", "lambda1"), design(int(i)), strict=True)))
                    for i in rng.integers(1, 85, m)], phi=rng.uniform(-3, 3, m),
                   gravity_dir=tuple(g / np.linalg.norm(g)), base_rotation=np.linalg.qr(rng.normal(size=(3, 3)))[0])
    th, F = jnp.asarray(rng.uniform(-0.5, 0.8, m)), jnp.asarray(rng.normal(size=3) * 0.01)
    # jitted as the solvers use them: eager dispatch of these graphs took 20-30 s a case (issue 17)
    ge, He = jax.jit(ch.external_derivatives)(th, 0.03, F, c)
    grad, hess = jax.jit(lambda *a: (jax.grad(ch.external_energy)(*a), jax.hessian(ch.external_energy)(*a)))(
        th, 0.03, F, c)
    np.testing.assert_allclose(ge, grad, rtol=1e-12, atol=1e-16)
    np.testing.assert_allclose(He, hess, rtol=1e-12, atol=1e-16)
    for a, b in zip(jax.jit(ch.energy_derivatives_closed)(th, 1500.0, 0.03, F, c),
                    jax.jit(ch.energy_derivatives)(th, 1500.0, 0.03, F, c), strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-16)


def test_a_large_batch_solved_from_several_threads_equals_one_thread(monkeypatch):
    """solve_design_chains splits a large CPU batch over threads: every chain's numbers are its own, bit
    for bit, whatever part of the batch it was solved in (and a batch not a multiple of the parts)."""
    import softbot.analyses.equilibrium as eq

    table = design_table(IDS)
    rng = np.random.default_rng(4)
    n = eq.THREADED_MIN * 64 + 37
    index = rng.integers(0, len(IDS), (n, 3))
    phi = rng.choice([0.0, np.pi / 2], (n, 3))
    on_cpu = jax.devices()[0].platform == "cpu"
    assert eq.cpu_threads(n, 64) == ((os.cpu_count() or 1) if on_cpu else 1)  # one thread per core, on a CPU
    monkeypatch.setattr(eq, "cpu_threads", lambda n, b: 3)
    programs: list[str] = []
    import softbot.analyses.chain_batch as cb

    real = cb._solve

    # the program each thread runs, read from the very call it makes (its part's arguments): lowering a jitted
    # function with arguments it was just called with compiles nothing anew, where the program was compiled
    # before at the whole batch's size, one more compilation of the batched solve (~5 s, issue 17). The text
    # checked is that of the programs that do run side by side, so the check is the same, or closer
    def seen(*a):
        out = real(*a)
        programs.append(real.lower(*a).compile().as_text())
        return out

    monkeypatch.setattr(cb, "_solve", seen)
    split = solve_design_chains(table, index, phi, 2200.0, 0.01, batch_size=64)
    monkeypatch.setattr(cb, "_solve", real)
    # programs run side by side make no custom call: a batched LAPACK call splits its batch over XLA's pool
    # and waits for it, and two at once deadlocked that pool in CI (softbot.analyses.gait_run.side_by_side_safe)
    assert len(programs) == 3 and all("custom_call_target=" not in t for t in programs)
    monkeypatch.setattr(eq, "cpu_threads", lambda n, b: 1)
    one = solve_design_chains(table, index, phi, 2200.0, 0.01, batch_size=64)
    for a, b in zip((split.theta, split.tip, split.tip_axis, split.ok), (one.theta, one.tip, one.tip_axis, one.ok),
                    strict=True):
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
    assert np.asarray(one.ok).mean() > 0.9
