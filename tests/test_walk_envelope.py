"""A walk's small-deflection flags (softbot.analyses.gait.deflection_flags, frame_envelope.walk_values):
the stance's sag and the elastic stroke over the measured cycles, against frame.toml's
deflection_not_small (w/t <= 0.5) and rotation_not_small (0.1 rad), the rigid travel apart; and the
flags in ``softbot walk``'s answers (table, --json, a frequency range)."""

from __future__ import annotations

import importlib.util
import json
import math
from pathlib import Path

import numpy as np
import pytest

import softbot  # noqa: F401
from softbot import validity
from softbot.analyses import frame_envelope as fe
from softbot.analyses import gait
from softbot.interfaces.cli import main as cli_main
from softbot.robotfile.document import load_robot_file
from softbot.studies.kinds.walk_answers import load

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
CRAWLER = EXAMPLES / "piezo_crawler.toml"
BRISTLE = EXAMPLES / "bristle_robot.toml"
DEFLECTION = ("deflection_not_small", "rotation_not_small")
# A quasi-static drive of the crawler (its first free mode is at 76 Hz): the feet stay on the ground, the
# frame follows the drive's static shape, so the stroke is what a linear static estimate says.
SLOW_HZ, SLOW = 2.0, {"steps_per_cycle": 400, "cycles": 6, "measure_cycles": 2}


@pytest.fixture(scope="module")
def crawler():
    return gait.prepare(load(load_robot_file(CRAWLER)))


@pytest.fixture(scope="module")
def normal(crawler):
    """The crawler at its own drive (120 V, 240 Hz, the file's 40 cycles, 10 measured)."""
    return gait.walk(crawler.robot, prepared=crawler, trajectories=True)


@pytest.fixture
def cli(monkeypatch):
    present = [c for c in cli_main.COMMANDS if importlib.util.find_spec(f"softbot.interfaces.cli.{c}")]
    monkeypatch.setattr(cli_main, "COMMANDS", present)
    return cli_main.main


def _names(flags) -> set[str]:
    return {f.name for f in flags}


def _elastic(p: gait.Prepared) -> np.ndarray:
    return np.array([k != "rigid" for k in p.reduced.kind])


def _static_per_volt(p: gait.Prepared) -> np.ndarray:
    """The free frame's static elastic response to 1 V of drive (modal: b_k / omega_k^2, no contact)."""
    el = _elastic(p)
    q = np.zeros(p.reduced.n)
    q[el] = p.b[el] / p.reduced.omega[el] ** 2
    return q


def _ratio(p: gait.Prepared, q: np.ndarray) -> float:
    """The elastic w/t of the states ``q`` alone (gait.deflection adds the stance)."""
    return fe.walk_values(p.robot.model, p.reduced, np.atleast_2d(q))["deflection_ratio"]


def _estimate(p: gait.Prepared, volts: float) -> float:
    """The linear static estimate of a quasi-static walk's w/t: the stance plus the free frame's static
    stroke, at either extreme of the drive."""
    q1 = _static_per_volt(p)
    return max(_ratio(p, p.q0 + s * volts * q1) for s in (-1, 1))


def _volts_for(p: gait.Prepared, target: float) -> float:
    """The drive whose estimated w/t is ``target``: the stance's plus the stroke's, linear in volts."""
    return (target - _ratio(p, p.q0)) / _ratio(p, _static_per_volt(p))


def _total_ratio(p: gait.Prepared, q: np.ndarray) -> float:
    """The largest nodal displacement from the undeformed frame, rigid travel included, over the depth."""
    u = (np.atleast_2d(q) @ p.reduced.basis.T).reshape(len(np.atleast_2d(q)), -1, 3)
    return float(np.max(np.hypot(u[..., 0], u[..., 1]))) / float(np.min(p.robot.model.element_thickness))


# ---- the split: rigid motion does not count, the fast path is the definition

def test_rigid_travel_is_no_deflection_and_a_pitch_is_a_rotation(crawler):
    rigid = ~_elastic(crawler)
    B, M = crawler.reduced.basis, crawler.robot.model.M
    mt = crawler.robot.model.total_mass
    q = np.zeros((3, crawler.reduced.n))
    # 50 mm forward, 10 mm up (the rigid coordinates are mass-normalised: x = q / sqrt(m))
    q[0, 0], q[1, 1] = 0.05 * math.sqrt(mt), 0.01 * math.sqrt(mt)
    q[2, 2] = 0.2 / B[2, 2]  # a rigid pitch of 0.2 rad
    assert np.max(np.abs((q[:1] @ B.T)[:, 0::3])) == pytest.approx(0.05, rel=1e-9)
    depth = float(np.min(crawler.robot.model.element_thickness))  # about 2 mm
    assert _total_ratio(crawler, q[:1]) == pytest.approx(0.05 / depth, rel=1e-9) and 0.05 / depth > 20
    v = fe.walk_values(crawler.robot.model, crawler.reduced, q)
    assert v["deflection_ratio"] < 1e-9, v
    assert v["rotation"] == pytest.approx(0.2, rel=1e-9)
    assert _names(validity.check("frame", v)) == {"rotation_not_small"}
    assert rigid.sum() == 3 and np.allclose(B[:, rigid].T @ M @ B[:, ~rigid], 0.0, atol=1e-9)


def test_the_fast_path_is_the_elastic_motion_it_documents(crawler):
    rng = np.random.default_rng(3)
    q = rng.normal(size=(700, crawler.reduced.n)) * 1e-4  # more rows than one BLAS block
    fast = fe.walk_values(crawler.robot.model, crawler.reduced, q)
    slow = fe.deflection_values(crawler.robot.model, fe.elastic_motion(crawler.reduced, q))
    assert fast == pytest.approx(slow, rel=1e-12)
    assert fast["deflection_ratio"] > 0 and fast["rotation"] > 0


# ---- the crawler's walks

def test_the_crawler_at_its_drive_is_inside_and_its_stroke_is_sensible(crawler, normal):
    assert not _names(normal.flags) & set(DEFLECTION), normal.flags
    v = gait.deflection(crawler, normal.trajectories["q"])
    stance = gait.deflection(crawler, np.zeros((0, crawler.reduced.n)))
    # the free frame's harmonic elastic response to the same drive (no ground): the contact reshapes
    # the motion (the feet land and are held), it does not make it ten times larger or smaller
    w = 2 * math.pi * normal.frequency_hz
    el = _elastic(crawler)
    H = np.zeros(crawler.reduced.n, complex)
    c = np.diag(gait.damping_at(crawler, normal.frequency_hz))
    H[el] = crawler.b[el] / (crawler.reduced.omega[el] ** 2 - w**2 + 1j * w * c[el])
    phase = np.exp(1j * np.linspace(0, 2 * math.pi, 200, endpoint=False))
    free = gait.deflection(crawler, crawler.q0 + normal.amplitude * np.real(H[None] * phase[:, None]))
    msg = f"walk {v}, stance {stance}, free harmonic {free}"
    assert 0.01 < stance["deflection_ratio"] < v["deflection_ratio"] < 0.2, msg
    assert 1 / 3 < v["deflection_ratio"] / free["deflection_ratio"] < 3, msg
    assert v["rotation"] < 0.02, msg


def test_a_drive_that_bends_the_legs_past_half_their_depth_is_flagged_where_the_estimate_says(crawler):
    inside, outside = _volts_for(crawler, 0.35), _volts_for(crawler, 1.0)
    assert _estimate(crawler, inside) == pytest.approx(0.35, rel=0.02)
    assert _estimate(crawler, outside) == pytest.approx(1.0, rel=0.02)
    g_in, g_out = gait.walk_batch(crawler, np.full(2, SLOW_HZ), np.array([inside, outside]),
                                  trajectories=False, **SLOW)
    assert g_in.regime != "stuck" and g_out.regime != "stuck"  # it walks
    assert not _names(g_in.flags) & set(DEFLECTION), g_in.flags
    flag = {f.name: f for f in g_out.flags}.get("deflection_not_small")
    assert flag is not None, g_out.flags
    msg = f"{outside:.0f} V: walk w/t {flag.value:.4g}, estimate {_estimate(crawler, outside):.4g}"
    assert flag.value == pytest.approx(_estimate(crawler, outside), rel=0.05), msg
    assert flag.limit == pytest.approx(0.5)
    # the name and reason `softbot response` gives for the same ratio (frame_envelope.deflection_flags)
    u = np.zeros(crawler.robot.model.n_dof)
    u[0] = flag.value * float(np.min(crawler.robot.model.element_thickness))
    same = {f.name: f.reason for f in fe.deflection_flags(crawler.robot.model, u)}
    assert same["deflection_not_small"] == flag.reason
    # and a sweep (which keeps outputs, not flag lists) records it as a yes/no output
    from softbot.studies.kinds.walk_answers import outputs_of

    assert outputs_of(g_out)["deflection_not_small"] is True and outputs_of(g_in)["deflection_not_small"] is False


def test_travelling_far_with_a_small_stroke_is_not_flagged(crawler, normal):
    far = gait.walk(crawler.robot, prepared=crawler, trajectories=True, cycles=200, measure_cycles=10)
    q = far.trajectories["q"]
    travel = float(far.trajectories["body_x"][-1])
    v, v40 = gait.deflection(crawler, q), gait.deflection(crawler, normal.trajectories["q"])
    msg = f"travel {1e3 * travel:.3g} mm, elastic {v}, 40 cycles {v40}, with the travel {_total_ratio(crawler, q):.3g}"
    assert travel > 10e-3 and _total_ratio(crawler, q) > 5.0, msg  # counted whole, the travel would flag
    assert not _names(far.flags) & set(DEFLECTION), msg
    assert v["deflection_ratio"] == pytest.approx(v40["deflection_ratio"], rel=0.1), msg  # the stroke, not the distance


def test_the_bristle_robot_at_its_drive_is_flagged():
    """Its first free mode (22.9 Hz) sits at its drive (23 Hz): `softbot response` already flags the
    static stroke (w/t 0.66); the walk's resonant stroke, on top of the stance, is larger still."""
    p = gait.prepare(load(load_robot_file(BRISTLE)))
    g = gait.walk(p.robot, prepared=p, trajectories=True)
    v = gait.deflection(p, g.trajectories["q"])
    stance = gait.deflection(p, np.zeros((0, p.reduced.n)))
    flag = {f.name: f for f in g.flags}.get("deflection_not_small")
    assert flag is not None and flag.value == pytest.approx(v["deflection_ratio"], rel=1e-12), (g.flags, v)
    assert 0.66 < v["deflection_ratio"] < 3.0 and stance["deflection_ratio"] < 0.5, (v, stance)


# ---- the CLI

def test_the_cli_carries_the_flag_in_json_table_and_range(crawler, cli, capsys):
    volts = _volts_for(crawler, 1.0)
    base = ["walk", str(CRAWLER), "--voltage", f"{volts:.0f}V", "--cycles", "6", "--steps", "400"]
    assert cli([*base, "--freq", f"{SLOW_HZ}Hz", "--json"]) == 0
    flags = {f["name"]: f for f in json.loads(capsys.readouterr().out)["flags"]}
    assert "deflection_not_small" in flags and flags["deflection_not_small"]["limit"] == pytest.approx(0.5)
    assert flags["deflection_not_small"]["value"] == pytest.approx(1.0, rel=0.05)
    assert cli([*base, "--freq", f"{SLOW_HZ}Hz"]) == 0
    assert "flag deflection_not_small: deflection_ratio = " in capsys.readouterr().out
    assert cli([*base, "--freq", "2:3:1Hz", "--json"]) == 0
    assert "deflection_not_small" in {f["name"] for f in json.loads(capsys.readouterr().out)["flags"]}
    assert cli([*base, "--freq", "2:3:1Hz"]) == 0  # the range's table: per frequency, and the reason once
    text = capsys.readouterr().out
    assert text.count("flag deflection_not_small: deflection_ratio = ") == 1
    assert text.split("peak:")[0].count("deflection_not_small") == 2  # a flags column: both frequencies
    assert cli(["walk", str(CRAWLER), "--json"]) == 0  # its own drive: inside
    assert not {f["name"] for f in json.loads(capsys.readouterr().out)["flags"]} & set(DEFLECTION)
