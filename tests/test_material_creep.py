"""A block whose film creeps (issue 22): a voltage step answers at t = 0⁺ with the instantaneous law's
equilibrium and tends, as t → ∞, to the relaxed (equilibrium-network) law's equilibrium."""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np
import pytest

from softbot.analyses.bending import solve_block
from softbot.analyses.block_creep import creep_block, voltage_history
from softbot.components.dea_block import make_block
from softbot.laws import viscoelastic as ve
from softbot.laws.hyperelastic import NeoHookean
from softbot.pytree import replace

TAU = 5.0


@pytest.fixture(scope="module")
def setup():
    law = ve.ViscoHyperelastic(NeoHookean(mu=jnp.asarray(60e3)), (ve.Maxwell(NeoHookean(mu=jnp.asarray(90e3)),
                                                                             jnp.asarray(TAU)),))
    p = make_block({"D": 0.31e-3, "L": 15e-3, "lambda1": 2.1, "t0": 200e-6, "eps_r": 4.7})
    return law, p


@pytest.mark.parametrize("initial", ["relaxed", "fresh"])
def test_step_limits_are_instantaneous_and_relaxed_equilibria(setup, initial):
    law, p = setup
    V = 2500.0
    t, v = voltage_history("step", V, 60 * TAU, n=80)
    r = creep_block(p, law, t, v, initial=initial)
    assert r.converged.all() and r.stable.all() and not r.flags
    # t → ∞: the relaxed moduli's hyperelastic equilibrium. Backward Euler decays the overstress by
    # Π 1/(1 + dt/τ) over the log-spaced steps (~1e-7 here), not exp(-60): hence 1e-6, not round-off
    relaxed = float(solve_block(replace(p, film=law.relaxed()), V, 0.0, theta0=r.theta[-1]).x)
    assert r.theta[-1] == pytest.approx(relaxed, rel=1e-6)
    assert abs(r.theta[-1] - relaxed) < 1e-3 * abs(r.theta[1] - relaxed)
    # t = 0⁺ (the zero-length step between the two rows at t = 0): the instantaneous equilibrium
    if initial == "fresh":
        inst_film = law.instantaneous()  # every branch elastic from its reference (an independent law)
    else:
        theta_rest = float(solve_block(replace(p, film=law.relaxed()), 0.0, 0.0).x)
        assert r.theta[0] == pytest.approx(theta_rest, rel=1e-10)
        l1 = float(p.lambda_pre1 - p.h_c * theta_rest * p.lambda_pre1 / p.L)
        inst_film = ve.Frozen(law, jnp.tile(jnp.log(jnp.asarray([l1, float(p.lambda_pre2)])), (1, 1)))
    inst = float(solve_block(replace(p, film=inst_film), V, 0.0, theta0=r.theta[0]).x)
    assert r.theta[1] == pytest.approx(inst, rel=1e-9)
    assert r.theta_instantaneous == pytest.approx(inst, rel=1e-9)
    # between the two, monotonically (one relaxation time: one exponential)
    d = np.diff(r.theta[1:])
    assert np.all(d * np.sign(relaxed - inst) >= -1e-12)
    assert abs(relaxed - inst) > 1e-3  # the creep is not negligible here, so the test can fail


def test_square_wave_recovers(setup):
    law, p = setup
    t, v = voltage_history("square", 2500.0, 4 * 20 * TAU, n=400, period=2 * 20 * TAU)
    r = creep_block(p, law, t, v)
    assert r.converged.all()
    off = float(solve_block(replace(p, film=law.relaxed()), 0.0, 0.0).x)
    # each off half-period lasts 20 τ: the block comes back to its rest angle (the coupled film-rod
    # system relaxes more slowly than τ alone, since the angle moves as the film relaxes: a margin of 1e-3
    # of the swing, not round-off)
    swing = np.nanmax(np.abs(r.theta - off))
    assert swing > 1e-2
    assert abs(r.theta[-1] - off) < 1e-3 * swing


@pytest.mark.parametrize("extra,needle", [
    (["--voltage-step", "2kV"], "--duration"),
    (["--voltage-step", "2kV", "--voltage-ramp", "1kV", "--duration", "60s"], "exactly one of"),
    (["--voltage-square", "1kV", "--duration", "60s"], "--period"),
    (["--voltage-step", "2kV", "--duration", "-1s"], "--duration"),
    (["--voltage-step", "2kV", "--duration", "60s"], "no such file"),
])
def test_creep_cli_refusals(tmp_path, capsys, extra, needle):
    from softbot.interfaces.cli.main import main

    argv = ["block", "--D", "0.31mm", "--L", "10mm", "--lambda1", "1.5", "--film", str(tmp_path / "none.toml"), *extra]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and len(err.splitlines()) == 1


def test_a_creeping_block_is_held_against_the_block_envelope(tmp_path, capsys):
    # the film's own flags come from the creeping law at its state; the rods', caps', voltages' and load's
    # from the block's envelope, as `softbot block` without --film has them: 25 g is past the 21 g the
    # paper's model was tuned on, and the answer says so (before, a creeping answer carried the film's only)
    import json

    from softbot.interfaces.cli.main import main

    params = tmp_path / "film.toml"
    params.write_text('[film]\nkind = "elastomer"\nlaw = "viscohyperelastic"\nmodel = "neo_hookean+maxwell"\n'
                      '[film.parameters]\n"eq.mu" = "60 kPa"\n"b1.mu" = "90 kPa"\n"b1.t_relax" = "5 s"\n')
    argv = ["block", "--D", "0.31mm", "--L", "15mm", "--lambda1", "2.1", "--set", "t0=200um", "--set", "eps_r=4.7",
            "--film", str(params), "--voltage-step", "1kV", "--duration", "60s", "--steps", "20"]
    assert main([*argv, "--load", "25g", "--json"]) == 0
    names = [f["name"] for f in json.loads(capsys.readouterr().out)["flags"]]
    assert "payload_above_calibrated" in names and names.count("payload_above_calibrated") == 1
    assert main([*argv, "--load", "1g", "--json"]) == 0
    assert "payload_above_calibrated" not in [f["name"] for f in json.loads(capsys.readouterr().out)["flags"]]


def test_flags_that_are_not_the_envelope_s_bear_no_bound_s_name(setup):
    # a flag named as an envelope bound is shown in that bound's quantity and unit: the creep's slack
    # (its value a time) read "film_tension = 0 kPa, must be > 0.06 kPa", and the building-blocks
    # domain's counts read as a field and a tension
    from types import SimpleNamespace

    from softbot import validity
    from softbot.studies.papers.reproduce.building_blocks import _domain_flags

    law, p = setup
    t, v = voltage_history("step", 40e3, TAU, n=10)  # far past pull-in and breakdown
    flags = (*creep_block(p, law, t, v).flags, *_domain_flags(SimpleNamespace(n_above_breakdown=3, n_slack=2)))
    assert {"no_equilibrium", "film_breakdown", "film_slack", "domain_above_breakdown", "domain_slack"} <= {
        f.name for f in flags}
    for f in flags:
        assert validity.bound_named(f.name) is None, f.name


@pytest.mark.parametrize("command", ["block", "chain"])
def test_a_history_flag_without_a_film_is_refused_not_ignored(capsys, command):
    from softbot.interfaces.cli.main import main

    given = ["--D", "0.31mm", "--L", "10mm", "--lambda1", "1.5"] if command == "block" else ["--ids", "21,21"]
    assert main([command, *given, "--voltage-step", "2kV", "--duration", "60s"]) == 2
    err = capsys.readouterr().err.strip()
    assert "--voltage-step" in err and "--film" in err and len(err.splitlines()) == 1
