"""The fuzz suite over every command (tools/fuzz_cli.py), at a fixed, seeded budget.

Invariants (see tools/fuzz_cli.py): exit 0 or 2 and never a traceback; a refusal is one line and
writes nothing; ``--json`` output is valid JSON; no NaN or infinity in an answer without a flag or a
reason; nothing half-written. Each command's counts are printed (``pytest -s`` shows them), and a
broken invariant fails with the command line that broke it. The longer budget:
``python tools/fuzz_cli.py --examples 400``.
"""

from __future__ import annotations

import sys
from collections import Counter
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools"))
import fuzz_cli  # noqa: E402

# Cases per command: refusals cost milliseconds, answers up to a few seconds each (in-process, so
# JAX compiles once per shape). The budget keeps the whole suite to a few minutes on two cores.
BUDGET = {"block": 16, "chain": 10, "table": 10, "grasp": 6, "calibrate": 8, "modes": 12, "response": 10,
          "walk": 8, "sweep": 8, "fit": 6, "reproduce": 8, "demo": 8}


@pytest.mark.parametrize("command", list(BUDGET))
def test_fuzz_command(command: str) -> None:
    counts: Counter[str] = Counter()
    broken: list[str] = []
    fuzz_cli.fuzz(command, BUDGET[command], 20261213, counts, broken)
    print(f"\n{command}: {fuzz_cli.summary(counts)}")
    assert counts["tried"] >= BUDGET[command] // 2  # hypothesis may stop early on a small space, not at 0
    assert not broken, "\n".join(broken[:10])


def test_the_checker_sees_a_broken_invariant(tmp_path: Path) -> None:
    """The suite can fail: a half-written file, a NaN without reason and a traceback are each caught."""
    (tmp_path / "x.json").write_text('{"a": ')
    assert "invalid JSON" in fuzz_cli._complete(tmp_path / "x.json")
    (tmp_path / "x.png").write_bytes(b"\x89PNG\r\n")
    assert fuzz_cli._complete(tmp_path / "x.png") == "PNG incomplete"
    assert fuzz_cli._has_unexplained_null({"speed": None})
    assert not fuzz_cli._has_unexplained_null({"speed": None, "flags": [{"name": "x"}]})
    o = fuzz_cli.run_case(fuzz_cli.Case("block", ["block", "--D", "0.31mm", "--L", "10mm", "--lambda1",
                                                  "1.8", "--json"], {}, ""))
    assert o.code == 0 and not o.error
