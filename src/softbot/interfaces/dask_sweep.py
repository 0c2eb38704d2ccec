"""A study's chunks computed on a Dask cluster (``softbot sweep|design|table ... --workers N |
--scheduler ADDR``).

``DaskExecutor`` is an executor of ``softbot.studies.engines.sweep.run_sweep`` (``map``) and of the look-up
table's chunks of designs (``map_chunks``, ``softbot.studies.engines.table.chunked_table``): one task per
chunk (the same chunks as ``--chunk``, so the batches and the values equal the in-process run's bit
for bit), each result handed back as it completes, so the study keeps every finished chunk in its
store at once.
A worker that dies takes only its running tasks with it: the scheduler runs them again elsewhere
(``retries`` and the scheduler's own rescheduling of a lost worker's tasks), and the store only ever
receives whole chunks, so no point is lost or kept twice.

``cluster(workers, scheduler)`` opens what the options ask for: a ``LocalCluster`` of ``workers``
processes with one thread each, on 127.0.0.1 with no dashboard, or a client of the running scheduler
at ``scheduler``. Dask is imported here only: the default in-process path never loads it.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

from softbot.errors import InputError

RETRIES = 3  # a chunk's task is run again this often when its worker dies or it raises


@dataclass
class DaskExecutor:
    """An executor on a ``distributed.Client`` (``softbot.studies.engines.sweep.Executor``): one task per
    chunk, results as they come, for ``run_sweep`` (``map``) and any other study's chunks
    (``map_chunks``: the look-up table's designs)."""

    client: Any
    retries: int = RETRIES

    def map(self, fn: Callable[..., Any], doc: dict[str, Any], axes: list[Any], ev: Any,
            parts: list[list[int]], on_point: Callable[[int], None] | None
            ) -> Iterator[dict[int, tuple[dict[str, Any] | None, str]]]:
        # progress per point is the caller's, as each chunk arrives: the workers' ``on_point`` is None
        return self._completed([(fn, doc, axes, ev, part, None) for part in parts])

    def map_chunks(self, fn: Callable[..., Any], args: tuple[Any, ...], parts: Sequence[Any]) -> Iterator[Any]:
        return self._completed([(fn, *args, part) for part in parts])

    def _completed(self, calls: list[tuple[Any, ...]]) -> Iterator[Any]:
        """Each call ``(fn, *arguments)`` as one task, each result yielded as its task completes; the
        tasks still running when the caller stops (an interruption, an error) are cancelled."""
        if not calls:
            return
        from distributed import as_completed

        # the arguments travel with each task (a few kB): scattered data would be lost with the worker
        # that holds it, a task's own arguments never are
        futures = [self.client.submit(*call, retries=self.retries, pure=False) for call in calls]
        try:
            for fut in as_completed(futures):
                yield fut.result()
                fut.release()
        finally:
            for fut in futures:  # an interrupted study leaves no task running for it
                fut.cancel()


def check_cluster_options(workers: int | None, scheduler: str | None) -> None:
    """``--workers`` and ``--scheduler`` refused in one line (InputError) where they cannot be right;
    ``cluster`` checks them too, a command may check them before it starts anything (a store)."""
    if workers is not None and scheduler is not None:
        raise InputError("--workers", "give --workers (a local cluster) or --scheduler (a running one), not both")
    cores = os.cpu_count() or 1
    if workers is not None and not 1 <= workers <= cores:
        # one thread per worker: more workers than cores only share them (and each is a process)
        raise InputError("--workers", f"must be 1 to {cores} (this machine's cores), got {workers}")
    if scheduler is not None and not scheduler.startswith(("tcp://", "tls://", "inproc://", "ucx://")):
        raise InputError("--scheduler", f"{scheduler!r} must be an address such as tcp://HOST:PORT")


@contextlib.contextmanager
def cluster(workers: int | None, scheduler: str | None, env: dict[str, str] | None = None
            ) -> Iterator[DaskExecutor | None]:
    """The executor the options ask for (None: in process); the cluster is closed on leaving."""
    if workers is None and scheduler is None:
        yield None
        return
    check_cluster_options(workers, scheduler)
    import logging

    from distributed import Client, LocalCluster

    logging.getLogger("distributed").setLevel(logging.ERROR)  # a restarted worker is not the user's error
    if scheduler is not None:
        try:
            client = Client(scheduler, timeout=10)
        except (OSError, TimeoutError) as exc:
            raise InputError("--scheduler", f"cannot reach {scheduler}: {exc}") from None
        try:
            yield DaskExecutor(client)
        finally:
            client.close()
        return
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None, env=env or {}) as lc, Client(lc) as client:
        yield DaskExecutor(client)
