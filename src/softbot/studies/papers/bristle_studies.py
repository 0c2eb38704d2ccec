"""The resonant DEA bristle robot's studies as the report shows them (Calabrese et al. 2019): the
reproduction's numbers, each mode's share of the stroke, frequency versus payload (Fig. 18), speed
versus drive frequency (Fig. 16) and the walking engine on the pads. ``softbot.interfaces.report.
bristle`` draws them.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from softbot.analyses.frame_response import modal_contributions
from softbot.studies.engines.frame_outputs import payload_sweep, speed_sweep
from softbot.studies.engines.memo import Memo
from softbot.studies.engines.sweep import SweepResult
from softbot.studies.papers import bristle_inputs, bristle_walk
from softbot.studies.papers.reproduce.bristle_robot import computed, load_doc
from softbot.studies.papers.reproduce.bristle_robot import run as reproduction_rows

PAYLOADS = np.arange(0.0, 20.0001e-3, 0.1e-3)  # kg; the paper's step of 0.1 g
SPEED_PAYLOADS = (0.0, 9e-3)  # kg; the paper's two payloads


@dataclass(frozen=True)
class BristleReport:
    computed: Mapping[str, Any]  # softbot.studies.papers.reproduce.bristle_robot.computed()
    contributions: list[dict[str, Any]]  # each of the first 4 modes' static share of the stroke
    payload: SweepResult  # frequencies against payload
    speed: SweepResult  # speed against drive frequency, per payload and waveform
    walking: Mapping[str, Any]  # softbot.studies.papers.bristle_walk.computed()
    rows: list[Any]  # the reproduction's rows, paper beside softbot
    inputs: tuple[Mapping[str, Any], ...]  # softbot.studies.papers.bristle_inputs.sensitivity()


def report_numbers(memo: Memo | None = None) -> BristleReport:
    """The section's numbers; one ``memo`` (softbot.studies.engines.memo) runs each study once for all of them."""
    memo = memo or Memo()
    c = computed(memo=memo)
    doc = load_doc()
    return BristleReport(
        computed=c, contributions=modal_contributions(c["robot"], n=4), payload=payload_sweep(doc, PAYLOADS),
        speed=speed_sweep(doc, SPEED_PAYLOADS), walking=bristle_walk.computed(memo), rows=reproduction_rows(memo),
        inputs=bristle_inputs.sensitivity(memo),
    )
