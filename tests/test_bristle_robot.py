"""The bristle robot of Calabrese et al. (2019): reproduction of the stated numbers, with tolerances
and reasons (softbot.studies.reproduce.bristle_robot), and the physics the paper argues with."""

from __future__ import annotations

import numpy as np
import pytest

import softbot  # noqa: F401
from softbot.studies.reproduce.bristle_robot import computed, load_doc, run


@pytest.fixture(scope="module")
def c():
    return computed()


def test_castigliano_ratio_from_the_arch_shape(c) -> None:
    # computed from Eq. 1 by the Appendix's procedure, not typed in: 0.5 % (DE rigid), and the printed
    # 1.772 is the same procedure over the whole half arch, to 4 digits
    assert c["ratio"] == pytest.approx(1.772, rel=5e-3)
    assert c["ratio_whole_half"] == pytest.approx(1.772, abs=5e-4)


def test_rayleigh_reproduces_24_29_hz(c) -> None:
    # issue tolerance 2 %: it covers the unstated lengths of AB and BD ([I2], [I3])
    assert c["rayleigh"].frequency_hz == pytest.approx(24.29, rel=0.02)


@pytest.mark.xfail(
    strict=True,
    reason="softbot's frame FEM gives 28.9 Hz: its static stiffness equals the "
    "paper's own Castigliano YI/Gamma; no stated value explains the paper's 22.79 Hz (docs)",
)
def test_fem_within_5_percent_of_22_79_hz(c) -> None:
    assert c["modes"].frequencies_hz[0] == pytest.approx(22.79, rel=0.05)


@pytest.mark.xfail(
    strict=True,
    reason="with Eqs. 18-20 as stated the DEA dashpot overdamps the resonance: "
    "the speed rises to the 30 Hz end of the range (docs/bristle_robot.md)",
)
def test_speed_peak_within_2_hz_of_23_hz(c) -> None:
    assert not c["loc"].peak_at_edge
    assert abs(c["loc"].peak_freq_hz - 23.0) <= 2.0


@pytest.mark.xfail(
    strict=True,
    reason="1.70 cm/s at the 30 Hz edge against the measured 4.7 cm/s: the "
    "dashpot of Eqs. 18-20 as stated overdamps the resonance (docs/bristle_robot.md)",
)
def test_peak_speed_within_a_factor_2_of_measured_4_7_cm_s(c) -> None:
    # tolerance a factor 2 (chosen before computing): v = δx f from a linear response ignores slip losses
    # and the friction law, so it can claim the order of magnitude and no more
    v = c["loc"].peak_speed_m_s
    assert 0.047 / 2 <= v <= 0.047 * 2


def test_peak_speed_is_reported_beside_the_measurement() -> None:
    rows = {r.quantity: r for r in run()}
    r = rows["peak speed, m = 0 (measured)"]
    assert r.paper == 4.7 and r.unit == "cm/s" and r.tolerance == "factor 2"
    assert r.difference == pytest.approx(r.softbot - 4.7)
    assert r.within is (0.5 <= r.softbot / 4.7 <= 2.0)


def test_square_wave_speed_modal_equals_direct(c) -> None:
    from softbot.models import frame_robot

    robot = c["robot"]
    freq = np.array([6.0, 12.0, 23.0, 30.0])
    a = frame_robot.response(robot, freq, waveform="square", method="modal")
    b = frame_robot.response(robot, freq, waveform="square", method="direct")
    np.testing.assert_allclose(a.speed_m_s, b.speed_m_s, rtol=1e-6)


def test_first_mode_symmetric_second_antisymmetric_and_unexcited(c) -> None:
    from softbot.models.frame_robot import modal_contributions

    ms = c["modes"]
    assert ms.symmetry[:2] == ("symmetric", "antisymmetric")
    contrib = modal_contributions(c["robot"], n=4)
    # the DEA's symmetric force pair cannot drive an antisymmetric mode, nor would one change D-D'
    assert abs(contrib[1]["static_share"]) < 1e-9
    assert contrib[0]["static_share"] > 0.95


def test_rayleigh_bounds_the_fem_fundamental(c) -> None:
    from softbot.analyses.modes import rayleigh_quotient_hz, static_deflection_rayleigh_hz

    robot = c["robot"]
    f1 = c["modes"].frequencies_hz[0]
    # Rayleigh's estimate on the same (frame) model: an upper bound, and a close one for a good trial
    f_static = static_deflection_rayleigh_hz(robot.model, robot.drive_pattern())
    assert f1 <= f_static <= 1.02 * f1
    # any admissible trial vector: the fundamental mode itself plus the second, mixed
    u = c["modes"].shapes[0] + 0.3 * c["modes"].shapes[2]
    assert rayleigh_quotient_hz(robot.model, u) >= f1
    # the six-sub-system quotient with a proper transverse component (rigid DE/AB/BD, stiffer) bounds
    # the frame's fundamental too; Eq. 6 as printed does not (its 'strain energy' is below Castigliano's)
    assert c["rayleigh_normal"].frequency_hz > f1
    assert c["rayleigh"].frequency_hz < f1
    assert c["rayleigh"].strain["EF"] < 0.5 * c["arch_stiffness"]  # below ½ (YI/Γ) δx² per δx²


def test_frame_static_stiffness_equals_castigliano(c) -> None:
    from softbot.analyses.harmonic import static

    robot = c["robot"]
    m = robot.model
    u = static(m, robot.drive_pattern()).u
    k_per_end = 1.0 / abs(m.value(u, "D", "x"))
    # arch YI/Γ (Appendix, DE rigid; softbot's DE is a stiff elastic plate) + the DEA's 2k
    assert k_per_end == pytest.approx(c["arch_stiffness"] + 59.70, rel=0.01)


def test_payload_lowers_both_estimates() -> None:
    light, heavy = computed("0 g"), computed("9 g")
    assert heavy["modes"].frequencies_hz[0] < light["modes"].frequencies_hz[0]
    assert heavy["rayleigh"].frequency_hz < light["rayleigh"].frequency_hz
    # the crown mass adds (m/2)·(δF/δx)² per half in the Rayleigh quotient: exact check of Eq. 16
    kl, kh = light["rayleigh"].kinetic, heavy["rayleigh"].kinetic
    assert kh["mass"] - kl["mass"] == pytest.approx(0.009 / 4 * light["ratio"] ** 2, rel=1e-9)


def test_reproduction_rows_are_complete() -> None:
    rows = {r.quantity: r for r in run()}
    assert rows["f_n Rayleigh, m = 0"].within is True
    assert rows["f_n FEM, m = 0"].within is False  # reported, not hidden
    for r in rows.values():
        assert r.softbot is not None and np.isfinite(r.softbot)
        assert r.paper is not None or r.within is None  # softbot-only rows are never judged


def test_example_file_values_are_the_papers() -> None:
    doc = load_doc()
    assert doc["parameters"]["k_DEA"] == "29.85 N/m" and doc["rayleigh"]["k2"] == "59.70 N/m"
    assert (
        doc["sections"]["central"]["width"] == "20 mm" and doc["sections"]["central"]["thickness"] == "1.5 mm"
    )
    from softbot.materials import get_material

    ps = get_material("polystyrene")
    assert ps.q("E", "pressure") == 1.172e9 and ps.q("nu", "dimensionless") == 0.32
    assert ps.q("density", "density") == 1050.0 and ps.q("loss_factor", "dimensionless") == 0.04


def test_friction_pads_are_data_with_their_anisotropy_stated_as_far_as_the_paper_goes() -> None:
    from softbot.frictiondata import get_friction

    steel = get_friction("steel_bristle_pad_on_baking_paper")
    extra = dict(steel.extra)
    assert extra["locomotion"] is True and "large" in extra["anisotropy"]
    assert steel.anisotropy("static") is None  # the coefficients are only in Fig. 8: not invented
    for angle in (15, 25, 35, 45, 55, 65):
        pad = get_friction(f"resin_bristle_pad_{angle}deg_on_baking_paper")
        assert dict(pad.extra)["locomotion"] is False


def test_pretension_softens_the_arch(c) -> None:
    # the DEA thrust that holds the flat strip in Eq. 1's shape: T0 = EI (π/l)²
    T0, f_pre = c["prestressed"]
    assert T0 == pytest.approx(1.172e9 * 0.02 * 1.5e-3**3 / 12 * (np.pi / 0.11) ** 2, rel=1e-12)
    assert 0 < f_pre < 0.5 * c["modes"].frequencies_hz[0]
