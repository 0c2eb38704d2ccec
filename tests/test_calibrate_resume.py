"""An interrupted particle-swarm calibration loses nothing (issue 10, item 4): killed with SIGKILL
after some iterations were kept, then resumed, it continues from the last kept iteration (the swarm's
positions, velocities, bests and RNG state) and writes the very file an uninterrupted run writes."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from interrupting import counted_keeps

DATA = Path(__file__).resolve().parents[1] / "examples" / "synthetic_block_measurements.csv"
ITERS, STOP = 8, 3  # the killed run is held once the state after iteration 3 is kept
# the CLI run with the store's writes counted (printed at exit) and, after a given number of them,
# held (announced on stderr), so the test kills it at a known place however fast the steps are
# (test_fit_resume holds its fits with it too)
HOLD = """
import atexit, signal, sys, time
# a process started in the background by a non-interactive shell inherits SIGINT ignored (CI may be
# one): Ctrl-C is what this test sends, so the wrapper takes it the way a terminal's process would
signal.signal(signal.SIGINT, signal.default_int_handler)
from softbot.interfaces.sweep_store import SweepStore
real, n = SweepStore.keep, [0]
def counted(self, records):
    real(self, records)
    n[0] += 1
    if n[0] == int(sys.argv[1]):
        sys.stderr.write("held\\n")
        sys.stderr.flush()
        time.sleep(600)
SweepStore.keep = counted
atexit.register(lambda: sys.stderr.write(f"kept: {n[0]} states\\n"))
from softbot.interfaces.cli.main import main
sys.exit(main(sys.argv[2:]))
"""


def _cmd(out: Path, hold_after: int = 10**6, *extra: str) -> list[str]:
    return [sys.executable, "-c", HOLD, str(hold_after), "calibrate", str(DATA), "--fit", "E_NiTi,A_lambda2",
            "--method", "pso", "--particles", "5", "--iterations", str(ITERS), "--seed", "7", "--out", str(out),
            *extra]


def held(cmd: list[str], sig: signal.Signals) -> subprocess.Popen[str]:
    """The HOLD-wrapped run ``cmd``, sent ``sig`` once it is held."""
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    assert proc.stderr is not None
    for line in proc.stderr:
        if line.strip() == "held":
            break
    else:
        proc.wait()
        pytest.fail("the run ended before it could be interrupted")
    proc.send_signal(sig)
    return proc


def assert_ctrl_c_line(cmd: list[str], kept: str, parts: Path) -> None:
    """Ctrl-C (SIGINT) on the held run ``cmd``: exit 130 and the one line saying what is kept where."""
    proc = held(cmd, signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130
    assert f"interrupted: {kept} kept in {parts}; run the same command with --resume to continue" in err


def test_a_killed_swarm_resumes_to_the_uninterrupted_result(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                           monkeypatch: pytest.MonkeyPatch) -> None:
    """Only the run that is killed is a process of its own (a SIGKILL has to hit a real process), held
    by HOLD once STOP iterations are kept; the uninterrupted run, the refusal and the resumed run are
    ``main`` in this process (the code a ``softbot calibrate`` process runs, without a Python and JAX
    start-up each, issue 17), the store's writes counted as HOLD counts them (counted_keeps)."""
    from softbot.interfaces.cli.main import main

    kept = counted_keeps(monkeypatch)
    ref = tmp_path / "ref.json"
    assert main(_cmd(ref)[4:]) == 0
    capsys.readouterr()
    assert len(kept) == ITERS + 1  # the placed swarm and every iteration
    assert not (tmp_path / "ref.json.parts").exists(), "a finished run leaves no store behind"

    out, parts = tmp_path / "out.json", tmp_path / "out.json.parts"
    proc = held(_cmd(out, STOP + 1), signal.SIGKILL)  # placed, then iterations 1..STOP kept
    proc.wait()
    assert not out.exists(), "a killed run wrote its output"
    assert len(list(parts.glob("chunk-*.nc"))) == 1 and not list(parts.glob("*.part"))

    assert main(_cmd(out)[4:]) == 2
    assert "--resume" in capsys.readouterr().err, "a kept run is never overwritten silently"

    kept.clear()
    assert main(_cmd(out, 10**6, "--resume")[4:]) == 0
    err = capsys.readouterr().err
    assert f"resuming: {STOP} of {ITERS} iterations kept, {ITERS - STOP} to compute" in err
    assert len(kept) == ITERS - STOP, "a kept iteration was computed again"
    assert out.read_text() == ref.read_text()  # bitwise: the same swarm, the same draws
    fitted = json.loads(out.read_text())["fitted"]
    assert fitted == json.loads(ref.read_text())["fitted"]
    assert not parts.exists()
    print(f"\ncalibrate resume: killed after {STOP} of {ITERS} PSO iterations, resumed computing {ITERS - STOP}; "
          f"the result equals the uninterrupted run's bitwise ({fitted})")


def test_ctrl_c_says_what_was_kept_and_how_to_resume(tmp_path: Path) -> None:
    out = tmp_path / "c.nc"
    assert_ctrl_c_line(_cmd(out, 3), "2 iterations", tmp_path / "c.nc.parts")


def test_resume_needs_pso_and_an_output(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from softbot.interfaces.cli.main import main

    assert main(["calibrate", str(DATA), "--fit", "E_NiTi", "--method", "pso", "--resume"]) == 2
    assert "--resume" in capsys.readouterr().err
    assert main(["calibrate", str(DATA), "--fit", "E_NiTi", "--resume", "--out", str(tmp_path / "x.json")]) == 2
    assert "--method pso" in capsys.readouterr().err
    assert main(["calibrate", str(DATA), "--fit", "E_NiTi", "--method", "pso", "--resume",
                 "--out", str(tmp_path / "x.json")]) == 2
    assert "no interrupted run" in capsys.readouterr().err
