"""A sweep on a local Dask cluster (1 and 2 worker processes) against the in-process path: points/s on
the same sweep (the clamped beam of tests/, a ~50 ms modal analysis a point, chunks of 4), and the
overhead per chunk (chunks whose points do no work). The look-up table likewise: designs/s of the 84
designs in chunks of 12 (7 tasks) on the same cluster, its overhead per chunk the 1-worker run's time
over the in-process one's, per chunk (shipping the arguments, pickling each chunk's records back).
Each cluster is started and warmed (its workers have imported softbot and run the model once, the
table's chunk shape compiled on every worker) before it is timed: startup is reported apart."""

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
TABLE_VOLTS = [v * 25.0 for v in range(121)]  # 0..3 kV in 25 V steps: 121 voltages x 4 loads x 84 designs
TABLE_LOADS_G = [0.0, 1.0, 3.0, 6.0]
TABLE_CHUNK = 12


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
    import numpy as np

    from softbot.components.dea_block import G
    from softbot.interfaces.dask_sweep import cluster
    from softbot.robotfile.document import load_robot_file
    from softbot.studies.engines import sweep as sw
    from softbot.studies.engines.table import chunked_table

    cloudpickle.register_pickle_by_value(sys.modules[__name__])  # the workers cannot import this file
    doc = load_robot_file(ROBOT)
    axes = [sw.parse_axis(doc, AXIS)]
    n = len(axes[0].values)
    empty_axes = [sw.Axis("i", "parameters.mass_x", axes[0].values[:1].repeat(EMPTY_POINTS), "mm",
                          axes[0].texts[:1] * EMPTY_POINTS)]
    sw.run_sweep(doc, axes[:1], chunk=CHUNK)  # warm: imports and first-call costs
    t_in = min(_timed(lambda: sw.run_sweep(doc, axes, chunk=CHUNK)) for _ in range(2))
    e_in = _timed(lambda: sw.run_sweep(doc, empty_axes, chunk=1, outputs=Empty()))
    volts, loads = np.array(TABLE_VOLTS), np.array(TABLE_LOADS_G) * 1e-3 * G

    def table(ex: Any = None) -> Any:
        return chunked_table(volts, loads, chunk=TABLE_CHUNK, executor=ex)

    ref = table()  # warm: the chunk shape compiled
    n_designs = len(ref.ids)
    n_chunks = -(-n_designs // TABLE_CHUNK)
    cases = []
    for workers in (1, 2):
        t0 = time.perf_counter()
        with cluster(workers, None) as ex:
            sw.run_sweep(doc, axes, chunk=CHUNK, executor=ex)  # warm every worker
            startup = time.perf_counter() - t0
            t = min(_timed(lambda ex=ex: sw.run_sweep(doc, axes, chunk=CHUNK, executor=ex)) for _ in range(2))
            e = _timed(lambda ex=ex: sw.run_sweep(doc, empty_axes, chunk=1, outputs=Empty(), executor=ex))
            t1 = time.perf_counter()
            for _ in range(2):  # every worker compiles the table's chunk shape (7 tasks over them)
                got = table(ex)
            warm_table = time.perf_counter() - t1
            same = all(np.array_equal(getattr(got, k), getattr(ref, k), equal_nan=True) for k in ("theta", "valid"))
            assert same, "the cluster's table is not the in-process one"
            # in process and on the cluster timed side by side (this machine's other load drifts)
            t_tab_in = min(_timed(table) for _ in range(3))
            t_tab = min(_timed(lambda ex=ex: table(ex)) for _ in range(3))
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
        # one worker does the in-process work one chunk after the other: what it takes longer is per chunk
        tab_overhead = (t_tab - t_tab_in) / n_chunks if workers == 1 else None
        per = f"; {1e3 * tab_overhead:.1f} ms per chunk over in process" if tab_overhead is not None else ""
        print(f"[dask] table, {workers} worker(s): {n_designs / t_tab:.3g} designs/s against "
              f"{n_designs / t_tab_in:.3g} in process (ratio {t_tab_in / t_tab:.2f}; {n_chunks} chunks of "
              f"{TABLE_CHUNK}){per}; the workers' compile and warm-up {warm_table:.1f} s")
        case = {"name": f"table designs, {workers} local worker{'s' if workers > 1 else ''} vs in process",
                "unit": "designs/s", "softbot": n_designs / t_tab, "baseline": n_designs / t_tab_in,
                "ratio": t_tab_in / t_tab, "compile_s": warm_table}
        cases.append(case if tab_overhead is None else {**case, "overhead_per_chunk_s": tab_overhead})
    return {"benchmark": "dask", "cases": cases}


if __name__ == "__main__":
    import json

    print(json.dumps(run()))
