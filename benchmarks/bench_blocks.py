"""Building-block benchmarks: softbot against plain SciPy fsolve baselines, in one run.

Cases (rates in items per second; compile time reported separately):
  single_block_batched   single-block equilibria, batched        vs fsolve point by point
  chain4_single_call     one 4-block chain solve (Newton)         vs fsolve on a NumPy energy
  chain4_batched         4-block chain solves under vmap          vs the same fsolve
                         (``other_chain_first_call_s``: the first call for another chain of the same
                         shape, which reuses the compiled solve: a run, not a compile)
  table_84x29x5          the 84-design table at 29 V x 5 loads    vs fsolve over its 12,180 points
"""

from __future__ import annotations

import time

import jax
import jax.numpy as jnp
import numpy as np

import softbot  # noqa: F401
from baseline_numpy import block_constants, block_gradient, fsolve_block, fsolve_chain
from softbot.analyses.bending import solve_blocks_checked, solve_chain, solve_chains
from softbot.components import dea_block as blk
from softbot.models.chain import make_chain
from softbot.models.designs import design
from softbot.studies.engines.table import lookup_table


def _best(fn, repeat=5):
    best = np.inf
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def _case(name, unit, soft, base, compile_s, **extra):
    return {"name": name, "unit": unit, "softbot": soft, "baseline": base, "ratio": soft / base,
            "compile_s": compile_s, **extra}


def run() -> dict:
    rng = np.random.default_rng(0)
    cases = []

    # single blocks, batched
    N = 400_000
    ids = rng.integers(1, 85, N)
    dl = np.array([design(int(i)) for i in range(1, 85)])
    D, L, lam = dl[ids - 1, 0], dl[ids - 1, 1], dl[ids - 1, 2]
    V = rng.uniform(0, 2.8e3, N)
    W = rng.choice([0.0, 1, 3, 6, 11, 21], N) * 1e-3 * blk.G
    P = jax.vmap(lambda a, b, c: blk.make_block({"D": a, "L": b, "lambda1": c}))(jnp.asarray(D), jnp.asarray(L),
                                                                                 jnp.asarray(lam))
    Vj, Wj = jnp.asarray(V), jnp.asarray(W)
    t = time.perf_counter()
    th, ok = solve_blocks_checked(P, Vj, Wj)
    compile_s = time.perf_counter() - t
    dt = _best(lambda: solve_blocks_checked(P, Vj, Wj))
    n_base = 2000
    tb = time.perf_counter()
    ref = [fsolve_block(D[k], L[k], lam[k], V[k], W[k]) for k in range(n_base)]
    base_rate = n_base / (time.perf_counter() - tb)
    err = float(np.max(np.abs(np.asarray(th[:n_base]) - np.array(ref))))
    # the hand-written NumPy gradient vanishes at softbot's solutions: an independent check of the autodiff
    c0 = block_constants(D[0], L[0], lam[0])
    resid = abs(block_gradient(float(th[0]), V[0], W[0], c0))
    cases.append(_case("single_block_batched", "equilibria/s", N / dt, base_rate, compile_s,
                       ok_fraction=float(np.mean(np.asarray(ok))), max_abs_diff_rad=err, numpy_residual=resid))

    # 4-block chain
    chain_ids = (63, 43, 39, 22)
    blocks = [blk.make_block(dict(zip(("D", "L", "lambda1"), design(i), strict=True))) for i in chain_ids]
    chain = make_chain(blocks)
    t = time.perf_counter()
    r = solve_chain(chain, 2800.0, 0.03)
    r.x.block_until_ready()
    compile_chain = time.perf_counter() - t
    reps = 300
    dt1 = _best(lambda: [solve_chain(chain, 2800.0, 0.03).x.block_until_ready() for _ in range(reps)], 3) / reps
    cs = [block_constants(*design(i)) for i in chain_ids]
    nb = 20
    tb = time.perf_counter()
    for _ in range(nb):
        ref_chain = fsolve_chain(np.zeros(4), 2800.0, 0.03, cs)
    chain_base = nb / (time.perf_counter() - tb)
    cases.append(_case("chain4_single_call", "solves/s", 1 / dt1, chain_base, compile_chain,
                       seconds_per_call=dt1, max_abs_diff_rad=float(np.max(np.abs(np.asarray(r.x) - ref_chain))),
                       converged=bool(r.converged)))

    NB = 20_000
    Vc = jnp.asarray(rng.uniform(0, 2.8e3, NB))
    Wc = jnp.asarray(rng.uniform(0, 0.2, NB))
    t = time.perf_counter()
    xs, oks = solve_chains(chain, Vc, Wc)
    xs.block_until_ready()
    compile_b = time.perf_counter() - t
    dtb = _best(lambda: solve_chains(chain, Vc, Wc)[0].block_until_ready(), 3)
    # another chain of the same shape is an argument of the same compiled solve: its first call is a run
    other = make_chain([blk.make_block(dict(zip(("D", "L", "lambda1"), design(i), strict=True)))
                        for i in (22, 39, 43, 63)], phi=[0.0, 0.5, 0.0, -0.5])
    t = time.perf_counter()
    solve_chains(other, Vc, Wc)[0].block_until_ready()
    first_other = time.perf_counter() - t
    cases.append(_case("chain4_batched", "solves/s", NB / dtb, chain_base, compile_b,
                       ok_fraction=float(np.mean(np.asarray(oks))), other_chain_first_call_s=first_other))

    # the look-up table
    volts = np.arange(0, 2.85e3, 100.0)
    loads = np.array([1, 3, 6, 11, 21]) * 1e-3 * blk.G
    t = time.perf_counter()
    tab = lookup_table(volts, loads)
    compile_t = time.perf_counter() - t
    dtt = _best(lambda: lookup_table(volts, loads), 5)
    n_pts = 84 * len(volts) * len(loads)
    cases.append(_case("table_84x29x5", "tables/s", 1 / dtt, base_rate / n_pts, compile_t, seconds_per_table=dtt,
                       points=n_pts, all_valid=bool(tab.valid.all())))
    return {"benchmark": "blocks", "cases": cases}
