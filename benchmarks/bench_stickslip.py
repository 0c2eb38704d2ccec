"""Stick–slip engine: batched JAX (vmap over drive frequencies) vs SciPy solve_ivp event-driven reference.

Both integrate the same cases (tests/stickslip_examples.py: test fixtures, kept with the tests, not
shipped in the package): a block on a shaken base with
ratchet friction (1 contact) and a body with two feet (2 contacts). Rates are simulated foot-cycles
per second (cases x cycles x contacts / wall time); compile time is reported apart. The reference
runs on a subset of the cases (it is slow) and its per-foot-cycle rate is what is compared. The
largest difference of the cycle-end positions between the two is printed so that speed is never
bought with accuracy.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

import softbot  # noqa: F401

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))  # the cases are test fixtures
import stickslip_examples as ex
from softbot.analyses import stickslip as ss
from stickslip_reference import reference_simulate

N_CASES = 64
N_REF = 6
CYCLES = 20
STEPS = 1000


def _ratchet_case(freqs: np.ndarray) -> tuple[Any, Any]:
    mass, amp = 0.01, 1e-3
    fr = ex.friction(0.4, 1.2, 0.3, 1.0)

    def one(f: Any) -> Any:
        system = ex.base_ratchet(mass, amp, 2 * jnp.pi * f, fr)
        _, saves = ss.simulate(system, ss.init_fn(system, jnp.zeros(1)), 1.0 / (f * STEPS), CYCLES, STEPS)
        return saves.x[:, 0]

    def ref(f: float) -> np.ndarray:
        force, normal = ex.base_ratchet_numpy(mass, amp, 2 * np.pi * f)
        r = reference_simulate(np.array([mass]), force, normal, (0.4, 1.2, 0.3, 1.0), (0,), np.zeros(1),
                               np.zeros(1), np.arange(CYCLES + 1) / f)
        return r.x[1:, 0]

    return one, ref


def _two_feet_case(freqs: np.ndarray) -> tuple[Any, Any]:
    masses, stroke, k, c, normal = (5e-3, 5e-4), 20e-6, 2000.0, 0.05, 0.025
    mu = (0.6249, 2.05, 0.6249, 2.05)
    fr = ex.friction(*mu, n=2)

    def one(f: Any) -> Any:
        system = ex.two_feet(masses, stroke, 2 * jnp.pi * f, k, c, normal, fr)
        _, saves = ss.simulate(system, ss.init_fn(system, jnp.zeros(3)), 1.0 / (f * STEPS), CYCLES, STEPS)
        return saves.x[:, 0]

    def ref(f: float) -> np.ndarray:
        force, normal_f = ex.two_feet_numpy(stroke, 2 * np.pi * f, k, c, normal)
        r = reference_simulate(np.array([masses[0], masses[1], masses[1]]), force, normal_f, mu, (1, 2),
                               np.zeros(3), np.zeros(3), np.arange(CYCLES + 1) / f)
        return r.x[1:, 0]

    return one, ref


def _bench(name: str, builder: Any, freqs: np.ndarray, contacts: int) -> dict[str, Any]:
    one, ref = builder(freqs)
    batched = jax.jit(jax.vmap(one))
    f_j = jnp.asarray(freqs)
    t0 = time.perf_counter()
    batched(f_j).block_until_ready()
    compile_s = time.perf_counter() - t0
    reps = 3
    t0 = time.perf_counter()
    for _ in range(reps):
        out = batched(f_j).block_until_ready()
    wall = (time.perf_counter() - t0) / reps
    soft_rate = len(freqs) * CYCLES * contacts / wall
    steps_rate = len(freqs) * CYCLES * STEPS / wall

    pick = np.linspace(0, len(freqs) - 1, N_REF).astype(int)
    t0 = time.perf_counter()
    refs = [ref(float(freqs[i])) for i in pick]
    ref_wall = time.perf_counter() - t0
    ref_rate = N_REF * CYCLES * contacts / ref_wall
    out = np.asarray(out)
    scale = max(float(np.max(np.abs(np.stack(refs)))), 1e-300)
    diff = max(float(np.max(np.abs(out[i] - r))) for i, r in zip(pick, refs, strict=True)) / scale
    print(f"[stickslip] {name}: {len(freqs)} cases x {CYCLES} cycles x {STEPS} steps in {wall:.3f} s "
          f"= {steps_rate:.3g} steps/s; reference {N_REF} cases in {ref_wall:.2f} s; "
          f"max |x - x_ref| / max|x_ref| = {diff:.2e}")
    return {
        "name": name,
        "unit": "foot-cycles/s",
        "softbot": soft_rate,
        "baseline": ref_rate,
        "ratio": soft_rate / ref_rate,
        "compile_s": compile_s,
        "softbot_steps_per_s": steps_rate,
        "max_rel_difference": diff,
    }


def run() -> dict[str, Any]:
    freqs_base = np.linspace(40.0, 80.0, N_CASES)
    freqs_feet = np.linspace(150.0, 400.0, N_CASES)
    return {
        "benchmark": "stickslip",
        "cases": [
            _bench("ratchet block, vmap over 64 frequencies", _ratchet_case, freqs_base, 1),
            _bench("body + two feet, vmap over 64 frequencies", _two_feet_case, freqs_feet, 2),
        ],
    }
