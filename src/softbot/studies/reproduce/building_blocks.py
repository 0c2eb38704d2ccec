"""The building-block paper's stated numbers beside softbot's.

Most of the paper's results are in figures or withheld; what it states in text is reproduced here.
Its measured points (565) are not published, so its 7.34 % calibration error cannot be recomputed.
"""

from __future__ import annotations

import time

import jax.numpy as jnp
import numpy as np

from softbot.analyses.bending import solve_chain
from softbot.components import dea_block as blk
from softbot.models.chain import make_chain
from softbot.models.designs import design
from softbot.studies.reproduce import Row
from softbot.studies.table import lookup_table


def run() -> list[Row]:
    t = lookup_table(np.array([0.0]), np.array([0.0]))
    th0 = np.degrees(t.theta[:, 0, 0])
    rows = [
        Row("smallest initial angle of the 84 designs", 3.0, float(np.nanmin(th0)), "deg", "approx.", None,
            "paper: 'approximately from 3 to 30 deg'; softbot: ID 64 (stiffest rods, least stretch)"),
        Row("largest initial angle of the 84 designs", 30.0, float(np.nanmax(th0)), "deg", "approx.", None,
            "softbot is larger: with the film's centroid 8 mm from the rods the thin-rod designs bend until "
            "the film nearly goes slack (see docs/building_blocks.md)"),
    ]
    chain = make_chain([blk.make_block(dict(zip(("D", "L", "lambda1"), design(i), strict=True)))
                        for i in (63, 43, 39, 22)])
    solve_chain(chain, jnp.asarray(2800.0), jnp.asarray(0.03))  # compile
    t0 = time.perf_counter()
    n = 20
    for _ in range(n):
        r = solve_chain(chain, jnp.asarray(2800.0), jnp.asarray(0.03))
        r.x.block_until_ready()
    dt = (time.perf_counter() - t0) / n
    rows.append(Row("time to solve a 4-block robot", 0.4, dt, "s", "faster", dt < 0.4,
                    "paper: MATLAB, about 0.4 s; softbot: one jitted Newton solve on this machine"))
    L10 = design(1)[1]
    cap = blk.PAPER_DEFAULTS["L_rigid"] / (L10 + 2 * blk.PAPER_DEFAULTS["L_rigid"])
    rows.append(Row("linking cap share of a 10 mm block", 17.0, 100 * cap, "%", "±1 %", abs(100 * cap - 17) < 1,
                    "'a linking-cap is round 17 % of the block length': 2.5 / (10 + 2 x 2.5)"))
    rows.append(Row("mean absolute calibration error", 7.34, None, "%", "-", None,
                    "needs the paper's 565 measured points, which are not published"))
    return rows
