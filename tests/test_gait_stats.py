"""Gait numbers that hold: the statistics of the measured cycles (softbot.analyses.gait_stats), the
``not_converged`` flag on a number that moves with the averaging or the time step, the default time
step from the highest retained mode, and ``peak_at_edge`` on a peak search whose window ends too soon."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import softbot  # noqa: F401
from softbot.analyses import gait, gait_run
from softbot.analyses import gait_stats as gs
from softbot.robotfile.document import load_robot_file, with_values
from softbot.studies.kinds.walk_answers import load

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "piezo_crawler.toml"


def _design(L: int, a: int) -> dict:
    return with_values(load_robot_file(EXAMPLE), {"leg_length": f"{L} mm", "leg_angle": f"{a} deg"})


# ---- the statistics, on series whose answer is known

def test_a_periodic_series_has_no_spread_and_no_sensitivity():
    st = gs.cycle_stats(np.full(100, 2e-3), 240.0)
    assert st.spread < 1e-12 * st.mean and st.sem < 1e-12 * st.mean and st.cycle_sensitivity < 1e-12
    assert st.mean == pytest.approx(2e-3, rel=1e-12)
    assert gs.not_converged(st.cycle_sensitivity, 0.0, 100) is None


def test_a_transient_that_has_not_settled_is_flagged_and_noise_sets_the_standard_error():
    k = np.arange(100)
    drifting = 1e-2 * (1 - np.exp(-k / 30.0))  # the running mean still climbs: half vs all differ by 27 %
    st = gs.cycle_stats(drifting, 240.0)
    flag = gs.not_converged(st.cycle_sensitivity, 0.0, st.cycles)
    assert st.cycle_sensitivity > 0.2 and flag is not None and flag.limit == gs.TOL
    assert "and 100 measured cycles" in flag.reason
    rng = np.random.default_rng(1)
    noisy = 1e-2 * (1 + 0.3 * rng.standard_normal(400))  # independent cycles: sem = 0.3 / sqrt(400) = 1.5 %
    st = gs.cycle_stats(noisy, 240.0)
    assert st.sem == pytest.approx(1e-2 * 0.3 / 20, rel=0.5) and st.cycle_sensitivity < gs.TOL
    # the time step's sensitivity flags on its own, and a robot that stands still is not "sensitive"
    assert gs.not_converged(0.0, 0.11, 100) is not None and gs.not_converged(0.0, 0.09, 100) is None
    assert gs.dt_sensitivity(1e-15, -1e-15, 240.0) < 1e-5


def test_one_measured_cycle_is_never_read_as_settled():
    """One cycle has no running mean to compare with its mean: settling is unknown, so flagged."""
    st = gs.cycle_stats(np.array([2e-3]), 240.0)
    assert st.mean == 2e-3 and st.cycle_sensitivity == np.inf and not st.cycle_sensitivity <= gs.TOL
    flag = gs.not_converged(st.cycle_sensitivity, 0.0, st.cycles)
    assert flag is not None and flag.value == 1 and "cannot be checked" in flag.reason
    two = gs.cycle_stats(np.array([2e-3, 2e-3]), 240.0)  # two equal cycles: checked, and settled
    assert two.cycle_sensitivity < 1e-12 and gs.not_converged(two.cycle_sensitivity, 0.0, 2) is None


# ---- the engine: a periodic stick-slip gait holds, a hopping one that moves is flagged

def test_periodic_stick_slip_is_not_flagged():
    r = load(_design(60, 30))  # 240 Hz, 40 V: both feet always on the ground
    g = gait.walk(r, 240.0, 40.0, cycles=40, measure_cycles=20, check_dt=True)
    assert g.regime == "stick-slip" and g.measured_cycles == 20
    assert g.cycle_sensitivity < 1e-3 and g.dt_sensitivity < 0.02 and g.speed_sem < 1e-3 * g.speed
    assert not g.not_converged and g.steady
    assert g.speed_fine == pytest.approx(g.speed, rel=0.02)


def test_a_hopping_gait_that_moves_with_the_cycles_or_the_time_step_is_flagged():
    # 40 mm / 45 deg at 450 Hz, its free-body resonance, 200 V: jumping; after 30 cycles from the stance
    # its first 10 measured cycles still average a third less than the 100 (the body's flights build up)
    r = load(_design(40, 45))
    g = gait.walk(r, 450.0, 200.0, cycles=130, measure_cycles=100, check_dt=True)
    v10 = float(np.mean(g.cycle_speeds[:10]))
    moves = max(abs(v10 - g.speed) / abs(g.speed), g.dt_sensitivity)
    assert g.regime in ("hopping", "jumping") and g.speed_spread > 0.05 * abs(g.speed)
    assert g.cycle_sensitivity >= abs(v10 - g.speed) / abs(g.speed) * (1 - 1e-9)  # 10 against 100 cycles
    assert moves > gs.TOL  # this case moves (chaotic landings): the flag must say so
    assert g.not_converged and {f.name: f for f in g.flags}["not_converged"].value > gs.TOL


# ---- the default time step resolves the highest retained mode

def test_the_default_step_resolves_the_highest_retained_mode():
    p = gait.prepare(load(_design(60, 30)))
    w = float(np.max(p.reduced.full_omega))
    for f in (2.0, 120.0, 700.0):
        n = gait.default_steps(p, f)
        assert n % 50 == 0 and n >= p.robot.settings.steps_per_cycle
        assert w / (f * n) <= gait.STEP_LIMIT < 0.5  # modes_unresolved's limit
    g = gait.walk(p.robot, 20.0, 5.0, prepared=p, cycles=3, measure_cycles=1)
    assert "modes_unresolved" not in {f.name for f in g.flags} and g.steps_per_cycle == gait.default_steps(p, 20.0)
    g = gait.walk(p.robot, 20.0, 5.0, prepared=p, cycles=3, measure_cycles=1, steps_per_cycle=400)
    assert "modes_unresolved" in {f.name for f in g.flags}  # an explicit coarse step is the user's, and flagged


# ---- a peak search whose window ends below the peak says so

def test_a_peak_above_the_window_is_flagged_peak_at_edge(monkeypatch, capsys):
    from softbot.interfaces.cli import main as cli_main

    r = load(_design(60, 30))
    p = gait.prepare(r)
    # at 40 V the speed rises from 150 Hz to the free frame's symmetric mode region (peak near 300 Hz)
    gaits = gait.walk_batch(p, np.array([150.0, 175.0, 200.0]), np.full(3, 40.0), cycles=12, measure_cycles=4)
    curve = gait.SpeedCurve(tuple(gaits))
    assert curve.speeds[0] < curve.speeds[1] < curve.speeds[2]
    flag = {f.name: f for f in curve.flags}["peak_at_edge"]
    assert flag.value == 200.0 and "widen the window" in flag.reason
    args = ["sweep", str(EXAMPLE), "--over", "leg_angle=30deg", "--peak-over", "frequency=150:200:25Hz",
            "--set", "voltage=40V", "--set", "cycles=12", "--set", "measure_cycles=4", "--set", "leg_length=60mm"]
    assert cli_main.main([*args, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["peak_at_edge"] == [True] and out["peak_frequency"] == [200.0]
    assert "peak_at_edge" in {f["name"] for f in out["flags"]}
    assert out["dt_sensitivity"][0] is not None and out["dt_sensitivity"][0] < 0.1  # the peak's own time-step check
    assert out["speed_sem_mm_s"][0] is not None
    assert cli_main.main(args) == 0
    assert "flag peak_at_edge" in capsys.readouterr().out


# ---- the batches: side by side on the cores, each gait the one its batch alone gives

def test_batches_run_side_by_side_give_the_gaits_of_one_batch(monkeypatch):
    from softbot.analyses import walking as wk

    p = gait.prepare(load(_design(60, 30)))
    items = [(p, f, 40.0) for f in (200.0, 240.0, 280.0)]  # stick-slip: periodic, round-off stays small
    sol = wk.MoreauJean(steps_per_cycle=400)
    one = gait._run_items(items, sol, 20, 12, True)
    monkeypatch.setattr(gait_run, "BATCH", 1)  # the runner's own names: _run_items reads them there
    monkeypatch.setattr(gait_run, "cores", lambda: 2)
    split = gait._run_items(items, sol, 20, 12, True)  # three batches of one, two at a time
    for a, b in zip(one, split, strict=True):
        assert a.frequency_hz == b.frequency_hz and a.speed == pytest.approx(b.speed, rel=1e-9)
        assert np.allclose(a.trajectories["q"], b.trajectories["q"], rtol=1e-9, atol=1e-15)
        # the three scans (transient, measured, last full cycles) join: 12 measured cycles whose
        # speeds average to the gait's speed, the last 10 of them kept whole at 50 saves a cycle
        assert len(a.cycle_speeds) == 12 and np.mean(a.cycle_speeds) == pytest.approx(a.speed, rel=1e-9)
        assert a.trajectories["q"].shape[0] == gait.FULL_CYCLES * gait.SAVES and a.transient_cycles == 8


def test_the_walking_program_makes_no_custom_call_so_its_batches_may_run_side_by_side(monkeypatch):
    """A LAPACK call in a program whose batches run from two threads deadlocked XLA's CPU pool (twice in
    CI): the bristle robot's structure is not diagonal, so its step once inverted M̂ with LAPACK."""
    import jax
    import jax.numpy as jnp

    bristle = load(load_robot_file(EXAMPLE.parent / "bristle_robot.toml"))
    p = gait.prepare(bristle)
    # not diagonal (a full stiffness in its reduced coordinates): M̂⁻¹ by walking.spd_inverse, once jnp.linalg.inv
    assert gait_run.batch_system([(p, 24.0, bristle.amplitude)]).M.ndim == 3
    monkeypatch.setattr(gait_run, "_COMPILED", {})
    gait._run_items([(p, 24.0, bristle.amplitude)], gait_run.wk.MoreauJean(steps_per_cycle=200), 3, 1, False)
    [(run, parallel)] = gait_run._COMPILED.values()
    assert parallel and gait_run.side_by_side_safe(run.as_text())
    # the test sees a LAPACK call where there is one
    lapack = jax.jit(jax.vmap(jnp.linalg.inv)).lower(jnp.eye(3)[None].repeat(4, 0)).compile().as_text()
    assert not gait_run.side_by_side_safe(lapack)


def test_batches_of_a_program_with_a_custom_call_run_one_after_another(monkeypatch):
    p = gait.prepare(load(_design(60, 30)))
    items = [(p, f, 40.0) for f in (200.0, 240.0)]
    monkeypatch.setattr(gait_run, "_COMPILED", {})
    monkeypatch.setattr(gait_run, "side_by_side_safe", lambda text: False)
    monkeypatch.setattr(gait_run, "BATCH", 1)
    monkeypatch.setattr(gait_run, "cores", lambda: 2)

    def no_threads(*a, **k):
        raise AssertionError("batches of this program must not run side by side")

    monkeypatch.setattr(gait_run, "ThreadPoolExecutor", no_threads)
    gaits = gait._run_items(items, gait_run.wk.MoreauJean(steps_per_cycle=200), 4, 2, False)
    assert [g.frequency_hz for g in gaits] == [200.0, 240.0]


def test_two_peaks_within_their_standard_errors_are_flagged_as_tied():
    """A curve whose second peak lies within two combined standard errors of the first names it
    (``tied_peaks``, flag ``peak_ambiguous``); a clearly lower one, or the peak's own neighbour, does not."""
    from types import SimpleNamespace

    def curve(speeds, sems):
        return gait.SpeedCurve(tuple(SimpleNamespace(speed=v, speed_sem=s, frequency_hz=100.0 + 10 * i, flags=())
                                     for i, (v, s) in enumerate(zip(speeds, sems, strict=True))))

    sem = [0.001] * 7
    tied = curve([0.01, 0.05, 0.108, 0.04, 0.02, 0.100, 0.03], [0.0, 0.0, 0.0035, 0.0, 0.0, 0.0048, 0.0])
    assert tied.peak == 2 and tied.tied_peaks == (5,)
    (flag,) = [f for f in tied.flags if f.name == "peak_ambiguous"]
    assert flag.value == 150.0 and flag.limit == 120.0 and "ties" in flag.reason
    assert curve([0.01, 0.05, 0.108, 0.04, 0.02, 0.090, 0.03], sem).tied_peaks == ()  # 18 sigma lower
    assert curve([0.01, 0.107, 0.108, 0.04, 0.02, 0.03, 0.01], sem).tied_peaks == ()  # a neighbour: one peak
    assert "peak_ambiguous" not in {f.name for f in curve([0.01, 0.05, 0.108, 0.04, 0.02, 0.09, 0.03], sem).flags}
