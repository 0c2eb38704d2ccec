"""The bristle robot of Calabrese et al. (2019) on its pads, through softbot's walking engine
(softbot.studies.papers.bristle_walk): symmetry, the direction of travel, the pads, and the speed against the
measured peak. The friction pairs are the REPRESENTATIVE entries of bristle_pads.toml (not measured)."""

from __future__ import annotations

import copy
import importlib.util
import json

import numpy as np
import pytest

import softbot  # noqa: F401
from softbot.interfaces.cli import main as cli_main
from softbot.studies.papers import bristle_walk as bw
from softbot.studies.papers.reproduce.bristle_robot import example_path, load_doc

# One batch shape and one engine setting for the physics checks (one compilation): below, near and
# above the resonance; 24 cycles of which the last 8 are measured (the gaits are periodic).
F4 = [10.0, 17.0, 23.0, 28.0]


def speeds(r, **kw):
    return bw.speeds(r, F4, cycles=24, measure=8, **kw)


@pytest.fixture(scope="module")
def robot():
    return bw.robot()


@pytest.fixture
def cli(monkeypatch):
    present = [c for c in cli_main.COMMANDS if importlib.util.find_spec(f"softbot.interfaces.cli.{c}")]
    monkeypatch.setattr(cli_main, "COMMANDS", present)
    return cli_main.main


def test_zero_anisotropy_does_not_move(robot) -> None:
    # isotropic pads (mu_b = mu_f = 0.90, the steel grip), a mirror-symmetric robot and drive: no net
    # motion (below 0.2 % of the steel pads' speed), the feet mirror each other. Isotropic pads of LOW
    # friction (0.3-0.4) let the body fly at 17-23 Hz; there the symmetric gait is unstable and the robot
    # wanders, ~1 cm/s over 10 cycles, in a direction round-off picks (docs/bristle_robot.md): not tested.
    iso = speeds(bw.with_friction(robot, bw.ratio_pair(1.0)))
    steel = speeds(robot)
    for g, s in zip(iso, steel, strict=True):
        assert abs(g.speed) < 2e-3 * abs(s.speed)
        assert abs(g.step_mean[0] + g.step_mean[1]) < 2e-3 * abs(s.step_mean[0])
        assert g.regime != "stuck" and not g.jumping and abs(g.energy_residual) < 1e-6


def test_anisotropy_moves_toward_lower_friction(robot) -> None:
    # steel pair: lower friction forward (0.30 vs 0.90) -> +x; the mirrored pair -> -x, same speed
    sf, sb, kf, kb = bw.pair(bw.STEEL)
    fwd = speeds(robot)
    back = speeds(bw.with_friction(robot, (sb, sf, kb, kf)))
    for g, h in zip(fwd, back, strict=True):
        assert g.speed > 5e-3  # cm/s: 17 mm/s at 10 Hz, 127 mm/s at 23 Hz
        assert h.speed == pytest.approx(-g.speed, rel=0.02)


def test_resin_pads_barely_move_and_the_reversal_walks_backwards(robot) -> None:
    # resin pair (ratio 1.1, backward > forward): forward, far below the steel pads (ratio 3): at most
    # 21 % of their speed, at the resonance (docs); the conjectured reversal above 35 deg (forward >
    # backward) walks the other way at the mirrored speed
    steel = np.array([g.speed for g in speeds(robot)])
    resin = np.array([g.speed for g in speeds(bw.with_friction(robot, bw.pair(bw.RESIN)))])
    rev = np.array([g.speed for g in speeds(bw.with_friction(robot, bw.pair(bw.REVERSED)))])
    assert np.all(resin > 0) and np.all(resin < 0.25 * steel)
    assert np.all(rev < 0)
    assert rev == pytest.approx(-resin, rel=0.05)  # a mirror pair mirrors a periodic gait


def test_speed_grows_with_the_anisotropy_ratio(robot) -> None:
    s = bw.anisotropy_sensitivity(ratios=(1.1, 1.5, 3.0), freqs=F4, cycles=24, measure=8)["speed_m_s"][:, 2]
    assert np.all(np.diff(s) > 0) and s[0] > 0  # at 23 Hz


def test_study_time_step_is_converged_and_resolves_the_modes(robot) -> None:
    # the studies' step (omega_max h <= 0.45 at the lowest frequency) against half of it: a convergence
    # check (the trapezoidal rule's period error (omega h)^2 / 12 is 1.7 % at the top mode), not digits
    base = speeds(robot)
    fine = speeds(robot, steps=2 * base[0].steps_per_cycle)
    for g, h in zip(base, fine, strict=True):
        assert g.speed == pytest.approx(h.speed, rel=0.02)
        assert not {fl.name for fl in g.flags} & {"modes_unresolved", "stance_slips", "not_steady"}


@pytest.fixture(scope="module")
def curve(bristle_walk_computed):
    # the reproduction's curve, 5-30 Hz every 0.5 Hz: the session's one run of it (its peak rerun at half the step)
    return bristle_walk_computed["onoff"]


def test_walking_speed_peak_within_2_hz_of_23_hz(curve) -> None:
    # with the pads under D (the identified layout) the robot on its pads resonates where the supported
    # frame does (22.79 Hz), and the speed peaks there (22.5 Hz; a prediction)
    assert abs(curve["peak_freq_hz"] - 23.0) <= 2.0 and not curve["peak_at_edge"]
    assert np.all(curve["speed_m_s"] > 0)


@pytest.mark.xfail(
    strict=True,
    reason="with the representative steel pair (ratio 3, not measured) and the stated 0.25 N on/off drive the "
    "walking engine's peak speed is about 13 cm/s against the measured 4.7 cm/s (a factor 2.8): the runs are "
    "outside the linear model (deflection_not_small 1.4 against 0.5) and the body hops above 20 Hz "
    "(docs/bristle_robot.md)",
)
def test_peak_speed_within_a_factor_2_of_measured_4_7_cm_s(curve) -> None:
    assert 0.047 / 2 <= curve["peak_speed_m_s"] <= 0.047 * 2


def test_walking_tables_do_not_change_modes_or_response() -> None:
    from softbot.analyses.frame_response import response as frame_response
    from softbot.analyses.modes import modes
    from softbot.robotfile.frame_robot import load as load_frame

    doc = load_doc()
    bare = {k: v for k, v in copy.deepcopy(doc).items() if k not in ("actuators", "feet", "walk")}
    bare["parameters"] = {k: v for k, v in bare["parameters"].items() if k not in ("dea_force", "frequency")}
    a, b = load_frame(doc), load_frame(bare)
    assert modes(a.model, n=3).frequencies_hz == pytest.approx(modes(b.model, n=3).frequencies_hz, rel=1e-12)
    f = np.arange(20.0, 26.0, 0.5)
    assert frame_response(a, f).speed_m_s == pytest.approx(frame_response(b, f).speed_m_s, rel=1e-12)


def test_walk_cli_json(cli, capsys) -> None:
    assert cli(["walk", str(example_path()), "--freq", "23Hz", "--cycles", "12", "--steps", "100", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["amplitude_unit"] == "N" and out["amplitude"] == pytest.approx(0.25)
    # in flight the robot's fundamental is near the supported one (22.79 Hz): the pads under D
    assert out["speed_mm_s"] > 0 and out["free_modes_hz"][0] == pytest.approx(22.79, rel=0.05)


@pytest.mark.parametrize(
    "args,needle",
    [
        (["--set", "frequency=-5Hz"], "frequency"),
        (["--amplitude", "3 mm"], "--amplitude"),
        (["--voltage", "100V"], "--voltage"),
        (["--set", "dea_force=2 kg"], "dea_force"),
    ],
)
def test_walk_bad_input_one_line_exit_2(cli, capsys, args, needle) -> None:
    assert cli(["walk", str(example_path()), *args]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and needle in err and "Traceback" not in err
