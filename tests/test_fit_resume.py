"""An interrupted fit loses nothing (issue 10, item 4): every model evaluation is kept as it is
computed; killed with SIGKILL after some, then resumed, the fit replays the optimizer from the start,
answering the kept evaluations from the memo, computes only the others, and writes the very file an
uninterrupted run writes."""

from __future__ import annotations

import re
import signal
import sys
from pathlib import Path

import pytest

from test_calibrate_resume import HOLD, assert_ctrl_c_line, held

ROBOT = Path(__file__).resolve().parents[1] / "examples" / "bristle_robot.toml"
STOP = 5  # the killed run is held once 5 evaluations are kept
COUNTS = re.compile(r"evaluations: (\d+) replayed, (\d+) computed")


def _cmd(out: Path, hold_after: int = 10**6, *extra: str) -> list[str]:
    return [sys.executable, "-c", HOLD, str(hold_after), "fit", str(ROBOT), "--free", "L_BD",
            "--target", "f1=22.79 Hz", "--out", str(out), *extra]


def _counts(stderr: str) -> tuple[int, int]:
    m = COUNTS.search(stderr)
    assert m, stderr
    return int(m.group(1)), int(m.group(2))


def test_a_killed_fit_replays_to_the_uninterrupted_result(tmp_path: Path,
                                                         capsys: pytest.CaptureFixture[str]) -> None:
    """Only the run that is killed is a process of its own (a SIGKILL has to hit a real process), held
    by HOLD once STOP evaluations are kept; the uninterrupted run, the refusal and the resumed run are
    ``main`` in this process (the code a ``softbot fit`` process runs, without a Python and JAX start-up
    each, issue 17); the fit itself says how many evaluations it replayed and computed."""
    from softbot.interfaces.cli.main import main

    ref = tmp_path / "ref.json"
    assert main(_cmd(ref)[4:]) == 0
    replayed, total = _counts(capsys.readouterr().err)
    assert replayed == 0 and total > STOP
    assert not (tmp_path / "ref.json.parts").exists(), "a finished fit leaves no store behind"

    out, parts = tmp_path / "out.json", tmp_path / "out.json.parts"
    proc = held(_cmd(out, STOP), signal.SIGKILL)
    proc.wait()
    assert not out.exists(), "a killed fit wrote its output"
    assert len(list(parts.glob("chunk-*.nc"))) == STOP and not list(parts.glob("*.part"))

    assert main(_cmd(out)[4:]) == 2
    assert "--resume" in capsys.readouterr().err, "a kept run is never overwritten silently"

    assert main(_cmd(out, 10**6, "--resume")[4:]) == 0
    err = capsys.readouterr().err
    assert f"resuming: {STOP} evaluations kept" in err
    assert _counts(err) == (STOP, total - STOP), "a kept evaluation was computed again"
    assert out.read_text() == ref.read_text()
    assert not parts.exists()
    print(f"\nfit resume: killed after {STOP} of {total} model evaluations; resumed, {STOP} replayed from the "
          f"memo and {total - STOP} computed; the result equals the uninterrupted run's")


def test_ctrl_c_says_what_was_kept_and_how_to_resume(tmp_path: Path) -> None:
    assert_ctrl_c_line(_cmd(tmp_path / "f.nc", 2), "2 evaluations", tmp_path / "f.nc.parts")


def test_resume_needs_an_output_and_a_kept_run(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from softbot.interfaces.cli.main import main

    base = ["fit", str(ROBOT), "--free", "L_BD", "--target", "f1=22.79 Hz", "--resume"]
    for extra, why in (([], "--resume"), (["--out", str(tmp_path / "x.json")], "no interrupted run")):
        assert main(base + extra) == 2 and why in capsys.readouterr().err
