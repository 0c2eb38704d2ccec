"""softbot: models, simulates and designs robots driven by smart materials.

The numerical core is JAX in float64. Importing softbot changes no global setting and imports
neither JAX nor pint (``softbot --help`` and a refused input need not wait a second for them). Call
``softbot.configure()`` once before computing: it switches JAX to float64 and turns on softbot's
persistent compilation cache (``SOFTBOT_JAX_CACHE``; softbot.configuration says how). The
``softbot`` command does so itself; softbot's entry points refuse to compute in float32
(``softbot.configuration.PrecisionError``, naming the fix) rather than return float32 numbers.
"""

from __future__ import annotations

from types import MappingProxyType
from typing import Any

from softbot.configuration import PrecisionError, configure
from softbot.errors import InputError
from softbot.units import parse_quantity, to_si

__version__ = "0.1.0"

# The public API: what a Python user imports as ``softbot.NAME`` (docs/api.md shows each in use).
# Each name is imported from its module on first access (PEP 562), so ``import softbot`` still
# imports neither JAX nor pint; ``from softbot.analyses.modes import modes`` works as well.
_LAZY = MappingProxyType({
    # robot files (TOML documents with units)
    "load_robot_file": "softbot.robotfile.document",
    "with_values": "softbot.robotfile.document",
    "load_frame_robot": "softbot.robotfile.frame_robot:load",
    "load_walking_robot": "softbot.robotfile.walker:load_walking_robot",
    "read_chain": "softbot.robotfile.chain",
    "build_chain": "softbot.robotfile.chain",
    # models
    "FrameBuilder": "softbot.models.frame",
    "FrameModel": "softbot.models.frame",
    "Section": "softbot.models.frame",
    "make_block": "softbot.components.dea_block",
    "BlockParams": "softbot.components.dea_block",
    "make_chain": "softbot.models.chain",
    "Chain": "softbot.models.chain",
    "design": "softbot.models.designs",
    "Gripper": "softbot.models.gripper",
    "make_finger": "softbot.models.gripper",
    "Energy": "softbot.energy",
    # analyses
    "modes": "softbot.analyses.modes",
    "response": "softbot.analyses.frame_response",
    "static": "softbot.analyses.harmonic",
    "frequency_response": "softbot.analyses.harmonic",
    "locomotion": "softbot.analyses.harmonic",
    "walk": "softbot.analyses.gait",
    "minimize": "softbot.analyses.equilibrium",
    "follow": "softbot.analyses.equilibrium",
    "Equilibrium": "softbot.analyses.equilibrium",
    "solve_block": "softbot.analyses.bending",
    "solve_chain": "softbot.analyses.bending",
    "sweep_block": "softbot.analyses.bending",
    "sweep_chain": "softbot.analyses.bending",
    "grasp": "softbot.analyses.grasp",
    # studies
    "parse_axis": "softbot.studies.engines.sweep",
    "run_sweep": "softbot.studies.engines.sweep",
    "fit": "softbot.studies.engines.fit",
    "parse_target": "softbot.studies.engines.fit",
    "lookup_table": "softbot.studies.engines.table",
    # results
    "Result": "softbot.results",
    "Flag": "softbot.results",
    "dumps": "softbot.results",
    # the validity envelope (data/validity/*.toml)
    "check_validity": "softbot.validity:check",
})

__all__ = ["InputError", "PrecisionError", "configure", "parse_quantity", "to_si", "__version__", *_LAZY]


def __getattr__(name: str) -> Any:
    where = _LAZY.get(name)
    if where is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    import importlib

    module, _, attr = where.partition(":")
    value = getattr(importlib.import_module(module), attr or name)
    globals()[name] = value  # later accesses skip this function
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))
