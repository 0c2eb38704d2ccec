"""What the crawler's headline numbers depend on (softbot.studies.papers.crawler_inputs): every inferred input the
issue names has its variants, and the short runs move the way the physics says."""

from __future__ import annotations

import numpy as np
import pytest

import softbot  # noqa: F401
from softbot.interfaces.plots_walk import plot_crawler_sensitivity
from softbot.studies.papers import crawler_inputs as cri


def test_every_inferred_input_has_variants_and_the_file_comes_first():
    vs = cri.variants()
    assert vs[0].input == "file"
    assert {"resin loss factor", "mu_k / mu_s", "restitution", "contact", "body thickness",
            "drive waveform"} <= {v.input for v in vs}
    thick = [v.doc["parameters"]["body_thickness"] for v in vs if v.input == "body thickness"]
    assert "2 mm" in thick and vs[0].doc["parameters"]["body_thickness"] not in thick


@pytest.fixture(scope="module")
def rows():
    # short runs (20 cycles, 6 measured; a 3-point window): the mechanisms, not the docs' numbers
    return cri.sensitivity(freqs=np.array([200.0, 240.0, 280.0]), volts=np.array([0.0, 60.0]), cycles=20,
                           measure=6, inputs=("file", "resin loss factor", "body thickness"))


def test_damping_lowers_the_resonant_speed_and_a_thicker_body_raises_the_peak(rows):
    by = {(r["input"], r["value"]): r for r in rows}
    file = by[("file", rows[0]["value"])]
    assert by[("resin loss factor", "0.02")]["speed_240_mm_s"] > file["speed_240_mm_s"]
    assert by[("resin loss factor", "0.08")]["speed_240_mm_s"] < file["speed_240_mm_s"]
    # near 240 Hz the peak follows the free symmetric mode, which moves with the body's bending stiffness (over
    # the whole 110-700 Hz window the thin body peaks at another mode: docs/piezo_crawler.md)
    assert by[("body thickness", "1.2 mm")]["peak_freq_hz"] < file["peak_freq_hz"] < by[("body thickness",
                                                                                         "2 mm")]["peak_freq_hz"]
    assert by[("body thickness", "2 mm")]["peak_at_edge"]  # its peak (~340 Hz) lies beyond this short window


def test_no_motion_without_drive_and_the_rows_plot(rows, tmp_path):
    for r in rows:
        assert r["threshold_v"] in (None, 60.0)  # 0 V never moves: the threshold is not the grid's first point
    png = tmp_path / "s.png"
    plot_crawler_sensitivity(str(png), rows, (178.68, 240.0, 40.0))
    assert png.stat().st_size > 10_000
    assert cri.table_markdown(rows).count("\n") == len(rows) + 1
