"""The validity envelope in the block commands' answers (issue 10: the new user's absurd inputs)."""

from __future__ import annotations

import json

import pytest

from softbot.interfaces.cli.main import main

BASE = ["block", "--D", "0.31mm", "--L", "10mm", "--lambda1", "1.8", "--voltage", "0,1kV", "--json"]


def _run(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, dict | None, str]:
    code = main(argv)
    out, err = capsys.readouterr()
    return code, (json.loads(out) if code == 0 and "--json" in argv else None), err


def _with(**opts: str) -> list[str]:
    argv = list(BASE)
    for k, v in opts.items():
        argv[argv.index(f"--{k}") + 1] = v
    return argv


def test_a_paper_block_in_range_has_no_flag(capsys):
    code, out, _ = _run(BASE, capsys)
    assert code == 0 and out is not None and out["flags"] == []


def test_a_rod_wider_than_its_cap_is_refused(capsys):
    code, _, err = _run(_with(D="0.31 furlongs"), capsys)
    assert code == 2 and err.count("\n") == 1
    assert "D:" in err and "cap" in err


@pytest.mark.parametrize(("opts", "names"), [
    ({"D": "5mm"}, {"rod_diameter_above_table", "rod_not_slender"}),
    ({"L": "0.1mm"}, {"caps_not_small", "free_length_below_table", "rod_not_slender"}),
    ({"L": "10m"}, {"free_length_above_table"}),
    ({"voltage": "0,4kV"}, {"voltage_above_calibrated"}),
])
def test_outside_the_model_is_answered_with_its_flags(opts, names, capsys):
    code, out, _ = _run(_with(**opts), capsys)
    assert code == 0 and out is not None
    got = {f["name"] for f in out["flags"]}
    assert names <= got, got
    for f in out["flags"]:
        assert f["reason"] and "source:" in f["reason"] and f["limit"] is not None


def test_a_heavy_load_is_flagged_and_slack_shown(capsys):
    code, out, _ = _run(BASE + ["--load", "3kg"], capsys)
    assert code == 0 and out is not None
    assert {"payload_above_calibrated", "slack"} <= {f["name"] for f in out["flags"]}


def test_the_table_prints_each_flag_under_it(capsys):
    code = main(_with(D="5mm")[:-1])
    out = capsys.readouterr().out
    assert code == 0 and "flag rod_diameter_above_table:" in out


def test_chain_and_grasp_carry_flags(capsys):
    code, out, _ = _run(["chain", "--ids", "63,35,4", "--voltage", "0,3kV", "--json"], capsys)
    assert code == 0 and out is not None and "voltage_above_calibrated" in {f["name"] for f in out["flags"]}
    code, out, _ = _run(["chain", "--ids", "63,35,4", "--voltage", "0,1kV", "--json"], capsys)
    assert code == 0 and out is not None and out["flags"] == []


def test_the_table_flags_voltages_and_loads_beyond_the_calibrated_ones(capsys):
    code, out, _ = _run(["table", "--voltage", "0,1kV", "--load", "0,6g", "--json"], capsys)
    assert code == 0 and out is not None
    assert not {"voltage_above_calibrated", "payload_above_calibrated"} & {f["name"] for f in out["flags"]}
    code, out, _ = _run(["table", "--voltage", "0,3kV", "--load", "0,30g", "--json"], capsys)
    assert code == 0 and out is not None
    assert {"voltage_above_calibrated", "payload_above_calibrated"} <= {f["name"] for f in out["flags"]}
