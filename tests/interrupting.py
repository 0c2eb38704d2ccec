"""Interrupting runs mid-way, for the tests that an interruption loses nothing: waiting for a killed
subprocess's first kept files, and killing one busy Dask worker."""

from __future__ import annotations

import os
import signal
import subprocess
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest


def wait_for_files(proc: subprocess.Popen[Any], folder: Path, pattern: str, count: int, what: str,
                   timeout: float = 600.0, poll: float = 0.02) -> None:
    """Return once ``folder`` holds ``count`` files matching ``pattern`` (what a run keeps as it goes), so the
    caller can interrupt ``proc`` there; fail if ``proc`` ends first or after ``timeout`` seconds."""
    t0 = time.monotonic()
    while len(list(folder.glob(pattern))) < count:
        if proc.poll() is not None:
            pytest.fail(f"the {what} ended before it could be interrupted")
        if time.monotonic() - t0 > timeout:
            proc.kill()
            pytest.fail(f"{count} {pattern} were not kept in {folder} in {timeout:g} s")
        time.sleep(poll)


def kill_one_busy_worker(client: Any) -> tuple[Callable[[int, int], None], list[str], list[bool]]:
    """A progress callback that SIGKILLs one worker as the first chunk arrives (others are then running),
    a busy one where there is one; and the lists of the killed worker and whether it held a task."""
    pids = client.run(os.getpid)  # {worker address: its process}, started by the test's cluster
    workers = sorted(pids)
    killed: list[str] = []
    busy: list[bool] = []

    def kill_one_once(done: int, total: int) -> None:
        if not killed:
            processing = client.processing()
            victim = next((w for w in workers if processing.get(w)), workers[0])
            os.kill(pids[victim], signal.SIGKILL)
            killed.append(victim)
            busy.append(bool(processing.get(victim)))

    return kill_one_once, killed, busy


def counted_keeps(monkeypatch: pytest.MonkeyPatch) -> list[list[int]]:
    """From now on in this process, the positions of the records of every ``SweepStore.keep`` (one list a
    kept chunk): the in-process count of what a run computed and kept, as the HOLD wrapper of
    tests/test_calibrate_resume counts a subprocess's keeps, for runs done by ``main`` in the test."""
    from softbot.interfaces.sweep_store import SweepStore

    kept: list[list[int]] = []
    real = SweepStore.keep

    def counted(self: SweepStore, records: dict[int, tuple[dict[str, Any] | None, str]]) -> None:
        real(self, records)
        kept.append(list(records))

    monkeypatch.setattr(SweepStore, "keep", counted)
    return kept
