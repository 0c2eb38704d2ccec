"""A chain whose films creep (issue 22): one block is the creeping block; a step answers at t = 0⁺ with
the instantaneous law's chain equilibrium and tends to the relaxed law's; backward Euler is first order."""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np
import pytest

from softbot.analyses.bending import solve_chain
from softbot.analyses.block_creep import creep_block, relaxed_state, voltage_history
from softbot.analyses.chain_creep import creep_chain, stacked, with_films
from softbot.components.dea_block import PAPER_DEFAULTS, make_block
from softbot.laws import viscoelastic as ve
from softbot.laws.hyperelastic import NeoHookean
from softbot.models.chain import make_chain

TAU = 5.0
V = 2500.0
ROWS = 62  # every two-block history of the module: one compilation


# The law's moduli and the blocks' breakdown field are float64 arrays that are not weakly typed, as the
# `softbot chain --film` command builds them (test_chain_creep_command_json): jit keys its compilations on
# weak types too, so the command's creep history and chain solves (~17 s of compiling, issue 17) are the
# ones this module's step tests compiled. The values are the same numbers either way.
def _f(x):
    return jnp.asarray(x, dtype=float)


@pytest.fixture(scope="module")
def law():
    return ve.ViscoHyperelastic(NeoHookean(mu=_f(60e3)), (ve.Maxwell(NeoHookean(mu=_f(90e3)), _f(TAU)),))


def _block(**kw):
    v = {"D": 0.31e-3, "L": 15e-3, "lambda1": 2.1, "t0": 200e-6, "eps_r": 4.7,
         "E_breakdown": np.float64(PAPER_DEFAULTS["E_breakdown"]), **kw}
    return make_block(v)


@pytest.fixture(scope="module")
def two():
    # two different blocks, so that each film creeps at its own stretch and the weights couple them
    return make_chain([_block(), _block(L=12e-3, lambda1=1.8)])


def test_one_block_chain_is_the_creeping_block(law):
    p = _block()
    t, v = voltage_history("step", V, 30 * TAU, n=30)
    rb = creep_block(p, law, t, v)
    rc = creep_chain(make_chain([p]), law, t, v)
    assert rb.converged.all() and rc.converged.all() and rc.stable.all() and not rc.flags
    # the same equations written through two energies (single_block and chain): round-off apart
    np.testing.assert_allclose(rc.theta[:, 0], rb.theta, rtol=1e-9, atol=1e-12)
    assert rc.theta_relaxed[0] == pytest.approx(rb.theta_relaxed, rel=1e-9)
    assert rc.theta_instantaneous[0] == pytest.approx(rb.theta_instantaneous, rel=1e-9)
    assert np.ptp(rb.theta[1:]) > 1e-3  # it does creep, so the comparison can fail


@pytest.mark.parametrize("initial", ["relaxed", "fresh"])
def test_step_limits_are_the_instantaneous_and_relaxed_chain_equilibria(law, two, initial):
    t, v = voltage_history("step", V, 60 * TAU, n=ROWS - 2)
    r = creep_chain(two, law, t, v, initial=initial)
    assert r.converged.all() and r.stable.all() and not r.flags
    m = 2
    # the references take the voltage per block, (m,), as creep_chain hands it to its own solves: the same
    # equilibria as a scalar voltage (broadcast to every block), and the compiled solves creep_chain made
    # serve them instead of three more compilations of ~5 s each (issue 17). They are still other solves
    # (other starts, other films and voltages than the history's), so a wrong limit still fails them
    Vm, zero = np.full(m, V), np.zeros(m)
    relaxed = np.asarray(solve_chain(with_films(two, stacked(law.relaxed(), m)), Vm, 0.0, theta0=r.theta[-1]).x)
    # backward Euler decays the overstress by Π 1/(1 + dt/τ) over the log-spaced steps, not exp(-60): 1e-6
    np.testing.assert_allclose(r.theta[-1], relaxed, rtol=1e-6)
    assert np.all(np.abs(r.theta[-1] - relaxed) < 1e-3 * np.abs(r.theta[1] - relaxed))
    start = r.theta[0]
    if initial == "fresh":
        film = stacked(law.instantaneous(), m)  # every branch elastic from its reference
        # solved from scratch (the decoupled guess), not from the history's start: as creep_chain solved its
        # initial state with this film, so that compilation serves this one (~5 s, issue 17); an independent
        # start, so it finds the t = 0⁺ equilibrium without being led to it
        start = None
    else:
        rest = np.asarray(solve_chain(with_films(two, stacked(law.relaxed(), m)), zero, 0.0).x)
        np.testing.assert_allclose(r.theta[0], rest, rtol=1e-10)
        x0 = jnp.stack([relaxed_state(jnp.asarray(rest[j]), _pick(two.blocks, j), 1) for j in range(m)])
        film = ve.Frozen(stacked(law, m), x0)
    inst = np.asarray(solve_chain(with_films(two, film), Vm, 0.0, theta0=start).x)
    np.testing.assert_allclose(r.theta[1], inst, rtol=1e-9)
    np.testing.assert_allclose(r.theta_instantaneous, inst, rtol=1e-9)
    assert np.all(np.abs(relaxed - inst) > 1e-3)  # each block creeps: the test can fail
    # the tip moves with the angles, and ends where the relaxed chain's tip is
    assert np.all(np.isfinite(r.tip_position)) and np.ptp(r.tip_position[1:, 0]) > 1e-5


def _pick(blocks, j):
    import jax

    return jax.tree_util.tree_map(lambda a: a[j], blocks)


def test_backward_euler_is_first_order(law, two):
    # a ramp over one relaxation time: smooth in time, so the error at its end is O(dt). Each history is
    # padded to the step tests' 62 rows with zero-length steps at the end (they change nothing: dt = 0,
    # V held), so that one compiled history serves the whole module
    ends = []
    for n in (6, 12, 24, 48):
        t, v = voltage_history("ramp", V, TAU, n=n)
        t, v = np.pad(t, (0, ROWS - len(t)), mode="edge"), np.pad(v, (0, ROWS - len(v)), mode="edge")
        r = creep_chain(two, law, t, v)
        assert r.converged.all()
        ends.append(r.theta[-1])
    d = np.abs(np.diff(np.asarray(ends), axis=0))  # successive differences ~ C dt: halving dt halves them
    ratios = d[:-1] / d[1:]
    assert np.all((ratios > 1.8) & (ratios < 2.2)), ratios
    assert np.all(d[-1] > 1e-6)  # the error is above round-off, so the ratio means something


def test_per_block_flags_name_the_block(law, two):
    t, v = voltage_history("step", 40e3, TAU, n=ROWS - 2)  # far past pull-in / breakdown
    r = creep_chain(two, law, t, v)
    names = {f.name for f in r.flags}
    assert names & {"no_equilibrium", "film_breakdown", "film_slack"}
    for f in r.flags:
        if f.name != "no_equilibrium":
            assert f.reason.startswith("block ")
    if "no_equilibrium" in names:
        assert np.isnan(r.theta[-1]).all() and np.isnan(r.tip_position[-1]).all()


def test_chain_creep_command_json(tmp_path, capsys):
    # `softbot chain --ids 21,21 --film PARAMS.toml --voltage-step ...`: the command hands over to the creep
    import json

    from softbot.interfaces.cli.main import main

    params = tmp_path / "film.toml"
    params.write_text('[film]\nkind = "elastomer"\nlaw = "viscohyperelastic"\nmodel = "neo_hookean+maxwell"\n'
                      '[film.parameters]\n"eq.mu" = "60 kPa"\n"b1.mu" = "90 kPa"\n"b1.t_relax" = "5 s"\n')
    assert main(["chain", "--ids", "21,21", "--set", "t0=200um", "--set", "eps_r=4.7", "--film", str(params),
                 "--voltage-step", "1kV", "--duration", "300s", "--steps", str(ROWS - 2), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    th = np.asarray(out["theta_deg"], dtype=float)
    assert th.shape == (ROWS, 2) and np.all(np.isfinite(th)) and not out["flags"]
    assert np.asarray(out["tip_position_mm"]).shape == (ROWS, 3)
    # the step creeps from the instantaneous angles towards the relaxed ones
    np.testing.assert_allclose(th[1], out["theta_instantaneous_deg"], rtol=1e-9)
    np.testing.assert_allclose(th[-1], out["theta_relaxed_deg"], rtol=1e-4)
