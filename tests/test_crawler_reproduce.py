"""softbot reproduce piezo-crawler: the paper's stated numbers beside softbot's, judged honestly."""

from __future__ import annotations

import importlib.util
import json

import pytest

import softbot  # noqa: F401
from softbot.interfaces.cli import main as cli_main
from softbot.studies.reproduce import piezo_crawler as rep


@pytest.fixture(scope="module")
def rows():
    return {r.quantity: r for r in rep.run()}


def test_friction_differences_are_the_papers(rows):
    for angle, diff in ((30, 1.4251), (40, 0.8135), (50, 0.6268), (60, 0.1667)):
        r = rows[f"friction difference, spike {angle} deg"]
        assert r.softbot == pytest.approx(diff, abs=5e-4) and r.within


def test_threshold_voltage_within_stated_tolerance_and_the_robot_jumps(rows):
    # paper: no motion below 40 V. Tolerance: the 10 V grid plus the inferred damping and adhesive.
    thr = rows["threshold voltage (no motion below)"]
    assert thr.softbot is not None and abs(thr.softbot - 40.0) <= 20.0
    # the paper sees the robot jump within 0-400 V; softbot must detect lift-off in that range too
    # (where it starts is in the table: softbot's onset is lower than the paper's)
    assert rows["lowest voltage with lift-off (jumping)"].softbot is not None


def test_leg_angle_trend_at_resonance_holds(rows):
    assert rows["speed falls as leg angle grows (each length, at resonance)"].within is True


def test_within_is_computed_not_asserted(rows):
    for r in rows.values():
        if r.paper is None or r.softbot is None or not r.tolerance.startswith("±"):
            continue
        tol = r.tolerance[1:].strip()
        if tol.endswith("%"):
            limit = float(tol[:-1]) / 100 * abs(r.paper)
        else:
            limit = float(tol.split()[0])
        assert r.within == (abs(r.softbot - r.paper) <= limit + 1e-12), r.quantity
    # the paper's 178.68 mm/s is far from softbot's prediction, and the table says so
    assert rows["speed, fastest prototype, 120 V 240 Hz"].within is False


def test_cli_reproduce_json(monkeypatch, capsys):
    present = [c for c in cli_main.COMMANDS if importlib.util.find_spec(f"softbot.interfaces.cli.{c}")]
    monkeypatch.setattr(cli_main, "COMMANDS", present)
    assert cli_main.main(["reproduce", "piezo-crawler", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["study"] == "piezo-crawler" and len(out["rows"]) >= 10
