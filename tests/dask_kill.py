"""Killing one busy Dask worker mid-run, for the tests that a killed worker loses nothing."""

from __future__ import annotations

import os
import signal
from collections.abc import Callable
from typing import Any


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
