"""An interrupted sweep loses nothing (issue 10, item 4): killed with SIGKILL after some chunks, then
resumed, it computes only the missing points, and its file equals an uninterrupted run's."""

from __future__ import annotations

import signal
import sys
from pathlib import Path

import pytest

from interrupting import counted_keeps
from test_calibrate_resume import HOLD, held

# The resume logic is the sweep engine's and the store's (studies/engines/sweep.run_sweep, interfaces/
# sweep_store), the same for every robot kind: the clamped beam of tests/clamped_mass_beam.toml (a frame,
# one modal analysis of ~0.1 s a point) tests the same kill, refusal, resume and byte-for-byte file as the
# bristle robot did (a modal analysis and a 100-cycle walk, 5-7 s a point) at a fraction of the cost
# (issue 17). Its points carry floats, a boolean (mode1_symmetric) and, at thickness 0, a failure with its
# reason: each kind of record a chunk file keeps crosses the kill. Three points, one a chunk.
ROBOT = Path(__file__).resolve().parent / "clamped_mass_beam.toml"
N = 3


def _args(out: Path, *extra: str) -> list[str]:
    return ["sweep", str(ROBOT), "--over", "thickness=0,1,1.5mm", "--out", str(out), "--chunk", "1", "--json",
            *extra]


def test_a_killed_sweep_resumes_to_the_uninterrupted_result(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                           monkeypatch: pytest.MonkeyPatch) -> None:
    """Only the run that is killed is a process of its own (a SIGKILL has to hit a real process); the
    uninterrupted run, the refusal and the resumed run are ``main`` in this process, the same code a
    ``softbot sweep`` process runs, without a Python and JAX start-up each. The killed run is held once
    its first chunk is kept (tests/test_calibrate_resume.HOLD), so the kill falls between chunks
    however fast the points are."""
    from softbot.interfaces.cli.main import main

    ref = tmp_path / "ref.csv"
    assert main(_args(ref)) == 0
    first = capsys.readouterr().out
    assert not (tmp_path / "ref.csv.parts").exists(), "a finished sweep leaves no store behind"
    assert "sections.s.thickness" in ref.read_text(), "the failed point is in the file with its reason"

    out = tmp_path / "out.csv"
    parts = tmp_path / "out.csv.parts"
    proc = held([sys.executable, "-c", HOLD, "1", *_args(out)], signal.SIGKILL)  # held after its first keep
    proc.wait()
    assert not out.exists(), "a killed sweep wrote its output"
    chunks = list(parts.glob("chunk-*.nc"))
    kept = sum(int(p.stem.split("-")[2]) for p in chunks)
    assert 1 <= kept < N and not list(parts.glob("*.part"))

    assert main(_args(out)) == 2
    assert "--resume" in capsys.readouterr().err, "a kept run is never overwritten silently"

    computed = counted_keeps(monkeypatch)
    assert main(_args(out, "--resume")) == 0
    done = capsys.readouterr()
    assert f"resuming: {kept} of {N} points kept, {N - kept} to compute" in done.err
    assert sum(map(len, computed)) == N - kept, "a kept point was computed again"
    assert out.read_text() == ref.read_text()
    assert done.out == first
    assert not parts.exists()
    print(f"\nresume: killed after {kept} of {N} points (in {len(chunks)} chunk files), resumed computing "
          f"{N - kept}; the file equals the uninterrupted run's ({len(ref.read_text().splitlines()) - 1} rows)")


def test_resume_needs_an_output_and_a_kept_run(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from softbot.interfaces.cli.main import main

    assert main(["sweep", str(ROBOT), "--over", "thickness=1,2mm", "--resume"]) == 2
    assert "--resume" in capsys.readouterr().err
    assert main(["sweep", str(ROBOT), "--over", "thickness=1,2mm", "--resume", "--out", str(tmp_path / "x.csv")]) == 2
    assert "no interrupted run" in capsys.readouterr().err
