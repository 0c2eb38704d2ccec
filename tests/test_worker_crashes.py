"""tests/worker_crashes.py: a session whose only failures are dead workers whose tests then passed ends
green and says so; an assertion that fails, or a crash that comes back, keeps it red."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import worker_crashes as wc

_CONFTEST = '''
import pytest
def pytest_configure(config):
    import worker_crashes
    config.pluginmanager.register(worker_crashes, "softbot_worker_crashes")
def pytest_collection_modifyitems(config, items):
    for item in items:
        item.add_marker(pytest.mark.xdist_group("shared" if item.module.__name__ in ("test_a", "test_b")
                                                 else item.module.__name__))
'''
_ONCE = '''
import os, time, pytest
def once(name):
    flag = os.path.join(os.path.dirname(__file__), name)
    if os.path.exists(flag):
        return False
    open(flag, "w").close()
    return True
'''


def _suite(root: Path, failing: bool) -> subprocess.CompletedProcess[str]:
    shutil.copy(Path(wc.__file__), root / "worker_crashes.py")
    (root / "conftest.py").write_text(_CONFTEST)
    (root / "helpers.py").write_text(_ONCE)
    (root / "test_a.py").write_text("import os, pytest\nfrom helpers import once\n"
                                    "@pytest.fixture(scope='module')\ndef fx():\n"
                                    "    if once('crashed'):\n        os.abort()  # as XLA did, from C++\n"
                                    "    return 1\n"
                                    "def test_a1(fx): assert fx == 1\ndef test_a2(fx): assert fx == 1\n")
    (root / "test_b.py").write_text("def test_b(): pass\n")
    (root / "test_c.py").write_text("import time\nfrom helpers import once\n"
                                    "def test_hangs_once():\n    if once('hung'):\n        time.sleep(60)\n"
                                    "def test_c(): pass\n")
    if failing:
        (root / "test_d.py").write_text("def test_fails(): assert 1 == 2\n")
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTEST_")}
    return subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-n", "2", "--dist",
                           "loadgroup", "--timeout", "4", "--timeout-method", "thread", "-c", os.devnull,
                           "--rootdir", str(root), str(root)], cwd=root, env=env, capture_output=True, text=True,
                          timeout=300)


def test_a_crash_and_a_hang_whose_tests_then_pass_end_green_an_assertion_does_not(tmp_path):
    """One session with a test that fails besides a crash and a hang that then pass: red, and the summary
    names the crashes; the same session without the failing test is the pure function's case below."""
    red = _suite(tmp_path, failing=True)
    assert red.returncode == 1, red.stdout[-3000:]
    assert "test_a.py::test_a1: its worker died; the test passed on the replacement worker" in red.stdout
    assert "test_c.py::test_hangs_once: its worker died; the test passed" in red.stdout  # ended by the timeout
    assert "the session stays failed" in red.stdout and "FAILED test_d.py::test_fails" in red.stdout
    # the failing test gone, the same reports make a green session (its state, read by ``recovered``)
    (tmp_path / "test_d.py").unlink()
    for name in ("crashed", "hung"):
        (tmp_path / name).unlink()
    ok = _suite(tmp_path, failing=False)
    assert ok.returncode == 0 and "every test passed once its worker was replaced: exit status 0" in ok.stdout


def test_recovered_needs_every_crashed_test_passed_and_every_test_reported():
    state = {"collected": {"a", "b"}, "crashed": {"a"}, "failed": set(), "done": {"a", "b"}, "passed": {"a", "b"}}
    assert wc.recovered(state)
    assert not wc.recovered({**state, "failed": {"b"}})  # a real failure
    assert not wc.recovered({**state, "passed": {"b"}})  # the crashed test never passed
    assert not wc.recovered({**state, "done": {"a"}})  # a test that never ran (workers used up)
    assert not wc.recovered({**state, "crashed": set()})  # nothing crashed: nothing to forgive
    assert wc._test("t.py::f[x@y]@grp") == "t.py::f[x@y]" and wc._test("t.py::f[x@y]") == "t.py::f[x@y]"
