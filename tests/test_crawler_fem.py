"""The crawler's frame through the general frame FEM: statics cross-check and resonances."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import softbot  # noqa: F401

pytest.importorskip("softbot.models.frame")

from softbot.components import piezo_patch as pp  # noqa: E402
from softbot.models import crawler as cr  # noqa: E402
from softbot.models import crawler_frame as cf  # noqa: E402
from softbot.models import crawler_statics as cs  # noqa: E402
from softbot.robots import load_robot_file, with_values  # noqa: E402

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "piezo_crawler.toml"


@pytest.fixture(scope="module")
def doc():
    return load_robot_file(EXAMPLE)


@pytest.mark.parametrize("L1,angle", [(40, 30), (70, 75)])
def test_fem_statics_match_closed_form_foot_stroke(doc, L1, angle):
    c = cr.load(with_values(doc, {"leg_length": f"{L1} mm", "leg_angle": f"{angle} deg"}))
    M, l0, EI_c = (float(v) for v in pp.equivalent_moment(c.spec.patch, c.beam, 120.0, 2 * math.pi * 240))
    closed = cs.foot_stroke(M, l0, EI_c, c.spec.beam_length, c.spec.leg_length, c.spec.leg_angle)
    fem = cf.frame_statics(c, M)
    assert fem.half_stroke == pytest.approx(closed.half_stroke_linear, rel=1e-8)
    assert fem.lift == pytest.approx(closed.lift_linear, rel=1e-8)
    assert fem.end_slope == pytest.approx(closed.end_slope, rel=1e-8)


def test_lumped_working_mode_is_the_fem_one_and_fem_modes_are_ordered(doc):
    c = cr.load(doc)
    assert c.fem_modes_hz is not None and c.fem_held_modes_hz is not None
    assert c.resonance_hz == pytest.approx(c.fem_modes_hz[1], rel=1e-9)
    assert np.all(np.diff(c.fem_modes_hz) > 0)
    # holding the feet stiffens the frame: its first symmetric mode is above the sliding one
    assert c.fem_held_modes_hz[0] > c.fem_modes_hz[0]
    assert "frame FEM" in c.mass_model


def test_resonance_falls_as_legs_lengthen(doc):
    f = [cr.load(with_values(doc, {"leg_length": f"{L} mm"})).resonance_hz for L in (40, 55, 70)]
    assert f[0] > f[1] > f[2]


def test_speed_peaks_near_the_fem_working_mode(doc):
    """The paper's robot is fastest at resonance: softbot's speed-frequency curve peaks near the FEM's
    working mode (a little below it: sliding feet soften the frame's support) and falls away from it."""
    c = cr.load(doc)
    freqs = c.resonance_hz * np.linspace(0.3, 2.0, 18)
    speeds = np.array([r.speed_mm_s for r in cr.walk_many(c, freqs, 120.0)])
    peak = freqs[int(np.argmax(speeds))] / c.resonance_hz
    assert 0.6 <= peak <= 1.2
    assert speeds[-1] < 0.3 * speeds.max() and speeds[0] < 0.3 * speeds.max()
