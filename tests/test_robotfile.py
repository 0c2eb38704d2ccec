"""Robot files of kind ``chain``: a file gives exactly what the flags give, sweep and fit work on it,
and a bad file is refused with one line naming the field (without importing JAX)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from softbot.interfaces.cli.main import main
from softbot.robotfile.document import load_robot_file, with_values

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
FINGER = EXAMPLES / "finger_chain.toml"
GRIPPER = EXAMPLES / "gripper.toml"


def run(capsys, *argv):
    try:
        code = main([str(a) for a in argv])
    except SystemExit as e:
        code = e.code
    out, err = capsys.readouterr()
    return code, out, err


def test_chain_file_gives_exactly_the_flags_result(capsys):
    code, out, _ = run(capsys, "chain", FINGER, "--voltage", "0:2.8:0.4kV", "--json")
    code2, out2, _ = run(capsys, "chain", "--ids", "63,35,4", "--phi", "0deg", "--load", "3g",
                         "--voltage", "0:2.8:0.4kV", "--json")
    a, b = json.loads(out), json.loads(out2)
    assert code == code2 == 0
    assert a["theta_deg"] == b["theta_deg"] and a["tip_position_mm"] == b["tip_position_mm"]
    assert a["ids"] == [63, 35, 4] and a["load_N"] == b["load_N"]


def test_flags_override_the_file(capsys):
    code, out, _ = run(capsys, "chain", FINGER, "--ids", "4", "--load", "0g", "--voltage", "0,2.8kV", "--json")
    code2, out2, _ = run(capsys, "chain", "--ids", "4", "--voltage", "0,2.8kV", "--json")
    assert code == code2 == 0
    assert json.loads(out)["theta_deg"] == json.loads(out2)["theta_deg"]


def test_custom_blocks_equal_their_design_ids(tmp_path, capsys):
    p = tmp_path / "custom.toml"
    p.write_text('kind = "chain"\nblocks = [{ D = "0.44 mm", L = "12.5 mm", lambda1 = 2.1 }, 4]\n'
                 'voltage = "0,2 kV"\n[block]\nt0 = "50 um"\n')
    code, out, _ = run(capsys, "chain", p, "--json")
    code2, out2, _ = run(capsys, "chain", "--ids", "35,4", "--voltage", "0,2kV", "--set", "t0=50um", "--json")
    assert code == code2 == 0
    assert json.loads(out)["theta_deg"] == json.loads(out2)["theta_deg"]


def test_gripper_file_is_the_grasp_default(capsys):
    code, out, _ = run(capsys, "grasp", GRIPPER, "--voltage", "0:2.8:0.2kV", "--json")
    code2, out2, _ = run(capsys, "grasp", "--voltage", "0:2.8:0.2kV", "--json")
    assert code == code2 == 0
    assert json.loads(out) == json.loads(out2)


def test_sweep_over_a_chain_file_follows_the_ramp(capsys):
    code, out, _ = run(capsys, "sweep", FINGER, "--over", "voltage=0:2.8:1.4kV", "--json")
    assert code == 0
    d = json.loads(out)
    assert d["failed"] == [False, False, False]
    code, out2, _ = run(capsys, "chain", FINGER, "--voltage", "0:2.8:0.1kV", "--json")
    ramp = json.loads(out2)
    # the state at V is reached along a ramp of 0.1 kV steps, as the chain command follows its own
    for k, i in enumerate((0, 14, 28)):
        assert d["total_theta_deg"][k] == pytest.approx(ramp["total_theta_deg"][i], abs=1e-6)
        assert d["tip_z_mm"][k] == pytest.approx(ramp["tip_position_mm"][i][2], abs=1e-6)


def test_fit_on_a_chain_file_recovers_t0(tmp_path):
    from softbot.studies.engines.fit import evaluate, fit, parse_target

    p = tmp_path / "fit.toml"
    p.write_text('kind = "chain"\nblocks = [36, 36]\nvoltage = "2.8 kV"\n[block]\nt0 = "43.13 um"\n')
    doc = load_robot_file(p)
    truth = evaluate(with_values(doc, {"t0": "50 um"}), ["chain.total_theta", "chain.tip_x"])  # SI
    truth = {k.split(".")[1]: v for k, v in truth.items()}
    targets = [parse_target(f"chain.total_theta={truth['total_theta']!r} rad ± 1e-6 rad"),
               parse_target(f"chain.tip_x={truth['tip_x']!r} m ± 1e-8 m")]
    r = fit(doc, ["t0"], targets, jacobian="fd")
    assert r.converged
    assert r.fitted["t0"] == pytest.approx(50e-6, rel=1e-5)
    j = r.to_json()
    assert j["method"] and j["converged"] is True and j["flags"] == []
    ds = r.to_dataset()
    assert float(ds["fitted"].sel(parameter="t0")) == pytest.approx(50e-6, rel=1e-5)


def test_fit_command_on_a_chain_file(tmp_path, capsys):
    from softbot.studies.engines.fit import evaluate

    p = tmp_path / "fit.toml"
    p.write_text('kind = "chain"\nblocks = [36, 36]\nvoltage = "2.8 kV"\n[block]\nt0 = "43.13 um"\n')
    truth = evaluate(with_values(load_robot_file(p), {"t0": "47 um"}), ["chain.total_theta"])["chain.total_theta"]
    code, out, _ = run(capsys, "fit", p, "--free", "t0", "--target", f"chain.total_theta={truth!r} rad ± 1e-7 rad",
                       "--json")
    d = json.loads(out)
    assert code == 0 and d["converged"] is True and "flags" in d and d["method"]
    assert d["fitted"]["t0"]["value"] == pytest.approx(47e-6, rel=1e-5)


def test_fit_result_satisfies_the_result_protocol():
    from softbot.results import Result
    from softbot.studies.engines.fit import FitResult

    r = FitResult(names=["a"], paths=["a"], units=["m"], start={"a": 1.0}, fitted={"a": 2.0},
                  stderr={"a": float("inf")}, residuals={"f1": {"target": 1.0, "sigma": 0.1, "model": 1.0,
                                                               "residual": 0.0, "normalised": 0.0}},
                  identifiable={"rank": 0}, jacobian="fd", converged=False, message="m", nfev=1)
    assert isinstance(r, Result)
    assert r.to_json()["stderr"] == {"a": None}


BAD = [
    ('kind = "chain"\nblocks = [63, 99, 4]\n', "blocks.1"),
    ('kind = "chain"\nblocks = [{ D = "0.44 mm", L = "-12.5 mm", lambda1 = 2.1 }]\n', "blocks.0: L"),
    ('kind = "chain"\nblocks = [63, 35, 4]\nphi = ["0 deg", "90 deg"]\n', "phi"),
    ('kind = "chain"\nblocks = [63, 35, 4]\ncolour = "red"\n', "colour"),
    ('kind = "chain"\nblocks = [63]\n[tip]\nmas = "3 g"\n', "tip.mas"),
    ('kind = "chain"\nblocks = [63]\n[block]\ntoo = "3 um"\n', "block.too"),
    ('kind = "chain"\nblocks = [63]\nvoltage = "2:1:0.1 kV"\n', "voltage"),
    ('kind = "chain"\n', "blocks"),
    # a block is a design ID or a table: a table's own problem is named, not "blocks.1.int: should be an integer"
    ('kind = "chain"\nblocks = [63, { D = "0.44 mm", lambda1 = 2.1 }]\n', "blocks.1.L: missing"),
    ('kind = "chain"\nblocks = [63, { D = "0.44 mm", L = "9 mm", lambda1 = 2.1, Q = 1 }]\n', "blocks.1.Q: unknown key"),
    ('kind = "chain"\nblocks = [63, 2.5]\n', "blocks.1: Input should be a valid integer"),
]


@pytest.mark.parametrize("text,field", BAD)
def test_bad_chain_file_is_one_line_naming_the_field(tmp_path, capsys, text, field):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    code, out, err = run(capsys, "chain", p)
    lines = [x for x in err.splitlines() if x.strip()]
    assert code == 2 and len(lines) == 1, err
    assert f"error: {field}" in lines[0]


def test_bad_gripper_file_names_the_field(tmp_path, capsys):
    p = tmp_path / "bad.toml"
    p.write_text(GRIPPER.read_text().replace('mass = "8 g"', 'mass = "-8 g"'))
    code, _, err = run(capsys, "grasp", p)
    assert code == 2 and "object.mass" in err and len(err.strip().splitlines()) == 1


def _refusal(argv: list[str]) -> tuple[int, float, bool]:
    """Exit code, seconds from importing the CLI to the refusal, and whether JAX was imported."""
    code = ("import sys, time, contextlib, io\nt = time.perf_counter()\n"
            "from softbot.interfaces.cli.main import main\n"
            "with contextlib.redirect_stderr(io.StringIO()):\n"
            f"    c = main({argv!r})\n"
            "print(c, time.perf_counter() - t, 'jax' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60).stdout.split()
    return int(out[0]), float(out[1]), out[2] == "True"


def test_bad_chain_file_is_refused_fast_without_jax(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text('kind = "chain"\nblocks = [{ D = "0.44 mm", L = "-12.5 mm", lambda1 = 2.1 }]\n')
    code, seconds, jax = _refusal(["chain", str(p)])
    assert code == 2 and not jax
    # <= 0.5 s on an idle machine; on a shared one, no slower than a bad `softbot block` range (the same
    # pint and pydantic work) by more than a margin. Each the fastest of three runs, taken in turn: one
    # run on a loaded machine (the suite's other worker compiling) once took 1.34 s against 0.66 s
    block = ["block", "--D", "0.31mm", "--L", "10mm", "--lambda1", "0.5"]
    chain_s, block_s = [seconds], [_refusal(block)[1]]
    for _ in range(2):
        chain_s.append(_refusal(["chain", str(p)])[1])
        block_s.append(_refusal(block)[1])
    assert min(chain_s) < 0.5 or min(chain_s) < 1.5 * min(block_s) + 0.2, (chain_s, block_s)


def test_chain_outputs_at_one_voltage_match_the_state_module():
    from softbot.analyses.bending import path_to
    from softbot.robotfile.chain import read_chain
    from softbot.studies.kinds.chain_outputs import chain_state

    c = read_chain(with_values(load_robot_file(FINGER), {"voltage": "0.35 kV"}))
    assert np.allclose(path_to(c.voltages), [0.0, 87.5, 175.0, 262.5, 350.0])
    r = chain_state(c)
    assert bool(np.all(r.converged))
