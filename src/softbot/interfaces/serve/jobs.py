"""Long answers (a walking robot's gait or speed curve, a design search) as jobs: each runs in its own thread,
tells its progress, and can be cancelled; a page asks for its job's state by id. Two tabs never wait on each
other: each job has its thread, and quick answers run in the server's thread pool. A walk stops at its next
chunk when cancelled; a design search, which has no such steps, runs in a process that the cancel ends
(worker.py)."""

from __future__ import annotations

import itertools
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from softbot.errors import InputError
from softbot.interfaces.serve.answers import Cancelled, Failed

Work = Callable[[Callable[[float, str], None], Callable[[], bool]], dict[str, Any]]


@dataclass
class Job:
    id: str
    command: str
    state: str = "running"  # running | done | failed | cancelled
    progress: float = 0.0
    text: str = "queued"
    result: dict[str, Any] | None = None
    error: dict[str, Any] | None = None
    started: float = field(default_factory=time.monotonic)
    finished: float | None = None
    cancel: threading.Event = field(default_factory=threading.Event)
    stop: Callable[[], None] | None = None  # ends the work at once (a worker process), where it can be

    def public(self) -> dict[str, Any]:
        end = self.finished if self.finished is not None else time.monotonic()
        out: dict[str, Any] = {"id": self.id, "state": self.state, "progress": self.progress, "text": self.text,
                               "elapsed_s": end - self.started}
        if self.result is not None:
            out["result"] = self.result
        if self.error is not None:
            out["error"] = self.error
        return out


class Jobs:
    """The server's jobs, kept until the server stops (at most ``keep`` finished ones)."""

    def __init__(self, keep: int = 50) -> None:
        self._jobs: dict[str, Job] = {}
        self._lock = threading.Lock()
        self._ids = itertools.count(1)
        self._keep = keep

    def start(self, command: str, work: Work, error_of: Callable[[str, InputError], dict[str, Any]],
              stop: Callable[[], None] | None = None) -> Job:
        job = Job(id=str(next(self._ids)), command=command, stop=stop)
        with self._lock:
            self._jobs[job.id] = job
            done = [k for k, j in self._jobs.items() if j.state != "running"]
            for k in done[: max(0, len(done) - self._keep)]:
                del self._jobs[k]

        def tell(fraction: float, text: str) -> None:
            job.progress, job.text = float(fraction), text

        def run() -> None:
            try:
                job.result = work(tell, job.cancel.is_set)
                job.state, job.progress, job.text = "done", 1.0, "done"
            except Cancelled:
                job.state, job.text = "cancelled", "cancelled"
            except InputError as exc:
                job.state, job.error = "failed", error_of(command, exc)
                job.text = job.error["error"]
            except Exception as exc:  # shown on the page, not lost in a thread
                said = str(exc) if isinstance(exc, Failed) else f"{type(exc).__name__}: {exc}"
                job.state, job.error = "failed", {"error": f"softbot {command}: {said}", "field": None}
                job.text = job.error["error"]
            finally:
                job.finished = time.monotonic()

        threading.Thread(target=run, name=f"softbot-job-{job.id}", daemon=True).start()
        return job

    @staticmethod
    def cancel(job: Job) -> None:
        """Every page's cancel (``DELETE /api/jobs/ID``): the work asks ``cancelled()`` between its steps, and
        a work that has none is stopped; the job then says cancelled. A finished job stays as it ended."""
        job.cancel.set()
        if job.stop is not None and job.state == "running":
            job.stop()

    def get(self, job_id: str) -> Job | None:
        with self._lock:
            return self._jobs.get(job_id)
