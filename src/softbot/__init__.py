"""softbot: models, simulates and designs robots driven by smart materials.

The numerical core is JAX in float64. Importing softbot does not import JAX (``softbot --help`` and
a refused input need not wait a second and more for it): it arranges that JAX, whenever it is
imported, by softbot or by you, before softbot or after it, has x64 switched on (and softbot's
compilation cache set) before any computation, so every module below may assume float64.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from importlib.machinery import ModuleSpec
from types import ModuleType
from typing import Any


def _enable_compilation_cache(jax: Any) -> None:
    """Persist XLA compilations across runs, so a second ``softbot`` call starts in well under a second.

    ``SOFTBOT_JAX_CACHE=0`` turns it off; ``SOFTBOT_JAX_CACHE=/some/dir`` moves it.
    """
    import os

    where = os.environ.get("SOFTBOT_JAX_CACHE", "")
    if where == "0":
        return
    if not where:
        base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
        where = os.path.join(base, "softbot", "jax")
    try:
        os.makedirs(where, exist_ok=True)
    except OSError:
        return
    jax.config.update("jax_compilation_cache_dir", where)
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.05)
    jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)


def _configure_jax(jax: Any) -> None:
    jax.config.update("jax_enable_x64", True)
    _enable_compilation_cache(jax)


class _ConfigureJaxOnImport:
    """A one-shot import hook: the first ``import jax`` (of any module of it) is found by the other
    finders as usual, and ``_configure_jax`` runs as soon as the ``jax`` package has executed, before
    the importer gets it back."""

    def find_spec(
        self, fullname: str, path: Sequence[str] | None = None, target: ModuleType | None = None
    ) -> ModuleSpec | None:
        if fullname != "jax":
            return None
        if self in sys.meta_path:
            sys.meta_path.remove(self)
        for finder in list(sys.meta_path):
            find = getattr(finder, "find_spec", None)
            spec = None if find is None else find(fullname, path, target)
            if spec is not None:
                break
        else:
            return None
        loader = spec.loader
        if loader is None or not hasattr(loader, "exec_module"):
            return spec
        exec_module = loader.exec_module

        def exec_then_configure(module: ModuleType) -> None:
            exec_module(module)
            if module.__name__ == "jax":
                _configure_jax(module)

        loader.exec_module = exec_then_configure  # type: ignore[method-assign]
        return spec


if "jax" in sys.modules:
    _configure_jax(sys.modules["jax"])
else:
    sys.meta_path.insert(0, _ConfigureJaxOnImport())

from softbot.errors import InputError  # noqa: E402
from softbot.units import parse_quantity, to_si  # noqa: E402

__version__ = "0.1.0"

# The public API: what a Python user imports as ``softbot.NAME`` (docs/api.md shows each in use).
# Each name is imported from its module on first access (PEP 562), so ``import softbot`` still
# imports neither JAX nor pint; ``from softbot.analyses.modes import modes`` works as well.
_LAZY: dict[str, str] = {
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
    "parse_axis": "softbot.studies.sweep",
    "run_sweep": "softbot.studies.sweep",
    "fit": "softbot.studies.fit",
    "parse_target": "softbot.studies.fit",
    "lookup_table": "softbot.studies.table",
    # results
    "Result": "softbot.results",
    "Flag": "softbot.results",
    "dumps": "softbot.results",
    # the validity envelope (data/validity/*.toml)
    "check_validity": "softbot.validity:check",
}

__all__ = ["InputError", "parse_quantity", "to_si", "__version__", *_LAZY]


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
