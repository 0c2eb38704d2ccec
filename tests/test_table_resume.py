"""An interrupted look-up table loses nothing (issue 10, item 4): killed with SIGKILL after some
chunks of designs were kept, then resumed, it solves only the missing designs, and its CSV equals an
uninterrupted run's byte for byte. Ctrl-C ends with one line saying what was kept and how to resume."""

from __future__ import annotations

import signal
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from interrupting import wait_for_files

N, CHUNK, STOP = 84, 12, 2  # the 84 designs in chunks of 12; the killed run is held after 2 chunks
GRID = ["--voltage", "0:4:1kV", "--load", "0,3g"]
# the CLI run with the table's chunk solver counted (printed at exit) and, after STOP chunks, held, so
# the test can kill it at a known place: a real SIGKILL, mid-run, however fast the chunks are
WRAP = """
import atexit, signal, sys, time
# a process started in the background by a non-interactive shell inherits SIGINT ignored (CI may be
# one): Ctrl-C is what this test sends, so the wrapper takes it the way a terminal's process would
signal.signal(signal.SIGINT, signal.default_int_handler)
import softbot.studies.engines.table as tb
real, n = tb.lookup_table, [0, 0]
def counted(v, w, o=None, ids=None):
    n[0] += 1
    if n[0] > int(sys.argv[1]):
        time.sleep(600)
    n[1] += len(ids)
    return real(v, w, o, ids)
tb.lookup_table = counted
atexit.register(lambda: sys.stderr.write(f"solved: {n[1]} designs\\n"))
from softbot.interfaces.cli.main import main
sys.exit(main(sys.argv[2:]))
"""


def _cmd(out: Path, hold_after: int = 10**6, *extra: str, chunk: int = CHUNK) -> list[str]:
    return [sys.executable, "-c", WRAP, str(hold_after), "table", *GRID, "--out", str(out), "--chunk", str(chunk),
            "--json", *extra]


def _args(out: Path, *extra: str, chunk: int = CHUNK) -> list[str]:
    return _cmd(out, 10**6, *extra, chunk=chunk)[4:]  # the CLI's arguments, for main() in this process


def test_a_killed_table_resumes_to_the_uninterrupted_result(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                           monkeypatch: pytest.MonkeyPatch) -> None:
    """Only the run that is killed is a process of its own (a SIGKILL has to hit a real process), held
    after STOP chunks by WRAP; the uninterrupted run, the two refusals and the resumed run are ``main``
    in this process (the code a ``softbot table`` process runs, without a Python and JAX start-up
    each, issue 17), the chunk solver counted as WRAP counts it."""
    import softbot.studies.engines.table as tb
    from softbot.interfaces.cli.main import main

    real, solved = tb.lookup_table, [0]

    def counted(v: Any, w: Any, o: Any = None, ids: Any = None) -> Any:
        solved[0] += len(ids)
        return real(v, w, o, ids)

    monkeypatch.setattr(tb, "lookup_table", counted)

    ref = tmp_path / "ref.csv"
    assert main(_args(ref)) == 0
    capsys.readouterr()
    assert solved[0] == N
    assert not (tmp_path / "ref.csv.parts").exists(), "a finished table leaves no store behind"

    out, parts = tmp_path / "out.csv", tmp_path / "out.csv.parts"
    proc = subprocess.Popen(_cmd(out, STOP), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wait_for_files(proc, parts, "chunk-*.nc", STOP, "table", timeout=300)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert not out.exists(), "a killed table wrote its output"
    kept = sum(int(p.stem.split("-")[2]) for p in parts.glob("chunk-*.nc"))
    assert kept == STOP * CHUNK and not list(parts.glob("*.part"))

    assert main(_args(out)) == 2
    assert "--resume" in capsys.readouterr().err, "a kept run is never overwritten silently"
    assert main(_args(out, "--resume", chunk=6)) == 2
    assert "different" in capsys.readouterr().err, "another table is not resumed into this one"

    solved[0] = 0
    assert main(_args(out, "--resume")) == 0
    err = capsys.readouterr().err
    assert f"resuming: {kept} of {N} designs kept, {N - kept} to compute" in err
    assert solved[0] == N - kept, "a kept design was solved again"
    assert out.read_text() == ref.read_text()
    assert not parts.exists()
    print(f"\ntable resume: killed after {kept} of {N} designs, resumed solving {N - kept}; the CSV equals the "
          f"uninterrupted run's ({len(ref.read_text().splitlines()) - 1} rows)")


def test_ctrl_c_says_what_was_kept_and_how_to_resume(tmp_path: Path) -> None:
    out, parts = tmp_path / "t.nc", tmp_path / "t.nc.parts"
    proc = subprocess.Popen(_cmd(out, 1), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    wait_for_files(proc, parts, "chunk-*.nc", 1, "table", timeout=300)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130
    assert (f"interrupted: {CHUNK} designs kept in {parts}; run the same command with --resume to continue"
            in err)


def test_resume_needs_an_output_and_a_kept_run(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from softbot.interfaces.cli.main import main

    assert main(["table", "--resume"]) == 2
    assert "--resume" in capsys.readouterr().err
    assert main(["table", "--resume", "--out", str(tmp_path / "x.csv")]) == 2
    assert "no interrupted run" in capsys.readouterr().err


def test_a_store_held_by_a_live_run_is_neither_shared_nor_refused(tmp_path: Path) -> None:
    """Two live runs to one output: the second keeps nothing (its output is still written whole) rather
    than mixing its chunks into the first's store; a store nobody holds is an interrupted run's."""
    from softbot.errors import InputError
    from softbot.interfaces.sweep_store import SweepStore

    out = tmp_path / "t.csv"
    first = SweepStore.claim(out, {"a": 1}, resume=False)
    assert first is not None
    assert SweepStore.claim(out, {"a": 2}, resume=False) is None
    with pytest.raises(InputError, match="still going"):
        SweepStore.claim(out, {"a": 1}, resume=True)
    first._lock.close()  # the run ends without finishing: its store is left, and now nobody holds it
    with pytest.raises(InputError, match="--resume"):
        SweepStore.claim(out, {"a": 1}, resume=False)
    again = SweepStore.claim(out, {"a": 1}, resume=True)
    assert again is not None and again.digest == first.digest
