"""The process-wide JAX settings softbot computes with, set only when asked: ``softbot.configure()``.

softbot's numerics are float64 throughout (tolerances such as 1e-10 on a Newton step, or energy
balances to 1e-8, mean nothing in float32). JAX's default is float32, and its settings are global
to the process, so importing softbot changes none of them: your own JAX code runs as it would
without softbot. Call ``softbot.configure()`` once (the ``softbot`` command and the test suite do):

* ``x64=True`` switches JAX to float64 (``jax_enable_x64``);
* ``compile_cache`` persists XLA compilations across runs, so a second run starts in well under a
  second: ``None`` (default) reads ``SOFTBOT_JAX_CACHE`` (``0`` turns it off, a directory moves it),
  else ``$XDG_CACHE_HOME/softbot/jax`` (``~/.cache/softbot/jax``); ``False`` none; a path there.

``configure`` does not import JAX (``softbot --help`` and an input refused early do not wait a
second for it): if JAX is not imported yet, the settings are applied the moment it is. It also sets
``JAX_ENABLE_X64`` in the environment, so processes started from this one (Dask workers) compute in
float64 too.

softbot's entry points that need float64 (assembling a frame, the equilibrium solvers, the walking
engine) call ``require_x64`` and refuse to run in float32 with one line saying what to call:
an answer computed in float32 would look fine and be wrong.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Sequence
from importlib.machinery import ModuleSpec
from types import ModuleType
from typing import Any


class PrecisionError(RuntimeError):
    """softbot asked to compute while JAX is in float32."""


def cache_dir(compile_cache: str | os.PathLike[str] | bool | None = None) -> str | None:
    """Where the compilation cache lives (``configure``'s rule), or None for no cache."""
    if compile_cache is False:
        return None
    if compile_cache is None or compile_cache is True:
        where = os.environ.get("SOFTBOT_JAX_CACHE", "")
        if where == "0":
            return None
        if not where:
            where = os.path.join(_cache_base(), "softbot", "jax")
    else:
        where = os.fspath(compile_cache)
    return _made(where)


def units_dir(compile_cache: str | os.PathLike[str] | bool | None = None) -> str | None:
    """Where pint's parsed unit definitions are kept (``softbot.units.keep_definitions``):
    ``$XDG_CACHE_HOME/softbot/units`` (``~/.cache/softbot/units``) wherever the compilation cache is, and
    nowhere where there is none (``compile_cache`` False, ``SOFTBOT_JAX_CACHE=0``). They depend on pint's
    definitions alone, so a compile cache moved elsewhere (a clean CI run's) need not move them."""
    return None if cache_dir(compile_cache) is None else _units_place()


def _units_place() -> str | None:
    return _made(os.path.join(_cache_base(), "softbot", "units"))


def _cache_base() -> str:
    return os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")


def _made(where: str) -> str | None:
    try:
        os.makedirs(where, exist_ok=True)
    except OSError:
        return None  # an unwritable cache place costs time, not correctness
    return where


def configure(x64: bool = True, compile_cache: str | os.PathLike[str] | bool | None = None) -> None:
    """Set JAX for softbot, for the whole process: float64 (``x64``) and the persistent compilation
    cache (``compile_cache``: None = ``SOFTBOT_JAX_CACHE`` or ``~/.cache/softbot/jax``, False = none,
    or a directory), XLA's Eigen pool single-threaded (``single_threaded_eigen``) and XLA's CPU code made by
    its loop emitters (``loop_emitters``), and pint's parsed unit definitions kept (``units_dir``). Does not import JAX;
    applied when JAX is imported if it is not yet. Float64 and the cache are also put in the environment,
    for the processes this one starts (Dask workers: they share the cache, not only this process)."""
    settings: dict[str, Any] = {"jax_enable_x64": bool(x64)}
    where = cache_dir(compile_cache)
    if where is not None:
        settings.update(jax_compilation_cache_dir=where, jax_persistent_cache_min_compile_time_secs=0.05,
                        jax_persistent_cache_min_entry_size_bytes=0)
    os.environ["JAX_ENABLE_X64"] = "1" if x64 else "0"  # inherited by the processes this one starts
    # and the cache too (JAX reads each setting from its upper-case name): a Dask worker (``--workers``)
    # does not call configure(), so each fresh worker compiled anew what this process had compiled
    for name in _CACHE_SETTINGS:
        if where is None:
            os.environ.pop(name.upper(), None)
        else:
            os.environ[name.upper()] = str(settings[name])
    single_threaded_eigen()
    loop_emitters()
    from softbot import units

    units.keep_definitions(None if where is None else _units_place())  # units_dir's rule, the cache resolved once
    jax = sys.modules.get("jax")
    if jax is not None and hasattr(jax, "config"):
        _apply(jax, settings)
    else:  # one hook: a later configure() replaces an earlier one's settings
        sys.meta_path[:] = [f for f in sys.meta_path if not isinstance(f, _ApplyOnImport)]
        sys.meta_path.insert(0, _ApplyOnImport(settings))


_CACHE_SETTINGS = ("jax_compilation_cache_dir", "jax_persistent_cache_min_compile_time_secs",
                   "jax_persistent_cache_min_entry_size_bytes")

EIGEN_FLAG = "--xla_cpu_multi_thread_eigen"


def single_threaded_eigen() -> None:
    """``--xla_cpu_multi_thread_eigen=false`` added to ``XLA_FLAGS`` (a value the user set is kept).

    Why: a kernel that splits its work over XLA's CPU pool and waits for the parts from one of that pool's
    threads can deadlock when programs run side by side from several threads (softbot's batches, one per
    core: ``softbot.analyses.gait_run``), since every pool thread may end up waiting. Eigen's multithreaded
    dots and convolutions do so; the flag keeps them on their own thread. (The walking runs that hung in
    CI twice, 2026-12-24, were the other such kernel, jaxlib's batched LAPACK calls: gdb showed both pool
    threads in ``jax::ParallelBatchMap``, the flag set; the walking program now makes no custom call,
    ``walking.spd_inverse``, and ``gait_run.side_by_side_safe`` runs one that does batch by batch.) It costs
    nothing measurable here (the leg study 45.3 s with it, 43.0 s without, one run each): softbot's
    parallelism is its batches, not Eigen's. Read when JAX starts its CPU backend, so it acts where
    ``configure`` runs before the first computation (the ``softbot`` command, the tests); the processes
    this one starts inherit it."""
    _add_xla_flag(EIGEN_FLAG, "false")


EMITTERS_FLAG = "--xla_cpu_use_fusion_emitters"
# the jaxlib releases whose XLA knows EMITTERS_FLAG and was measured with it: XLA stops at start-up on a flag
# it does not know, so a release not measured gets XLA's own default (slower compiles, nothing else)
EMITTERS_MEASURED = ("0.10.",)


def loop_emitters(jaxlib_version: str | None = None) -> bool:
    """``--xla_cpu_use_fusion_emitters=false`` added to ``XLA_FLAGS`` where this jaxlib was measured with
    it (``EMITTERS_MEASURED``; a value the user set is kept); whether it is in the flags now.

    Why: XLA's CPU fusion emitters (its default now) take far longer to compile softbot's large programs
    (a chain's Newton solve, the walking engine's run) than the loop emitters before them, and the code
    they make runs no faster there. It does run faster in one engine: ``analyses.stickslip`` (no command
    uses it; ``benchmarks/run.py stickslip``) made 900-1020x its SciPy reference with the fusion emitters
    against 700-710x with the loop emitters (two runs each way, alternating, 2026-12-25), so a user of
    that engine may set ``XLA_FLAGS=--xla_cpu_use_fusion_emitters=true`` (kept: see below).
    Measured on a 2-core machine, jaxlib 0.10.2, a fresh compile cache each
    time, 54 tests (test_design, test_energy, test_bristle_robot) run twice each way: 316 and 312 s with
    the fusion emitters, 235 and 232 s with the loop emitters; XLA's compile time in the first pair 320 →
    185 s (the walking program 8.8 → 6.0 s a batch shape, a chain table's solve 4.3 → 1.8 s).
    ``benchmarks/run.py walk blocks``, two runs each way: the same steps/s and solves/s within the
    machine's noise (walking 2.29e6/1.51e6 → 2.23e6/1.56e6 steps/s; a 4-block chain's batched solves
    2.4e4/3.0e4 → 4.6e4/3.2e4 a second), compiles 10-30 % shorter. The arithmetic differs by round-off
    at most: the crawler prototype's chaotic 240 Hz gait is bit for bit the same under both (108.18096599748962
    mm/s, its half-step check 1.7 %); the test command's other-arithmetic pass runs with the fusion
    emitters (the Makefile's ``OTHER_ARITHMETIC``), so a test that held under one of them only would fail there."""
    if jaxlib_version is None:
        jaxlib_version = installed_jaxlib()
    if jaxlib_version.startswith(EMITTERS_MEASURED):
        _add_xla_flag(EMITTERS_FLAG, "false")
    return EMITTERS_FLAG in os.environ.get("XLA_FLAGS", "")


def installed_jaxlib() -> str:
    """The installed jaxlib's version ("" where it is not installed as a distribution), read from its
    ``jaxlib-VERSION.dist-info`` folder beside the package (the wheel's standard name), so that neither
    jaxlib nor ``importlib.metadata`` is imported: importing the latter took 50 ms (``python -X importtime``),
    and ``softbot --help`` went from 0.137 to 0.111 s median wall without it.
    Anything else installed is asked of ``importlib.metadata``."""
    import importlib.util

    spec = importlib.util.find_spec("jaxlib")  # finds, does not import
    if spec is None:
        return ""
    for where in spec.submodule_search_locations or ():
        site = os.path.dirname(where)
        try:
            found = [n for n in os.listdir(site) if n.startswith("jaxlib-") and n.endswith(".dist-info")]
        except OSError:  # a folder that cannot be listed: asked of importlib.metadata below
            continue
        if len(found) == 1:
            return found[0][len("jaxlib-"):-len(".dist-info")]
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("jaxlib")
    except PackageNotFoundError:  # not installed as a distribution: XLA's default
        return ""


def _add_xla_flag(flag: str, value: str) -> None:
    """``flag=value`` appended to ``XLA_FLAGS`` unless the flag is there already (the user's value kept)."""
    flags = os.environ.get("XLA_FLAGS", "")
    if flag not in flags:
        os.environ["XLA_FLAGS"] = f"{flags} {flag}={value}".strip()


def _apply(jax: Any, settings: dict[str, Any]) -> None:
    for name, value in settings.items():
        jax.config.update(name, value)


class _ApplyOnImport:
    """A one-shot import hook installed by ``configure`` (never by importing softbot): the first
    ``import jax`` is found by the other finders as usual, and the settings are applied as soon as
    the ``jax`` package has executed, before the importer gets it back."""

    def __init__(self, settings: dict[str, Any]) -> None:
        self.settings = dict(settings)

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
        settings = self.settings

        def exec_then_apply(module: ModuleType) -> None:
            exec_module(module)
            if module.__name__ == "jax":
                _apply(module, settings)

        loader.exec_module = exec_then_apply  # type: ignore[method-assign]
        return spec


def x64_enabled() -> bool:
    """Whether JAX computes in float64 here and now (``jax.enable_x64`` contexts included)."""
    import jax
    import jax.numpy as jnp

    return bool(jax.dtypes.canonicalize_dtype(jnp.float64) == jnp.float64)


def require_x64(what: str) -> None:
    """Refuse to compute ``what`` in float32, naming the fix."""
    if not x64_enabled():
        raise PrecisionError(
            f"{what} computes in float64, but JAX is in float32: call softbot.configure() once before "
            "using softbot (or jax.config.update('jax_enable_x64', True))")
