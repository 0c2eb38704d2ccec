"""The ``softbot modes`` / ``response`` / ``reproduce bristle-robot`` commands, and bad input: one line
naming the place, exit code 2, nothing half-written."""

from __future__ import annotations

import importlib.util
import json
import re
from pathlib import Path

import pytest

import softbot.interfaces.cli.main as cli

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "bristle_robot.toml"


@pytest.fixture(autouse=True)
def _only_present_commands(monkeypatch):
    # other sub-commands are written on other branches; the parser imports only the ones present here
    present = [c for c in cli.COMMANDS if importlib.util.find_spec(f"softbot.interfaces.cli.{c}")]
    monkeypatch.setattr(cli, "COMMANDS", present)


def run_json(capsys, *argv: str) -> dict:
    assert cli.main([*argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_modes_fem_and_rayleigh(capsys, tmp_path) -> None:
    out = run_json(capsys, "modes", str(EXAMPLE), "--n", "3")
    assert len(out["frequencies_hz"]) == 3 and out["method"].startswith("dense")
    assert out["symmetry"][:2] == ["symmetric", "antisymmetric"]
    heavy = run_json(capsys, "modes", str(EXAMPLE), "--n", "1", "--set", "payload=9g")
    assert heavy["frequencies_hz"][0] < out["frequencies_hz"][0]
    # a dotted name into the file, with its unit: a thinner central beam (EI ∝ t³) is softer
    thin = run_json(capsys, "modes", str(EXAMPLE), "--n", "1", "--set", "sections.central.thickness=1.2mm")
    assert thin["frequencies_hz"][0] < out["frequencies_hz"][0]
    ray = run_json(capsys, "modes", str(EXAMPLE), "--method", "rayleigh")
    # the reference reading (normal component) bounds the FEM; Eq. 6 as printed falls below it
    assert ray["frequencies_hz"][0] > out["frequencies_hz"][0] and "normal" in ray["method"]
    printed = run_json(capsys, "modes", str(EXAMPLE), "--method", "rayleigh", "--set", "transverse=printed")
    assert printed["frequencies_hz"][0] < out["frequencies_hz"][0] and "printed" in printed["method"]
    # a robot without a [rayleigh] table: Rayleigh's quotient of the frame's static deflection
    text = EXAMPLE.read_text()
    no_table = tmp_path / "no_rayleigh.toml"
    no_table.write_text(text[: text.index("[rayleigh]")])
    gen = run_json(capsys, "modes", str(no_table), "--method", "rayleigh")
    assert out["frequencies_hz"][0] <= gen["frequencies_hz"][0] <= 1.02 * out["frequencies_hz"][0]  # 1.1 % above
    assert "static deflection" in gen["method"]
    png = tmp_path / "modes.png"
    assert cli.main(["modes", str(EXAMPLE), "--n", "2", "--plot", str(png)]) == 0
    assert png.stat().st_size > 10_000


def test_response_json_keys(capsys, tmp_path) -> None:
    csv = tmp_path / "r.csv"
    out = run_json(capsys, "response", str(EXAMPLE), "--freq", "5:30:0.1Hz", "--csv", str(csv))
    assert len(out["freq_hz"]) == 251 == len(out["speed_m_s"]) == len(out["displacement_m"])
    assert set(out["peak"]) >= {"freq_hz", "speed_m_s"} and out["method"].startswith("modal")
    assert out["freq_hz"][0] == pytest.approx(5.0) and out["freq_hz"][-1] == pytest.approx(30.0)
    v = out["speed_m_s"]
    assert out["peak"]["speed_m_s"] == pytest.approx(max(v))
    assert [m["symmetry"] for m in out["modes"][:2]] == ["symmetric", "antisymmetric"]
    assert csv.read_text().splitlines()[0] == "freq [Hz],displacement [m],speed [m/s]"
    sq = run_json(capsys, "response", str(EXAMPLE), "--freq", "5:30:1Hz", "--drive", "square")
    assert sq["drive"] == "square" and len(sq["freq_hz"]) == 26


def test_reproduce_lists_the_papers_numbers(capsys, monkeypatch, bristle_rows) -> None:
    # the command prints the reproduction's rows: the session's one run of them (3 CPU minutes), not a second
    from softbot.studies.papers.reproduce import bristle_robot

    monkeypatch.setattr(bristle_robot, "run", lambda: list(bristle_rows.values()))
    out = run_json(capsys, "reproduce", "bristle-robot")
    assert len(out["rows"]) == len(bristle_rows)
    q = {r["quantity"]: r for r in out["rows"]}
    assert q["f_n Rayleigh, m = 0, transverse = normal (reference)"]["paper"] == 24.29
    assert q["f_n Rayleigh, m = 0, Eq. 6 as printed"]["paper"] == 24.29
    fem = q["f_n FEM, m = 0 (identification: L_BD fitted)"]
    assert fem["paper"] == 22.79 and fem["within"] is None  # an identification fact is not judged


def _write(tmp_path: Path, text: str) -> str:
    p = tmp_path / "robot.toml"
    p.write_text(text)
    return str(p)


def _mutate(old: str, new: str) -> str:
    text = EXAMPLE.read_text()
    assert old in text, old
    return text.replace(old, new, 1)


BAD = [
    (
        _mutate('material = "polystyrene"', 'material = "kryptonite"'),
        r"sections\.central\.material: unknown material",
    ),
    (_mutate('from = "D"\nto = "E"', 'from = "D"\nto = "Q"'), r"members.*node 'Q' does not exist"),
    (_mutate('m = "payload"', 'm = "-2 g"'), r"masses\[0\].*negative"),
    (_mutate('[[supports]]\nnode = "F"\nfix = ["x"]', ""), r"supports: the frame is a mechanism"),
    (_mutate('k = "k_DEA"', 'k = "0 N/m"'), r"springs\.DEA\.k: must be positive"),
    (_mutate('width = "20 mm"', 'width = "20 kg"'), r"sections\.central\.width"),
    (_mutate('kind = "frame"', 'kind = "frame"\ncolour = "red"'), r"colour: unknown top-level key"),
    ('kind = "frame"\nnodes = [', r"not valid TOML"),
]


@pytest.mark.parametrize("text,pattern", BAD)
def test_bad_robot_files(tmp_path, capsys, text: str, pattern: str) -> None:
    path = _write(tmp_path, text)
    assert cli.main(["modes", path]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert re.search(pattern, err), err


@pytest.mark.parametrize(
    "argv,pattern",
    [
        (["response", str(EXAMPLE), "--freq", "30:5:0.1Hz"], r"--freq: empty range"),
        (["response", str(EXAMPLE), "--freq", "5:30:0.1kg"], r"--freq"),
        (["response", str(EXAMPLE), "--freq", "0:3:1Hz"], r"--freq: 0 Hz must be > 0 Hz \(a drive frequency"),
        (["modes", str(EXAMPLE), "--set", "payload=-3g"], r"negative"),
        (["modes", str(EXAMPLE), "--set", "nosuch=3g"], r"--set nosuch"),
        (["modes", "missing.toml"], r"no such robot file"),
        (["modes", str(EXAMPLE), "--plot", "x.jpg"], r"--plot.*\.png"),
        (["modes", str(EXAMPLE), "--n", "0"], r"--n"),
        (["response", str(EXAMPLE), "--set", "tau_A=0.5 s"], r"parameters\.tau_A: .*s\^\(1-B\)"),
    ],
)
def test_bad_command_lines(tmp_path, capsys, argv, pattern) -> None:
    assert cli.main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and re.search(pattern, err), err
    assert not (tmp_path / "x.jpg").exists()
