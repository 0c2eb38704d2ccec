"""The building-block defaults t0 and h_c are identified from the paper's stated table range."""

import numpy as np
import pytest

from softbot.components import dea_block as blk
from softbot.studies.papers.identify import STATED_RANGE_DEG, identify


def test_defaults_are_what_the_stated_range_identifies():
    r = identify(STATED_RANGE_DEG)
    assert r.converged and r.end_ids == (64, 21)
    assert r.range_deg == pytest.approx(STATED_RANGE_DEG, abs=1e-8)
    # the shipped defaults are these values rounded to 4 significant figures
    assert blk.PAPER_DEFAULTS["t0"] == pytest.approx(r.values["t0"], rel=1e-3)
    assert blk.PAPER_DEFAULTS["h_c"] == pytest.approx(r.values["h_c"], rel=1e-3)


def test_range_ends_pull_the_parameters_the_physics_says():
    """The lower end (stiff design, nearly linear) sets the film force: t0 rises with it. The upper end
    (compliant design, limited by the film losing tension as it shortens by h_c theta) sets h_c: a
    larger top angle needs a smaller lever."""
    base = identify((3.0, 30.0))
    higher_lo = identify((3.5, 30.0), start=base.values)
    higher_hi = identify((3.0, 33.0), start=base.values)
    assert higher_lo.values["t0"] > 1.1 * base.values["t0"]
    assert abs(higher_lo.values["h_c"] / base.values["h_c"] - 1) < 0.02
    assert higher_hi.values["h_c"] < 0.95 * base.values["h_c"]


def test_film_arc_width_geometry():
    # full wrap when the centroid is on the cap axis; a half circle has its centroid 2r/pi off the axis
    r = 12.5e-3
    assert float(blk.film_arc_width(8e-3, 8e-3, 2 * r)) == pytest.approx(2 * np.pi * r, rel=1e-12)
    assert float(blk.film_arc_width(8e-3 + 2 * r / np.pi, 8e-3, 2 * r)) == pytest.approx(np.pi * r, rel=1e-10)
    a = float(blk.film_arc_width(blk.PAPER_DEFAULTS["h_c"], 8e-3, 2 * r)) / (2 * r)
    assert r * np.sin(a) / a + 8e-3 == pytest.approx(blk.PAPER_DEFAULTS["h_c"], rel=1e-10)
