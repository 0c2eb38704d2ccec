"""The bristle robot's appendix and pad layout (softbot.studies.papers.bristle_layout), identified with L_BD from
two stated conditions: rollers at D, D' give the FEM's 22.79 Hz (sec. 2.4.2), and the robot standing on
its pads moves as the paper's scheme says (D horizontal, the appendices rotating about D, sec. 2.4.1),
so its on-pads fundamental is the supported one."""

from __future__ import annotations

import numpy as np
import pytest

from softbot.studies.papers import bristle_layout as bl


@pytest.fixture(scope="module")
def layout():
    return bl.identify()


def test_the_file_layout_stands_on_its_pads_at_the_supported_fundamental(layout) -> None:
    f_rollers, f_pads = bl.fundamentals(bl.base_doc())
    # the test: within 5 %; the identification closes it to the rounding of the file's values
    assert abs(f_pads - f_rollers) / f_rollers < 0.05
    assert abs(f_pads - f_rollers) / f_rollers < 2e-3
    assert f_rollers == pytest.approx(bl.TARGET_HZ, abs=0.01)  # L_BD written to 0.01 mm: 0.005 Hz
    # condition 2 puts the pads' centre under D (a rigid appendix turning about D lifts a pad at d by d dtheta)
    assert abs(layout.pad_offset) < 0.2e-3


def test_identification_residuals_and_sensitivity(layout) -> None:
    assert np.all(np.abs(layout.residuals) <= [1e-3, 1e-3 / bl.TARGET_HZ])
    assert layout.f_rollers == pytest.approx(bl.TARGET_HZ, abs=1e-3)
    assert layout.f_pads == pytest.approx(layout.f_rollers, rel=1e-4)
    L, phi, _ = bl._current(bl.base_doc())
    assert layout.L_BD == pytest.approx(L, abs=0.02e-3) and layout.phi_deg == pytest.approx(phi, abs=0.05)
    J = layout.jacobian  # d(residuals)/d(L_BD [mm], phi [deg])
    # a longer appendix carries its mass further from D: the supported frequency falls (about -0.5 Hz/mm)
    assert -1.0 < J[0, 0] < -0.2
    # steepening B-D brings the pads inboard (towards under D): the on-pads frequency rises against the supported
    assert J[1, 1] > 0
    assert np.linalg.matrix_rank(J) == 2 and layout.condition < 1e4
    # the 0.005 Hz of the stated 22.79 Hz moves L_BD by about 0.01 mm and phi by about 0.01 deg
    assert 1e-6 < layout.stderr[0] < 5e-5 and 1e-3 < layout.stderr[1] < 0.05


def test_pads_outboard_of_D_lower_the_on_pads_fundamental() -> None:
    # the depth of B re-identified so that rollers at D keep 22.79 Hz, the pads 15 mm outboard
    out = bl.layout_at_offset(-0.015)
    assert out["f_rollers_hz"] == pytest.approx(bl.TARGET_HZ, abs=0.01)
    assert out["f_pads_hz"] < 0.93 * out["f_rollers_hz"]  # about 20 Hz: the appendix rocks about the pads
    assert out["pad_offset_m"] == pytest.approx(-0.015)


def test_the_earlier_reading_of_eqs_10b_12b_puts_the_pads_outboard_and_lowers_the_fundamental() -> None:
    # docs/bristle_robot.md (item 5) states what that reading gave: pads 15-25 mm outboard of D, and
    # on them a fundamental of 16.97 Hz where rollers at D keep the identified 22.79 Hz
    r = bl.paper_equations_reading()
    assert r["f_rollers_hz"] == pytest.approx(bl.TARGET_HZ, abs=0.01)
    assert -0.025 < r["pad_offset_m"] < -0.015
    assert r["f_pads_hz"] == pytest.approx(16.97, abs=0.01)
