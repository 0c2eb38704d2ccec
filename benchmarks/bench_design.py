"""Design-search benchmarks: the exhaustive m = 3 chain search of ``softbot design chain`` at one voltage.

Cases (rates in chains per second; compile time reported separately):
  chain3_exhaustive_unloaded   all 84³ = 592,704 three-block chains, coupled equilibria (block weights)
                               at 2 kV, no tip load            vs SciPy fsolve per chain on a sample
  chain3_exhaustive_loaded     the same with a 3 g tip weight  vs the same fsolve
  design_chain3_end_to_end     ``design_chain``: the exhaustive m = 3 search for one tip target at 2 kV, top 5,
                               each verified by sweep_chain (second call: compiled)   vs the fsolve search
  design_chain4_beam_and_bound m = 4 (49.8 million chains): beam search, its rigorous bound and gap, then
                               branch and bound (``prove``); reports whether it proved the optimum

The machine is shared: each case reports wall and CPU seconds and the load average around the run.
"""

from __future__ import annotations

import os
import time

import jax
import numpy as np

import softbot  # noqa: F401
from baseline_numpy import block_constants, fsolve_chain
from softbot.analyses.chain_batch import solve_design_chains
from softbot.analyses.design.design_chain import design_chain, design_table
from softbot.analyses.design.design_inputs import parse_target
from softbot.components import dea_block as blk
from softbot.models.designs import N_DESIGNS, design


def _timed(fn):
    c, t = time.process_time(), time.perf_counter()
    out = fn()
    jax.block_until_ready(out)
    return time.perf_counter() - t, time.process_time() - c, out


def run() -> dict:
    ids = list(range(1, N_DESIGNS + 1))
    table = design_table(ids)
    n = len(ids)
    index = np.stack(np.meshgrid(*[np.arange(n)] * 3, indexing="ij"), -1).reshape(-1, 3)
    phi = np.zeros(index.shape)
    rng = np.random.default_rng(0)
    sample = rng.integers(0, len(index), 24)
    cs = [block_constants(*design(i)) for i in ids]
    cases = []
    for name, grams in (("chain3_exhaustive_unloaded", 0.0), ("chain3_exhaustive_loaded", 3.0)):
        V, W = 2000.0, grams * 1e-3 * blk.G
        compile_s, _, _ = _timed(lambda V=V, W=W: solve_design_chains(table, index, phi, V, W).theta)
        # the first full-size run after the compile is 20-50 % slower than the following ones (allocation of
        # the large outputs, the thread pool's first use): a warm-up run, then the fastest of three
        warm, _, _ = _timed(lambda V=V, W=W: solve_design_chains(table, index, phi, V, W))
        load0 = os.getloadavg()[0]
        runs = [_timed(lambda V=V, W=W: solve_design_chains(table, index, phi, V, W)) for _ in range(3)]
        load1 = os.getloadavg()[0]
        wall, cpu, r = min(runs, key=lambda x: x[0])
        median = sorted(x[0] for x in runs)[1]
        theta = np.asarray(r.theta)
        tb = time.perf_counter()
        ref = np.array([fsolve_chain(np.zeros(3), V, W, [cs[i] for i in index[k]]) for k in sample])
        base_rate = len(sample) / (time.perf_counter() - tb)
        cases.append({
            "name": name, "unit": "chains/s", "softbot": len(index) / wall, "baseline": base_rate,
            "ratio": len(index) / wall / base_rate, "compile_s": max(0.0, compile_s - wall),
            "chains": len(index), "wall_s": wall, "median_wall_s": median, "first_run_wall_s": warm,
            "cpu_s": cpu, "baseline_extrapolated_s": len(index) / base_rate,
            "ok_fraction": float(np.mean(np.asarray(r.ok))),
            "max_abs_diff_vs_fsolve_rad": float(np.max(np.abs(theta[sample] - ref))),
            "load_average_before_after": [load0, load1], "cores": os.cpu_count(),
        })
    base_search_s = cases[0]["baseline_extrapolated_s"]
    target = parse_target("10,0,40mm @ 2kV")
    t = time.perf_counter()
    design_chain([target], 3, ids, [[0.0]] * 3, np.array([2000.0]), top_k=5)
    first = time.perf_counter() - t
    wall, cpu, r = _timed(lambda: design_chain([target], 3, ids, [[0.0]] * 3, np.array([2000.0]), top_k=5))
    cases.append({
        "name": "design_chain3_end_to_end", "unit": "searches/s", "softbot": 1 / wall, "baseline": 1 / base_search_s,
        "ratio": base_search_s / wall, "compile_s": first - wall, "wall_s": wall, "cpu_s": cpu,
        "best_error_mm": r.designs[0].error * 1e3, "verified_stable": all(d.stable for d in r.designs),
        "dropped": len(r.dropped), "load_average": os.getloadavg()[0],
    })
    # m = 4 (84^4 = 49.8 million chains): the beam search with its rigorous bound, then branch and bound
    t4 = parse_target("25,0,45mm @ 2kV")
    wall4, cpu4, r4 = _timed(lambda: design_chain([t4], 4, ids, [[0.0]] * 4, np.array([2000.0]), top_k=3,
                                                  prove=True, refine=False))
    space4 = float(n) ** 4
    c4 = r4.certificate
    cases.append({
        "name": "design_chain4_beam_and_bound", "unit": "searches/s", "softbot": 1 / wall4,
        "baseline": 1 / (space4 / base_rate), "ratio": space4 / base_rate / wall4, "compile_s": 0.0,
        "wall_s": wall4, "cpu_s": cpu4, "space_chains": space4, "evaluated_chains": r4.evaluated,
        "best_error_mm": r4.designs[0].search_error * 1e3 if r4.designs else None,
        "bound_mm": None if r4.bound is None else r4.bound * 1e3,
        "gap_mm": None if r4.gap is None else r4.gap * 1e3,
        "proven": None if c4 is None else c4.proven, "stopped_at_block": None if c4 is None else c4.stopped_at,
        "note": "baseline: the exhaustive fsolve search of the same space, extrapolated; compile included in wall",
    })
    return {"benchmark": "design", "cases": cases}
