"""The batch runner of the walking engine: many (robot, frequency, amplitude) items under one compiled
``vmap``, in equal batches side by side on the cores (``_run_items``), each run a transient and the
measured cycles in scans (``_run``); and the rerun at half the time step folded into the gaits."""

from __future__ import annotations

import dataclasses
import os
import threading
from concurrent.futures import ThreadPoolExecutor
from functools import partial
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from softbot.analyses import gait_stats as gs
from softbot.analyses import walking as wk
from softbot.analyses.gait_measure import _gait
from softbot.analyses.gait_results import Gait
from softbot.analyses.gait_steps import SAVES, check_walk_size
from softbot.analyses.gait_system import Prepared, batch_system
from softbot.configuration import require_x64
from softbot.errors import InputError

FULL_CYCLES = 10  # measured cycles whose whole state is kept (trajectories, the small-deflection check)


def _run(sys_: wk.WalkingSystem, q0: Any, com: Any, solver: wk.MoreauJean, steps: Any, n_transient: Any,
         n_measure: int, n_full: int, saves: int):
    """The run in three loops over saves (one compiled step): the transient, saved nothing; the
    measured cycles before the last ``n_full``, the feet's slip and the centre of mass at every save;
    the last ``n_full`` cycles, the whole state (q, contact) too. ``s1`` is the state where the
    transient ends (flights reset there). Each measured phase's outputs are its scan's own stacked
    outputs: a buffer carried through one scan and written with a select at every save costs more than
    the 8 steps between saves (the run was 2-3x slower that way). The steps per cycle (``steps``, of
    which ``solver.steps_per_cycle`` is ignored) and the transient's cycles are traced counts, so one
    compiled run serves every time step and transient of a batch shape (a peak's half-step rerun, a
    design that needs a finer step, a shorter transient): each was a compilation of its own."""
    s0 = wk.init_fn(sys_, q0)
    ops = wk.operators(sys_, solver, steps)
    inner = steps // saves

    def cycle_part(s: wk.WalkingState) -> wk.WalkingState:
        return jax.lax.fori_loop(0, inner, lambda _, x: wk.step_fn(sys_, x, solver, ops), s)

    def seen(s: wk.WalkingState, _: None) -> tuple[wk.WalkingState, Any]:
        s = cycle_part(s)
        return s, (sys_.Wt @ s.q, com @ s.q)

    def whole(s: wk.WalkingState, _: None) -> tuple[wk.WalkingState, Any]:
        s = cycle_part(s)
        return s, (s.q, s.in_contact)  # the slip and the centre of mass follow from q (``_gait``)

    s = jax.lax.fori_loop(0, n_transient * saves, lambda _, x: cycle_part(x), s0)
    reset = n_transient > 0  # flights are measured from the transient's end
    s = dataclasses.replace(s, flight_run=jnp.where(reset, jnp.zeros_like(s.flight_run), s.flight_run),
                            longest_body_flight=jnp.where(reset, jnp.zeros_like(s.longest_body_flight),
                                                          s.longest_body_flight))
    s1 = s
    s, part = jax.lax.scan(seen, s, None, length=(n_measure - n_full) * saves)
    s2, hist = jax.lax.scan(whole, s, None, length=n_full * saves)
    return s1, s2, part, hist, wk.energy(sys_, s1), wk.energy(sys_, s2)


@partial(jax.jit, static_argnames=("solver", "n_measure", "n_full", "saves"))
def _run_many(sys_b: wk.WalkingSystem, q0s: Any, coms: Any, steps: Any, n_transient: Any, solver: wk.MoreauJean,
              n_measure: int, n_full: int, saves: int):
    """``_run`` of a batch of systems (leading axis), one compiled vmap: compiled once per batch shape
    and measured length, not traced again for every batch, time step or transient."""
    return jax.vmap(lambda s, q0, com: _run(s, q0, com, solver, steps, n_transient, n_measure, n_full, saves))(
        sys_b, q0s, coms)


BATCH = 256  # systems per vmapped call: larger batches fall out of the CPU's caches (1.1e6 vs 2e6 steps/s)


_COMPILED: dict[Any, tuple[Any, bool]] = {}


_COMPILING = threading.Lock()


def side_by_side_safe(hlo_text: str) -> bool:
    """Whether batches of a compiled program (its optimised HLO text) may run from several threads at once:
    not if it makes a custom call (LAPACK's ``lapack_*_ffi`` above all). Such a call splits its batch
    over XLA's CPU pool and waits for the parts from a thread of that pool: two at once, on two cores,
    left no thread to run the parts, and both waited for ever (a cold CI run hung so, twice, in the
    bristle robot's speed peaks; gdb showed both pool threads in ``jax::ParallelBatchMap``). The walking
    program has no custom call (``walking.spd_inverse``); this keeps a later one from hanging it."""
    return "custom_call_target=" not in hlo_text


def _compiled(args: tuple[Any, ...], solver: wk.MoreauJean, n_transient: int, n_measure: int,
              n_full: int) -> tuple[Any, bool]:
    """``_run_many`` compiled for batches shaped like ``args`` (kept: compiled once per shape and
    measured length in a process), so that the batches' threads call one executable, and whether its
    batches may run side by side (``side_by_side_safe``); it is called as ``run(*args, steps,
    n_transient)`` (``_counts``)."""
    solver = dataclasses.replace(solver, steps_per_cycle=SAVES)  # the steps are a traced argument
    leaves, tree = jax.tree_util.tree_flatten(args)
    key = (tree, tuple((np.shape(x), np.result_type(x)) for x in leaves), solver, n_measure, n_full)
    with _COMPILING:  # batches of threads side by side (softbot.studies.engines.sweep) compile it once
        if key not in _COMPILED:
            run = _run_many.lower(*args, *_counts(solver.steps_per_cycle, n_transient), solver,
                                  n_measure, n_full, SAVES).compile()
            _COMPILED[key] = (run, side_by_side_safe(run.as_text()))
        return _COMPILED[key]


def _counts(steps: int, n_transient: int) -> tuple[Any, Any]:
    """The traced counts of ``_run_many``: steps per cycle and transient cycles."""
    return jnp.asarray(steps, jnp.int64), jnp.asarray(n_transient, jnp.int64)


def cores() -> int:
    """The cores this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def _run_items(items: list[tuple[Prepared, float, float]], solver: wk.MoreauJean, n_cyc: int, n_meas: int,
               trajectories: bool, check_dt: bool = False) -> list[Gait]:
    """Gaits of (robot, frequency, amplitude) items under one vmap, in batches of ``BATCH`` systems
    padded to one shape (one compilation; batches that stay in cache run fastest on a CPU). With
    ``check_dt`` every item is run again with half the time step (``dt_sensitivity``)."""
    require_x64("the walking engine")
    if not 1 <= n_meas < n_cyc:
        raise InputError("--cycles", f"need more cycles ({n_cyc}) than measured cycles ({n_meas})")
    check_walk_size(n_cyc, solver.steps_per_cycle, check_dt)
    n_full = min(n_meas, FULL_CYCLES)
    q0s = np.stack([p.q0 for p, _, _ in items])
    coms = np.stack([p.com for p, _, _ in items])
    # equal batches of at most BATCH systems, the last padded with its last item: one shape, one
    # compilation; as many batches as there are cores at least (where there are two or more), run side
    # by side: XLA runs one batch on one core, and executions from separate threads run at once
    workers = cores()
    n_batches = -(-len(items) // BATCH)
    if n_batches > 1:
        n_batches = -(-n_batches // workers) * workers
    size = -(-len(items) // n_batches)
    starts = list(range(0, len(items), size))

    def batch_args(start: int) -> tuple[Any, ...]:
        part = items[start:start + size]
        pad = size - len(part)

        def padded(x: np.ndarray) -> Any:
            return jnp.asarray(np.concatenate([x[start:start + len(part)],
                                               np.repeat(x[start + len(part) - 1:][:1], pad, axis=0)]))

        return batch_system(part + [part[-1]] * pad), padded(q0s), padded(coms)

    first = batch_args(starts[0])
    run, parallel = _compiled(first, solver, n_cyc - n_meas, n_meas, n_full)

    def one_batch(k: int) -> Any:
        n = min(size, len(items) - starts[k])
        res = jax.device_get(run(*(first if k == 0 else batch_args(starts[k])),
                                 *_counts(solver.steps_per_cycle, n_cyc - n_meas)))
        return jax.tree_util.tree_map(lambda x: x[:n], res)

    if len(starts) == 1 or workers == 1 or not parallel:
        chunks = [one_batch(k) for k in range(len(starts))]
    else:
        with ThreadPoolExecutor(max_workers=min(workers, len(starts))) as pool:
            chunks = list(pool.map(one_batch, range(len(starts))))
    out = jax.tree_util.tree_map(lambda *xs: np.concatenate(xs), *chunks)
    gaits = [
        _gait(p, f, a, jax.tree_util.tree_map(lambda x, k=k: x[k], out), solver, n_meas, trajectories)
        for k, (p, f, a) in enumerate(items)
    ]
    if check_dt:
        gaits = with_time_step_check(items, gaits, solver, n_cyc, n_meas)
    return gaits


def half_step(solver: wk.MoreauJean) -> wk.MoreauJean:
    return dataclasses.replace(solver, steps_per_cycle=2 * solver.steps_per_cycle)


def with_time_step_check(items: list[tuple[Prepared, float, float]], gaits: list[Gait], solver: wk.MoreauJean,
                         n_cyc: int, n_meas: int) -> list[Gait]:
    """``gaits`` (of ``items``, run with ``solver``) with the mean speed of the same runs at half the
    time step: ``speed_fine``, ``dt_sensitivity`` and the ``not_converged`` flag updated."""
    fine = _run_items(items, half_step(solver), n_cyc, n_meas, False)
    return [checked(g, h.speed) for g, h in zip(gaits, fine, strict=True)]


def checked(g: Gait, speed_fine: float) -> Gait:
    """Gait ``g`` with the mean speed at half its time step (``speed_fine``) folded in."""
    dt = gs.dt_sensitivity(g.speed, speed_fine, g.frequency_hz)
    flags = [f for f in g.flags if f.name != "not_converged"]
    nc = gs.not_converged(g.cycle_sensitivity, dt, g.measured_cycles)
    return dataclasses.replace(g, speed_fine=float(speed_fine), dt_sensitivity=float(dt),
                               flags=tuple(flags + ([nc] if nc else [])))
