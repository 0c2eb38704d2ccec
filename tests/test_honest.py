"""Issue 19: every command honest and friendly. One test per case of the issue's "Why": a flag present
with its value and limit, a one-line refusal with exit 2 and nothing written, no hang; plus the help of
every option, short flag lines and no module names in what a user reads. In-process CLI calls, small
problems (the whole file runs in well under a minute on two cores)."""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np
import pytest

from softbot import validity
from softbot.interfaces.cli.main import build_parser, main
from softbot.results import Flag

ROOT = Path(__file__).resolve().parents[1]
BRISTLE = ROOT / "examples" / "bristle_robot.toml"
CRAWLER = ROOT / "examples" / "piezo_crawler.toml"
BLOCK = ["block", "--D", "0.31mm", "--L", "10mm", "--lambda1", "1.5", "--voltage", "1kV"]


def _one_line_refusal(capsys: pytest.CaptureFixture[str], argv: list[str], needle: str) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and needle in err, err
    assert "Traceback" not in err and len(err) < 400
    return err


# --- flags go wherever the number goes ------------------------------------------------------------------

def test_a_grasp_carries_its_fingers_breakdown_flag_computed_from_the_angles() -> None:
    """block_flags without a field computes E = V λ1(θ) λpre2 / t0 itself: what grasp and design gripper
    rest on. Checked against the closed form at one point of an ID-36 finger at 2.8 kV."""
    from softbot.analyses.block_envelope import block_flags
    from softbot.components.block_defaults import PAPER_DEFAULTS as P
    from softbot.models.designs import design

    D, L, lam = design(36)
    b = {"D": D, "L": L, "lambda1": lam}
    theta = np.array([[0.05, 0.08]])
    flags = {f.name: f for f in block_flags([b, b], np.array([2800.0]), 0.04, theta)}
    lp1, lp2 = P["A_lambda1"] * lam, P["A_lambda2"] * P["stretch_product"] / lam
    l1 = lp1 - P["h_c"] * theta[0] / (L / lp1)
    expected = float(np.max(2800.0 * l1 * lp2 / P["t0"]))
    f = flags["above_breakdown"]
    assert f.limit == P["E_breakdown"] and math.isclose(f.value, expected, rel_tol=1e-9)
    assert f.value > 1.2 * f.limit  # the case: about 110 V/um against 80 V/um


def test_a_bend_beyond_the_caps_geometry_is_flagged_with_its_closed_form() -> None:
    from softbot.analyses.block_envelope import block_flags

    b = {"D": 0.31e-3, "L": 10e-3, "lambda1": 1.5}
    th = np.radians(-452.7)  # the 30 kV bend: past the rod-side contact at L / (d_cap/2 - h)
    f = {x.name: x for x in block_flags([b], np.array([2800.0]), 0.0, np.array([th]))}["caps_collide"]
    assert math.isclose(f.value, abs(th) * (12.5e-3 - 8e-3) / 10e-3, rel_tol=1e-12) and f.limit == 1.0
    ok = block_flags([b], np.array([0.0]), 0.0, np.array([np.radians(20.0)]))  # 20 deg < 28 deg film side
    assert "caps_collide" not in {x.name for x in ok}


def test_friction_beyond_dry_contact_is_flagged_and_a_huge_member_refused() -> None:
    f = validity.check("blocks", {"friction": 50.0})
    assert [x.name for x in f] == ["friction_implausible"] and f[0].value == 50 and f[0].limit == 2
    assert validity.check("blocks", {"friction": 0.5}) == ()
    from softbot.errors import InputError

    with pytest.raises(InputError, match="no robot frame has a member this long"):
        validity.check("frame", {"member_length": [1e-3, 1e297]}, {"member_length": "members.arch"})


def test_a_fit_that_misses_its_target_says_so_and_identifies_nothing(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["fit", str(BRISTLE), "--free", "L_BD", "--target", "f1=2000 Hz", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    names = {f["name"]: f for f in out["flags"]}
    assert {"fit_at_bound", "target_unreached"} <= set(names)
    assert names["target_unreached"]["limit"] == 2000.0 and names["target_unreached"]["value"] < 100.0
    assert out["identifiable"]["parameters"] == {"L_BD": False} and out["identifiable"]["reached"] is False
    assert out["stderr"]["L_BD"] is None  # no finite standard error for what nothing identifies
    assert "termination condition" not in out["message"] and "edge of the search range" in out["message"]


def test_response_carries_the_sag_flags_modes_gives(capsys: pytest.CaptureFixture[str]) -> None:
    argv = [str(BRISTLE), "--set", "payload=100kg", "--json"]
    assert main(["modes", *argv]) == 0
    sag = {f["name"] for f in json.loads(capsys.readouterr().out)["flags"]}
    assert main(["response", *argv, "--freq", "10:20:5Hz"]) == 0
    resp = json.loads(capsys.readouterr().out)["flags"]
    assert sag and sag <= {f["name"] for f in resp}
    assert any(f["reason"].startswith("under its own weight and payload") for f in resp)


def test_modes_of_a_free_frame_are_its_rigid_body_and_elastic_modes(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["modes", str(CRAWLER), "--n", "3", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    f = np.array(out["frequencies_hz"])
    assert out["rigid_body_modes"] == 3 and len(f) == 3 and np.all(f > 1.0) and np.all(np.diff(f) > 0)
    assert out["converged"] and out["residual"] < 1e-6  # K φ = ω² M φ of each elastic mode
    from softbot.analyses import gait
    from softbot.robotfile.document import load_robot_file
    from softbot.studies.kinds.walk_answers import load

    walk_f = gait.natural_frequencies_hz(gait.prepare(load(load_robot_file(str(CRAWLER)))))
    walk_f = np.asarray(walk_f)[np.asarray(walk_f) > 1e-6]
    assert np.allclose(f, walk_f[:3], rtol=1e-6)  # the same free-frame modes walk prints


def test_a_reproduce_row_shows_the_flags_of_its_run() -> None:
    from softbot.studies.papers.reproduce import Row

    r = Row("x", 1.0, 1.0, "", "-", True, flags=(Flag("above_breakdown", 1.1e8, 8e7, "r"),))
    assert r.flags[0].name == "above_breakdown"  # the building-blocks rows are filled by their run


# --- no hangs, refusals before any work ---------------------------------------------------------------

def test_a_200_block_chain_is_refused_in_seconds(capsys: pytest.CaptureFixture[str]) -> None:
    t0 = time.perf_counter()
    err = _one_line_refusal(capsys, ["chain", "--ids", ",".join(["36"] * 200)], "at most 64")
    assert "--ids" in err and time.perf_counter() - t0 < 10.0


@pytest.mark.parametrize("argv", [
    [*BLOCK, "--plot", "{p}"],
    ["modes", str(BRISTLE), "--plot", "{p}"],
    ["table", "--out", "{p}"],
    ["response", str(BRISTLE), "--out", "{p}"],
    ["walk", str(CRAWLER), "--animate", "{p}"],
    ["sweep", str(BRISTLE), "--over", "payload=0,2g", "--out", "{p}"],
    ["demo", "--out", "{p}"],
])
@pytest.mark.parametrize("place", ["/proc/x.png", "/nonexistent_dir_softbot_test/x.png", "{tmp}/missing/x.png"])
def test_an_output_that_cannot_be_written_is_refused_before_any_work(
        capsys: pytest.CaptureFixture[str], tmp_path: Path, argv: list[str], place: str) -> None:
    path = place.format(tmp=tmp_path)
    ext = {"table": ".csv", "response": ".csv", "walk": ".gif", "sweep": ".csv", "demo": ""}.get(argv[0], ".png")
    path = path.removesuffix(".png") + ext
    t0 = time.perf_counter()
    err = _one_line_refusal(capsys, [a.replace("{p}", path) for a in argv], "cannot write")
    assert time.perf_counter() - t0 < 10.0
    assert not Path("/nonexistent_dir_softbot_test").exists() and not (tmp_path / "missing").exists()
    assert list(tmp_path.iterdir()) == [] and "softbot." not in err


def test_the_old_csv_spelling_still_works_and_says_it_is_old(capsys: pytest.CaptureFixture[str],
                                                             tmp_path: Path) -> None:
    assert main(["response", str(BRISTLE), "--freq", "10:20:5Hz", "--csv", str(tmp_path / "r.csv")]) == 0
    assert (tmp_path / "r.csv").read_text().splitlines()[0] == "freq [Hz],displacement [m],speed [m/s]"
    assert "mm/s" in capsys.readouterr().out
    with pytest.raises(SystemExit):
        main(["response", "--help"])
    assert "--csv is the old spelling" in " ".join(capsys.readouterr().out.split())


# --- readable output ----------------------------------------------------------------------------------

def _every_parser() -> list[tuple[str, argparse.ArgumentParser]]:
    out: list[tuple[str, argparse.ArgumentParser]] = []

    def walk(p: argparse.ArgumentParser, name: str) -> None:
        out.append((name, p))
        for a in p._actions:
            if isinstance(a, argparse._SubParsersAction):
                for n, sp in a.choices.items():
                    walk(sp, f"{name} {n}")

    walk(build_parser(), "softbot")
    return out


def test_every_commands_help_documents_every_option() -> None:
    missing = []
    for name, p in _every_parser():
        text = " ".join(p.format_help().split())
        for a in p._actions:
            if isinstance(a, argparse._HelpAction | argparse._SubParsersAction):
                continue
            if not (a.help and a.help.strip()):
                missing.append(f"{name} {a.option_strings or a.dest}")
            for opt in a.option_strings:
                assert opt in text, f"{name}: {opt} not in its --help"
    assert not missing, missing


def test_set_examples_are_the_commands_own() -> None:
    for name, p in _every_parser():
        for a in p._actions:
            if "--set" in a.option_strings and name.split()[1] in ("modes", "response", "walk", "sweep", "fit"):
                assert "t0=50um" not in a.help and "payload=9g" in a.help, name


def test_every_flag_line_is_short_and_names_no_module() -> None:
    """Every bound of every envelope, crossed: its table line <= 120 characters; neither the line nor
    the full reason (--json) names a softbot module."""
    for fam in validity.families():
        for b in validity.bounds(fam):
            if b.kind != "validity":
                continue
            lim = b.limit if b.limit is not None else 8e7
            value = lim * 3 + 1 if b.side == "max" else lim - 3 * abs(lim) - 1
            f = Flag(b.name, value, lim, f"{b.quantity.name} = {value}: {b.reason} (source: {b.source})")
            line = validity.short_line(f)
            assert line.startswith(f"flag {b.name}: {b.quantity.name} = ") and len(line) <= 120, line
            assert "softbot." not in line and "softbot." not in b.reason and "softbot." not in b.source, b.name
    nan = validity.short_line(Flag("stance_slips", math.nan, math.nan, "the stance foot slips; more"))
    assert "nan" not in nan and len(nan) <= 120


def test_a_flagged_block_table_has_short_lines_and_the_load_as_typed(capsys: pytest.CaptureFixture[str]) -> None:
    assert main([*BLOCK[:-1], "3.5kV", "--load", "3g"]) == 0
    out = capsys.readouterr().out
    flags = [ln for ln in out.splitlines() if ln.startswith("flag ")]
    assert flags and all(len(ln) <= 120 for ln in flags)
    assert "flag voltage_above_calibrated: voltage = 3.5 kV, must be <= 2.8 kV" in out
    assert "load 3g" in out and "softbot." not in out and "(flagged)" not in out


def test_the_chain_json_echoes_the_force(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["chain", "--ids", "63", "--voltage", "0kV", "--force", "0,0,-0.01N", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["force_N"] == [0.0, 0.0, -0.01]


def test_progress_is_quiet_off_a_terminal_and_with_quiet(capsys: pytest.CaptureFixture[str]) -> None:
    from softbot.interfaces.cli.common import working

    with working("softbot x: computing") as w:
        assert w._status is None  # pytest's stderr is not a terminal
    assert main([*BLOCK, "--quiet", "--json"]) == 0
    assert capsys.readouterr().err == ""


def test_a_drive_faster_than_every_retained_mode_is_flagged(capsys: pytest.CaptureFixture[str]) -> None:
    """`walk --freq 1MHz` was a steady gait with no flag, 800x above the highest retained mode."""
    argv = ["walk", str(CRAWLER), "--cycles", "4", "--json"]
    assert main([*argv, "--freq", "1MHz"]) == 0
    flags = {f["name"]: f for f in json.loads(capsys.readouterr().out)["flags"]}
    assert "drive_above_modes" in flags and flags["drive_above_modes"]["value"] > 100.0
    assert flags["drive_above_modes"]["limit"] == 1.0
    assert main([*argv, "--freq", "240Hz"]) == 0  # a drive below the retained modes is not flagged
    assert "drive_above_modes" not in {f["name"] for f in json.loads(capsys.readouterr().out)["flags"]}
