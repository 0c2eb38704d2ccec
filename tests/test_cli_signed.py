"""Negative quantities on the command line are values, and each command accepts or refuses their
sign in one line; an output place that cannot be written is refused before any work."""

from __future__ import annotations

from pathlib import Path

import pytest

import softbot  # noqa: F401
from softbot.interfaces.cli.main import _signed_values, main

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "piezo_crawler.toml"


def test_signed_values_join_their_option():
    assert _signed_values(["block", "--load", "-3g", "--D", "0.31mm"]) == ["block", "--load=-3g", "--D", "0.31mm"]
    assert _signed_values(["--voltage", "-.5kV"]) == ["--voltage=-.5kV"]
    # options, option values that merely contain a minus, and -h stay as they are
    assert _signed_values(["--set", "x=-3", "-h", "--json", "--plot", "a.png"]) == [
        "--set", "x=-3", "-h", "--json", "--plot", "a.png"]


@pytest.mark.parametrize("argv,needle", [
    (["block", "--D", "0.31mm", "--L", "10mm", "--lambda1", "1.5", "--load", "-3g"], "--load: loads must be >= 0"),
    (["block", "--D", "0.31mm", "--L", "10mm", "--lambda1", "1.5", "--voltage", "-3kV"], "--voltage"),
    (["walk", str(EXAMPLE), "--freq", "-5Hz"], "--freq: -5 Hz must be > 0 Hz (a drive frequency is positive"),
    (["walk", str(EXAMPLE), "--voltage", "-120V"], "--voltage: is an amplitude and must be >= 0"),
])
def test_negative_quantities_are_refused_in_one_line(capsys, argv, needle):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and needle in err and "expected one argument" not in err


def test_demo_into_an_unwritable_place_is_one_line_exit_2(capsys, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert main(["demo", "--out", str(blocker / "report")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--out: cannot write" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]
