"""Walking engine benchmarks (``python benchmarks/run.py walk``).

1. The piezo crawler's reduced model (free frame, 8 elastic modes + static corrections, 2 feet),
   batched over drive frequencies under one vmap, against a plain NumPy loop of the same scheme
   (benchmarks/baseline_walk.py) stepping one system at a time: steps per second and ratio; the
   compile time apart. Both give the same positions (checked).
2. The paper's 16-design leg study with a per-design frequency search (110:700:10 Hz, 60
   frequencies, the example file's drive), as ``softbot sweep --peak-over`` runs it: wall time
   (target <= 60 s, issue 18).
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from baseline_walk import simulate_numpy
from softbot.analyses import gait
from softbot.analyses import walking as wk
from softbot.robotfile.document import load_robot_file, with_values
from softbot.studies.kinds.walk_answers import load

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "piezo_crawler.toml"


def _as_numpy(s: wk.WalkingSystem) -> dict[str, Any]:
    fr = s.friction
    return {"M": s.M, "C": s.C, "K": s.K, "f0": s.f0, "b": s.b, "amplitude": s.amplitude, "omega": s.omega,
            "Wn": s.Wn, "Wt": s.Wt, "gap0": s.gap0,
            "mu": (fr.mu_static_forward, fr.mu_static_backward, fr.mu_kinetic_forward, fr.mu_kinetic_backward)}


def _engine_case() -> dict[str, Any]:
    robot = load(load_robot_file(EXAMPLE))
    p = gait.prepare(robot)
    freqs = np.linspace(150.0, 450.0, 64)
    solver = wk.MoreauJean(steps_per_cycle=400)
    cycles = 10
    systems = gait.batch_system([(p, float(f), 120.0) for f in freqs])
    q0 = jnp.asarray(p.q0)
    run = jax.jit(jax.vmap(lambda s: wk.simulate(s, wk.init_fn(s, q0), solver, cycles)[0].q))
    t0 = time.perf_counter()
    jax.block_until_ready(run(systems))
    compile_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    q_end = np.asarray(jax.block_until_ready(run(systems)))
    wall = time.perf_counter() - t0
    steps = len(freqs) * cycles * solver.steps_per_cycle
    soft = steps / wall
    n_ref = 400 * 2
    one = gait.system(p, float(freqs[0]), 120.0)
    t0 = time.perf_counter()
    q_ref = simulate_numpy(_as_numpy(one), p.q0, 400, n_ref)
    ref = n_ref / (time.perf_counter() - t0)
    short = jax.jit(lambda s: wk.simulate(s, wk.init_fn(s, q0), solver, 2)[0].q)(one)
    diff = float(np.max(np.abs(np.asarray(short) - q_ref)) / max(np.max(np.abs(q_ref)), 1e-300))
    print(f"[walk] crawler reduced model ({p.reduced.n} modes, 2 feet), vmap over {len(freqs)} frequencies: "
          f"{soft:.3g} steps/s vs NumPy loop {ref:.3g} steps/s ({soft / ref:.0f}x); compile {compile_s:.2f} s; "
          f"NumPy and JAX positions agree to {diff:.1e} (relative); q_end finite: {bool(np.all(np.isfinite(q_end)))}")
    return {"name": "crawler reduced model, batched over 64 frequencies", "unit": "steps/s", "softbot": soft,
            "baseline": ref, "ratio": soft / ref, "compile_s": compile_s, "agreement": diff}


def _leg_study_case() -> dict[str, Any]:
    from softbot.studies.engines import sweep as sw
    from softbot.studies.kinds.registry import kind_module

    doc = load_robot_file(EXAMPLE)
    axes = [sw.parse_axis(doc, "leg_length=40:70:10mm"), sw.parse_axis(doc, "leg_angle=30,45,60,75deg")]
    peak = sw.parse_axis(doc, "frequency=110:700:10Hz")  # the crawler's window (crawler_studies.PEAK_FREQS)
    kind_module(doc)
    t0 = time.perf_counter()
    res = sw.run_sweep(doc, axes, peak=peak)
    wall = time.perf_counter() - t0
    n_sys = 16 * len(peak.values)
    from softbot.analyses import gait
    from softbot.studies.kinds.walk_answers import load

    p = gait.prepare(load(doc))
    cycles = gait.settle_cycles(p, peak.values) + p.robot.settings.measure_cycles
    steps = n_sys * cycles * gait.default_steps(p, peak.values)
    fastest = np.unravel_index(int(np.nanargmax(res.outputs["speed_mm_s"])), res.outputs["speed_mm_s"].shape)
    print(f"[walk] 16-design leg study, per-design peak over {len(peak.values)} frequencies ({n_sys} gaits, "
          f"{steps:.3g} steps, {cycles} cycles each, 100 measured; the peaks' half-step checks apart): {wall:.1f} s "
          f"including compile (target <= 60 s); fastest "
          f"{axes[0].values[fastest[0]]:g} mm / {axes[1].values[fastest[1]]:g} deg")
    _ = with_values, math
    return {"name": f"leg study, 16 designs x {len(peak.values)} frequencies (wall, incl. compile)", "unit": "s",
            "softbot": wall, "baseline": 60.0, "ratio": wall / 60.0, "compile_s": float("nan")}


def run() -> dict[str, Any]:
    return {"benchmark": "walk", "cases": [_engine_case(), _leg_study_case()]}
