"""A worker that dies is run again, and the session passes only if every test then passed (the hooks are
re-exported by ``tests/conftest.py``; they act in the xdist controller only).

Why: twice a cold CI run lost an xdist worker to ``Fatal Python error: Aborted`` raised in a thread of
XLA's CPU compiler (jaxlib 0.10.2, compiling the walking engine for ``test_crawler_inputs``; the same
compile passes alone), and once a worker hung with XLA's CPU pool wedged. Neither is softbot's arithmetic,
but either turned the whole test command red or over time. So:

- a hung test is ended by pytest-timeout (``timeout`` in pyproject.toml, method ``thread``: every
  thread's stack is printed and the worker exits), which makes it a crashed worker too;
- xdist replaces a crashed worker and, under ``--dist loadgroup``, runs the crashed test's unfinished
  work unit again on the new worker (the crashed test included: it never completed);
- here, a session whose only failures are worker crashes, each of whose tests then passed on the
  replacement, and in which every collected test reported, ends with exit status 0, and the terminal
  summary names each crash. Any other failure, a crash that happens again, or a test that never ran
  keeps the session red.

A test that fails its assertions is never run again: only a dead worker is.
"""

from __future__ import annotations

from typing import Any

import pytest

_CRASH = "crashed while running"
_state: dict[str, set[str]] = {"collected": set(), "crashed": set(), "failed": set(), "done": set(),
                               "passed": set()}


def _test(nodeid: str) -> str:
    """The test's node id without the ``@group`` that ``--dist loadgroup`` appends to the scheduler's ids."""
    head, at, group = nodeid.rpartition("@")
    return head if at and not any(c in group for c in "]/:") else nodeid


def _controller(config: pytest.Config) -> bool:
    return not hasattr(config, "workerinput") and config.pluginmanager.hasplugin("dsession")


@pytest.hookimpl(optionalhook=True)  # an xdist hook: absent under -p no:xdist
def pytest_xdist_node_collection_finished(node: Any, ids: list[str]) -> None:
    _state["collected"].update(_test(i) for i in ids)


def pytest_runtest_logreport(report: pytest.TestReport) -> None:
    if report.when == "???" and _CRASH in str(report.longrepr):  # xdist's report of a dead worker
        _state["crashed"].add(_test(report.nodeid))
        return
    if report.failed:
        _state["failed"].add(report.nodeid)
    if report.skipped or report.failed or report.when == "call":
        _state["done"].add(report.nodeid)
    if (report.passed and report.when == "call") or report.skipped:
        _state["passed"].add(report.nodeid)


def recovered(state: dict[str, set[str]]) -> bool:
    """Whether a session's only failures were dead workers whose tests then passed, and every collected
    test reported."""
    return (bool(state["crashed"]) and not state["failed"] and state["crashed"] <= state["passed"]
            and state["collected"] <= state["done"])


@pytest.hookimpl(trylast=True)
def pytest_sessionfinish(session: pytest.Session, exitstatus: int) -> None:
    if _controller(session.config) and exitstatus == pytest.ExitCode.TESTS_FAILED and recovered(_state):
        session.exitstatus = pytest.ExitCode.OK


def pytest_terminal_summary(terminalreporter: Any, exitstatus: int, config: pytest.Config) -> None:
    if not (_controller(config) and _state["crashed"]):
        return
    ok = recovered(_state)
    terminalreporter.section("worker crashes (tests/worker_crashes.py)", sep="=", yellow=ok, red=not ok)
    for nodeid in sorted(_state["crashed"]):
        again = "passed on the replacement worker" if nodeid in _state["passed"] else "did not pass again"
        terminalreporter.write_line(f"{nodeid}: its worker died; the test {again}")
    terminalreporter.write_line("every test passed once its worker was replaced: exit status 0" if ok else
                                "the session stays failed")
