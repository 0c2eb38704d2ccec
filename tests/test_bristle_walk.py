"""The bristle robot of Calabrese et al. (2019) on its pads, through softbot's walking engine
(softbot.studies.bristle_walk): symmetry, the direction of travel, the pads, and the speed against the
measured peak. The friction pairs are the REPRESENTATIVE entries of bristle_pads.toml (not measured)."""

from __future__ import annotations

import copy
import importlib.util
import json

import numpy as np
import pytest

import softbot  # noqa: F401
from softbot.interfaces.cli import main as cli_main
from softbot.studies import bristle_walk as bw
from softbot.studies.reproduce.bristle_robot import example_path, load_doc

# Frequencies outside the band where the body flies with the steel pads (14.5-21 Hz).
CALM = [10.0, 23.0]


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
    f = [10.0, 17.0, 23.0, 28.0]
    iso = bw.speeds(bw.with_friction(robot, bw.ratio_pair(1.0)), f)
    steel = bw.speeds(robot, f)
    for g, s in zip(iso, steel, strict=True):
        assert abs(g.speed) < 2e-3 * abs(s.speed)
        assert abs(g.step_mean[0] + g.step_mean[1]) < 2e-3 * abs(s.step_mean[0])
        assert g.regime != "stuck" and not g.jumping and abs(g.energy_residual) < 1e-6


def test_anisotropy_moves_toward_lower_friction(robot) -> None:
    # steel pair: lower friction forward (0.30 vs 0.90) -> +x; the mirrored pair -> -x, same speed
    sf, sb, kf, kb = bw.pair(bw.STEEL)
    fwd = bw.speeds(robot, CALM)
    back = bw.speeds(bw.with_friction(robot, (sb, sf, kb, kf)), CALM)
    for g, h in zip(fwd, back, strict=True):
        assert g.speed > 5e-3  # mm/s scale and more: 26 mm/s at 10 Hz, 50 mm/s at 23 Hz
        assert h.speed == pytest.approx(-g.speed, rel=0.02)


def test_resin_pads_barely_move_and_the_reversal_walks_backwards(robot) -> None:
    # resin pair (ratio 1.1, backward > forward): an order below the steel pads outside the flight band;
    # the conjectured reversal above 35 deg (forward > backward) walks the other way (10 Hz: 26.6, 3.1,
    # -3.1 mm/s; 28 Hz: 32.5, 1.3, -1.3 mm/s)
    # (400 steps per cycle: a small difference of large slips, bristle_walk.FINE_STEPS)
    f, n = [10.0, 28.0], bw.FINE_STEPS
    steel = np.array([g.speed for g in bw.speeds(robot, f, steps=n)])
    resin = np.array([g.speed for g in bw.speeds(bw.with_friction(robot, bw.pair(bw.RESIN)), f, steps=n)])
    rev = np.array([g.speed for g in bw.speeds(bw.with_friction(robot, bw.pair(bw.REVERSED)), f, steps=n)])
    assert np.all(resin > 0) and np.all(resin < 0.2 * steel)
    assert np.all(rev < 0)
    # a mirror pair mirrors a steady gait (10 Hz); at 28 Hz the body flies and the gait is chaotic
    # (steady: false), so only the direction is robust there (-1.8 against 2.7 mm/s in one run)
    assert rev[0] == pytest.approx(-resin[0], rel=0.05)


def test_speed_grows_with_the_anisotropy_ratio(robot) -> None:
    s = bw.anisotropy_sensitivity(ratios=(1.1, 1.5, 3.0), freqs=[23.0])["speed_m_s"][:, 0]
    assert np.all(np.diff(s) > 0) and s[0] > 0


def test_study_settings_agree_with_the_files(robot) -> None:
    # the studies use 200 steps and 24 (8 measured) cycles; the file 400 steps and 40 (10)
    f = [17.0, 23.0]
    fast = [g.speed for g in bw.speeds(robot, f)]
    full = [g.speed for g in bw.speeds(robot, f, steps=400, cycles=40, measure=10)]
    assert fast == pytest.approx(full, rel=0.03)


@pytest.fixture(scope="module")
def curve():
    return bw.speed_curve("onoff", freqs=np.arange(12.0, 28.01, 0.5))


def test_peak_speed_within_a_factor_2_of_measured_4_7_cm_s(curve) -> None:
    # a prediction with the representative steel pair (not tuned); the same factor-2 tolerance as the
    # Eq. 17 row of the reproduction: 7.68 cm/s at 15.5 Hz (on/off, 0.25 N); 4.99 cm/s at 23 Hz
    assert 0.047 / 2 <= curve["peak_speed_m_s"] <= 0.047 * 2
    assert np.all(curve["speed_m_s"] > 0)


@pytest.mark.xfail(
    strict=True,
    reason="the walking engine's speed peaks at 15.5 Hz (on/off, 0.25 N; a flat top 15-18.5 Hz; sine 0.125 N: "
    "16.5 Hz) against the "
    "measured 23 Hz: on point feet at A, A' that slide, the robot's symmetric fundamental is 16.96 Hz, "
    "not the 22.79 Hz of the paper's static scheme (rollers at D, D') from which L_BD is identified; "
    "pads held flat along A-B would put it at 57.1 Hz (docs/bristle_robot.md)",
)
def test_walking_speed_peak_within_2_hz_of_23_hz(curve) -> None:
    assert abs(curve["peak_freq_hz"] - 23.0) <= 2.0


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
    assert out["speed_mm_s"] > 0 and out["free_modes_hz"][0] == pytest.approx(22.85, abs=0.05)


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
