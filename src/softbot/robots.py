"""re-export until merge: the robot-file functions live in ``softbot.robotfile.document`` and the
registry of kinds in ``softbot.studies.kinds``. studies/sweep.py, studies/frame_sweeps.py,
studies/crawler_studies.py, interfaces/cli/sweep.py, interfaces/cli/modes.py, tests/test_sweep.py,
tests/test_frame_sweeps.py and benchmarks/bench_walk.py still import this module; the coordinator
switches them over (the CLI modules import ``softbot.studies.kinds`` on use, since it loads the
compute layers and ``--help`` must not).

``ROBOT_KINDS`` (module names, imported on use) stays here so that a kind registered by name (the
sweep tests' fake kind) is found; ``kind_module`` falls back to it for kinds the studies registry lacks.
"""

from __future__ import annotations

import importlib
from types import ModuleType
from typing import Any

from softbot.robotfile.document import load_robot_file, resolve_name, settable_names, with_values

__all__ = ["ROBOT_KINDS", "kind_module", "load_robot_file", "resolve_name", "settable_names", "with_values"]

ROBOT_KINDS: dict[str, str] = {
    "chain": "softbot.studies.chain_outputs",
    "frame": "softbot.studies.frame_outputs",
}


def kind_module(doc: dict[str, Any]) -> ModuleType:
    from softbot.studies import kinds  # imported on use: the CLI's --help must not load the compute layers

    kind = doc.get("kind")
    if kind not in kinds.KINDS and kind in ROBOT_KINDS:
        return importlib.import_module(ROBOT_KINDS[str(kind)])
    return kinds.kind_module(doc)
