"""Checks of the building-block paper's other stated facts against softbot's defaults, part by part.

* **Taut film at rest.** The look-up table is the paper's guide to assembly at 0 V and no load; a film
  that had gone slack there (net tension σ1 ≤ 0) would wrinkle and the membrane model would not hold.
* **Table 2's fitting domain.** E_NiTi, A_lambda1 and A_lambda2 were tuned on the 9 D-optimal blocks
  (Table 1) at 0–2.8 kV under 1, 3, 6, 11 and 21 g (565 points, 7.34 % mean error). Where softbot's
  model, with its defaults, leaves the regime in which the energy model is valid inside that domain
  (unstable, slack film), it cannot be the model those parameters were fitted with. Fields above the
  (unstretched) breakdown strength are counted too; they are a flag, not a failure.

Both are predictions with the identified t0, h_c: nothing here was fitted to them.

``report_numbers`` gathers what the report's building-block section shows (the table, the paper's
configurations, the grasp verdict); ``softbot.interfaces.report.blocks`` draws it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from softbot.analyses.bending import sweep_chain
from softbot.components import dea_block as blk
from softbot.models.chain import make_chain
from softbot.models.designs import PAPER_CONFIGURATIONS, PAPER_LOADS_G, TABLE1_IDS
from softbot.models.gripper import Gripper
from softbot.robotfile.chain import design_blocks
from softbot.studies.engines.table import Table, lookup_table
from softbot.studies.papers.gripper_check import GripperVerdict, paper_gripper, verdict

TABLE2_VOLTAGES = np.arange(0.0, 2.8e3 + 1.0, 100.0)
TABLE2_LOADS = np.array(PAPER_LOADS_G) * 1e-3 * blk.G


@dataclass(frozen=True)
class DomainCheck:
    n_points: int
    n_valid: int  # converged and stable
    n_slack: int
    n_above_breakdown: int
    first_slack: dict[tuple[int, float], float]  # (ID, load g) -> first voltage (V) with a slack film
    first_breakdown: dict[int, float]  # ID -> first voltage (V) above breakdown at 1 g
    theta_max_deg: float
    stroke_deg: dict[int, float]  # ID -> θ(0 V) − θ(2.8 kV) at 1 g
    table: Table


def table2_domain(overrides: dict[str, float] | None = None) -> DomainCheck:
    t = lookup_table(TABLE2_VOLTAGES, TABLE2_LOADS, overrides)
    idx = np.array(TABLE1_IDS) - 1
    valid, slack, bd = t.valid[idx], t.slack[idx], t.above_breakdown[idx]
    first_slack = {}
    for a, i in enumerate(TABLE1_IDS):
        for j, g in enumerate(PAPER_LOADS_G):
            if slack[a, :, j].any():
                first_slack[(i, g)] = float(TABLE2_VOLTAGES[np.argmax(slack[a, :, j])])
    first_bd = {i: float(TABLE2_VOLTAGES[np.argmax(bd[a, :, 0])]) for a, i in enumerate(TABLE1_IDS)
                if bd[a, :, 0].any()}
    th = np.degrees(t.theta[idx])
    return DomainCheck(
        n_points=int(valid.size), n_valid=int(valid.sum()), n_slack=int(slack.sum()),
        n_above_breakdown=int(bd.sum()), first_slack=first_slack, first_breakdown=first_bd,
        theta_max_deg=float(np.nanmax(th)),
        stroke_deg={i: float(th[a, 0, 0] - th[a, -1, 0]) for a, i in enumerate(TABLE1_IDS)},
        table=t,
    )


REPORT_VOLTAGES = np.arange(0.0, 2.85e3, 100.0)


@dataclass(frozen=True)
class BlocksReport:
    table: Table  # every design at REPORT_VOLTAGES x (no load, the paper's loads)
    table_seconds: float  # the first call includes compilation
    configurations: list[tuple[tuple[int, ...], Any, list[Any]]]  # (IDs, chain, its sweep at each paper load)
    grasp: GripperVerdict
    gripper: Gripper


def report_numbers() -> BlocksReport:
    """The building-block section's numbers: the table, each paper configuration along the voltage
    ramp at each paper load, and the two-finger grasp of an 8 g object (studies/papers/gripper_check.py)."""
    t0 = time.perf_counter()
    table = lookup_table(REPORT_VOLTAGES, np.concatenate([[0.0], TABLE2_LOADS]))
    t_table = time.perf_counter() - t0
    confs = []
    for ids in PAPER_CONFIGURATIONS:
        chain = make_chain([blk.make_block(v) for v in design_blocks(list(ids))])
        confs.append((tuple(ids), chain, [sweep_chain(chain, REPORT_VOLTAGES, float(w)) for w in TABLE2_LOADS]))
    gv = verdict(angle_step_deg=10.0, angle_tol_deg=1.0, gap_tol=0.2e-3)
    return BlocksReport(table=table, table_seconds=t_table, configurations=confs, grasp=gv, gripper=paper_gripper())
