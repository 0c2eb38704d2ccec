"""The building-block paper's stated numbers beside softbot's.

Most of the paper's results are in figures or withheld; what it states in text is reproduced here.
Its measured points (565) are not published, so its 7.34 % calibration error cannot be recomputed.
"""

from __future__ import annotations

import time

import jax.numpy as jnp
import numpy as np

from softbot.analyses.bending import solve_chain
from softbot.analyses.block_envelope import block_flags
from softbot.components import dea_block as blk
from softbot.models.chain import make_chain
from softbot.models.designs import design
from softbot.results import Flag
from softbot.studies.engines.table import lookup_table
from softbot.studies.papers.block_checks import DomainCheck, table2_domain
from softbot.studies.papers.gripper_check import N_FINGERS, OBJECT_MASS, PAPER_IDS, verdict
from softbot.studies.papers.reproduce import Row


def run() -> list[Row]:
    t = lookup_table(np.array([0.0]), np.array([0.0]))
    th0 = np.degrees(t.theta[:, 0, 0])
    i_lo, i_hi = int(t.ids[np.nanargmin(th0)]), int(t.ids[np.nanargmax(th0)])
    ident = ("identification fact, not a reproduction: softbot's t0 and h_c were solved from this and the "
             "other range end (studies/papers/identify.py), so agreement is by construction")
    tflags = tuple(t.flags)  # the table run's own flags, on each row it gives
    rows = [
        Row("smallest initial angle of the 84 designs", 3.0, float(np.nanmin(th0)), "deg", "identified", None,
            f"paper: 'approximately from 3 to 30 deg'; softbot: ID {i_lo}. {ident}. Earlier defaults "
            "(t0 = 50 um, h_c = 8 mm) gave 3.48 deg", tflags),
        Row("largest initial angle of the 84 designs", 30.0, float(np.nanmax(th0)), "deg", "identified", None,
            f"softbot: ID {i_hi}. {ident}. Earlier defaults gave 52.51 deg", tflags),
        Row("designs with a slack film at 0 V, no load", None, float(np.sum(t.slack[:, 0, 0] | ~t.valid[:, 0, 0])),
            "of 84", "-", None, "prediction: the paper's table is meant for assembly, so its films are taut", tflags),
    ]
    dom = table2_domain()
    where = "; ".join(f"ID {i} under {g:g} g from {v / 1e3:g} kV" for (i, g), v in sorted(dom.first_slack.items()))
    rows.append(Row("Table 2 fitting domain (Table 1 IDs, 0-2.8 kV, 1-21 g): points with a slack film", None,
                    float(dom.n_slack), f"of {dom.n_points}", "-", None,
                    "prediction: where the film is slack the membrane model fails, yet the paper fitted E_NiTi, "
                    f"A_lambda1,2 there. Slack: {where or 'nowhere'}. Largest angle in the domain "
                    f"{dom.theta_max_deg:.1f} deg. Field above the unstretched breakdown at "
                    f"{dom.n_above_breakdown} points (a flag)", _domain_flags(dom)))
    gv = verdict(scan_angles=False, gap_tol=0.2e-3)
    rows.append(Row("gripper (2 fingers of 2 x ID 36, 8 g): grasp force / required force at 2.8 kV", 1.0,
                    gv.grasp_force / gv.required_force, "ratio", ">= 1 holds", bool(gv.holds),
                    f"paper: the experiment picks up and holds the object (ratio >= 1). softbot: "
                    f"{gv.grasp_force * 1e3:.1f} mN against F_req = {gv.required_force * 1e3:.1f} mN, margin "
                    f"{100 * gv.margin:+.1f} % with its unstated set-up (base tilt 45 deg, base gap "
                    f"{gv.base_gap * 1e3:.1f} mm, mu = 0.5); holds for mu >= {gv.friction_min:.3f} and base gap "
                    f"<= {gv.base_gap_range[1] * 1e3:.1f} mm (docs/building_blocks.md has the tilt range and the "
                    "sensitivity to the identified t0, h_c)",
                    block_flags([dict(zip(("D", "L", "lambda1"), design(i), strict=True)) for i in PAPER_IDS],
                                gv.result.voltage, OBJECT_MASS * blk.G / N_FINGERS, gv.result.theta)))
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


def _domain_flags(dom: DomainCheck) -> tuple[Flag, ...]:
    """The Table 2 domain's film flags as counts (value: points flagged, limit 0), named apart from the
    envelope's ``above_breakdown`` and ``slack``, whose values are a field and a tension."""
    out = []
    n_bd, n_sl = dom.n_above_breakdown, dom.n_slack
    if n_bd:
        out.append(Flag("domain_above_breakdown", float(n_bd), 0.0, f"the film field exceeds the unstretched film's "
                        f"breakdown strength at {n_bd} points of the domain"))
    if n_sl:
        out.append(Flag("domain_slack", float(n_sl), 0.0,
                        f"the film has no net tension at {n_sl} points of the domain"))
    return tuple(out)
