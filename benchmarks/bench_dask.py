"""A sweep on a local Dask cluster (1 and 2 worker processes) against the in-process path: points/s on
the same sweep (the clamped beam of tests/, a ~50 ms modal analysis a point, chunks of 4), and the
overhead per chunk (chunks whose points do no work). Each cluster is started and warmed (its workers
have imported softbot and run the model once) before it is timed: startup is reported apart."""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

ROBOT = Path(__file__).resolve().parents[1] / "tests" / "clamped_mass_beam.toml"
AXIS = "mass_x=20:79:2.5mm"  # 24 points
CHUNK = 4
EMPTY_POINTS = 400  # chunks of one empty point each


@dataclass(frozen=True)
class Empty:
    """Outputs that cost nothing: what is left is the executor's own cost per chunk."""

    method: str = "nothing computed"

    def point(self, doc: dict[str, Any]) -> dict[str, Any]:
        return {"x": 1.0}


def _timed(fn: Any) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def run() -> dict[str, Any]:
    import cloudpickle

    from softbot.interfaces.dask_sweep import cluster
    from softbot.robotfile.document import load_robot_file
    from softbot.studies import sweep as sw

    cloudpickle.register_pickle_by_value(sys.modules[__name__])  # the workers cannot import this file
    doc = load_robot_file(ROBOT)
    axes = [sw.parse_axis(doc, AXIS)]
    n = len(axes[0].values)
    empty_axes = [sw.Axis("i", "parameters.mass_x", axes[0].values[:1].repeat(EMPTY_POINTS), "mm",
                          axes[0].texts[:1] * EMPTY_POINTS)]
    sw.run_sweep(doc, axes[:1], chunk=CHUNK)  # warm: imports and first-call costs
    t_in = min(_timed(lambda: sw.run_sweep(doc, axes, chunk=CHUNK)) for _ in range(2))
    e_in = _timed(lambda: sw.run_sweep(doc, empty_axes, chunk=1, outputs=Empty()))
    cases = []
    for workers in (1, 2):
        t0 = time.perf_counter()
        with cluster(workers, None) as ex:
            sw.run_sweep(doc, axes, chunk=CHUNK, executor=ex)  # warm every worker
            startup = time.perf_counter() - t0
            t = min(_timed(lambda ex=ex: sw.run_sweep(doc, axes, chunk=CHUNK, executor=ex)) for _ in range(2))
            e = _timed(lambda ex=ex: sw.run_sweep(doc, empty_axes, chunk=1, outputs=Empty(), executor=ex))
        cases.append({"name": f"sweep points, {workers} local worker{'s' if workers > 1 else ''} vs in process",
                      "unit": "points/s", "softbot": n / t, "baseline": n / t_in, "ratio": t_in / t,
                      "compile_s": startup})
        overhead = (e - e_in) / EMPTY_POINTS
        print(f"[dask] {workers} worker(s): {n / t:.3g} points/s against {n / t_in:.3g} in process "
              f"(ratio {t_in / t:.2f}); overhead per chunk {1e3 * overhead:.2f} ms "
              f"({EMPTY_POINTS / e:.0f} empty chunks/s against {EMPTY_POINTS / e_in:.0f} in process); "
              f"cluster start and warm-up {startup:.1f} s")
        cases.append({"name": f"empty chunks, {workers} local worker{'s' if workers > 1 else ''} vs in process",
                      "unit": "chunks/s", "softbot": EMPTY_POINTS / e, "baseline": EMPTY_POINTS / e_in,
                      "ratio": e_in / e, "compile_s": 0.0, "overhead_per_chunk_s": overhead})
    return {"benchmark": "dask", "cases": cases}


if __name__ == "__main__":
    import json

    print(json.dumps(run()))
