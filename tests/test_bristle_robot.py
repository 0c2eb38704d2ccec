"""The bristle robot of Calabrese et al. (2019): reproduction of the stated numbers, with tolerances
and reasons (softbot.studies.papers.reproduce.bristle_robot), and the physics the paper argues with."""

from __future__ import annotations

import numpy as np
import pytest

import softbot  # noqa: F401
from softbot.studies.papers.reproduce.bristle_robot import load_doc


@pytest.fixture(scope="module")
def c(bristle_computed):
    return bristle_computed()


def test_castigliano_ratio_from_the_arch_shape(c) -> None:
    # computed from Eq. 1 by the Appendix's procedure, not typed in: 0.5 % (DE rigid), and the printed
    # 1.772 is the same procedure over the whole half arch, to 4 digits
    assert c["ratio"] == pytest.approx(1.772, rel=5e-3)
    assert c["ratio_whole_half"] == pytest.approx(1.772, abs=5e-4)


@pytest.mark.xfail(
    strict=True,
    reason="with L_BD identified from the FEM's 22.79 Hz the six-sub-system quotient gives 32.4 Hz (normal "
    "component) and 20.6 Hz (Eq. 6 as printed) against the paper's 24.29 Hz; 24.29 Hz would need L_BD = "
    "35.6 mm (normal; FEM 15.8 Hz) or 8.1 mm (printed; FEM 28.3 Hz): the paper's two frequencies are not "
    "of one geometry (docs/bristle_robot.md)",
)
@pytest.mark.parametrize("reading", ["rayleigh_normal", "rayleigh_printed"])
def test_rayleigh_reproduces_24_29_hz(c, reading) -> None:
    # issue tolerance 2 %
    assert c[reading].frequency_hz == pytest.approx(24.29, rel=0.02)


def test_fem_f1_is_the_identification_fact(c) -> None:
    # not a reproduction: L_BD is fitted to 22.79 Hz (softbot fit), and the file carries the fitted value
    ident = c["identification"]
    assert ident.identifiable["rank"] == 1 and ident.converged
    L = c["robot"].q("L_BD", "length", "L_BD")
    assert L == pytest.approx(ident.fitted["L_BD"], abs=2 * ident.stderr["L_BD"])
    assert c["modes"].frequencies_hz[0] == pytest.approx(22.79, rel=1e-3)
    assert c["modes"].symmetry[0] == "symmetric"


def test_stiffness_and_modal_mass_beside_the_papers_implied_values(c) -> None:
    from softbot.studies.papers.reproduce.bristle_robot import PAPER_K_D, paper_modal_mass_per_half

    # the paper's 0.25 N for a 1 mm change of D-D' is 500 N/m at D; with 22.79 Hz that is 24.4 g per half
    assert PAPER_K_D == 500.0
    assert paper_modal_mass_per_half() == pytest.approx(0.02438, rel=1e-3)
    # softbot's stiffness does not depend on the open lengths: Castigliano + 2k (stated values only)
    assert c["stiffness_D"] == pytest.approx(c["arch_stiffness"] + 59.70, rel=0.01)
    # its modal mass is k / ω1² by definition, the number the identification carries
    f1 = c["modes"].frequencies_hz[0]
    assert c["modal_mass_half"] == pytest.approx(c["stiffness_D"] / (2 * np.pi * f1) ** 2, rel=1e-9)
    # both 15 % below the paper's implied values (reported, not hidden)
    assert 0.80 < c["stiffness_D"] / PAPER_K_D < 0.90
    assert 0.80 < c["modal_mass_half"] / paper_modal_mass_per_half() < 0.90


def test_speed_peak_within_2_hz_of_23_hz(c) -> None:
    # a prediction of the DEA rate reading omega (not fitted): the peak sits just above f1
    assert not c["loc"].peak_at_edge
    assert abs(c["loc"].peak_freq_hz - 23.0) <= 2.0
    assert c["loc"].peak_freq_hz >= c["modes"].frequencies_hz[0] - 0.1


def test_peak_speed_within_a_factor_2_of_measured_4_7_cm_s(c) -> None:
    # tolerance a factor 2 (chosen before computing): v = δx f from a linear response ignores slip losses
    # and the friction law, so it can claim the order of magnitude and no more
    v = c["loc"].peak_speed_m_s
    assert 0.047 / 2 <= v <= 0.047 * 2


def test_rate_as_printed_overdamps_the_resonance(c) -> None:
    # rate = f: loss factor ωτ ≈ 12.7 at 23 Hz; the dashpot stiffer than the structure, no peak inside
    rf = c["rates"]["f"]
    assert rf["loss_factor_23hz"] == pytest.approx(2 * np.pi * 23 * 2.94 * 23 ** -1.12, rel=1e-9)
    assert rf["loss_factor_23hz"] > 10
    assert rf["loc"].peak_at_edge and rf["loc"].peak_freq_hz == 30.0
    # rate = omega: ωτ = 2πf·A(2πf)^-B ≈ 1.6, the order of the loss tangent of acrylic elastomers
    ro = c["rates"]["omega"]
    w = 2 * np.pi * 23
    assert ro["loss_factor_23hz"] == pytest.approx(w * 2.94 * w**-1.12, rel=1e-9)
    assert 1.0 < ro["loss_factor_23hz"] < 2.0
    assert ro["loc"].peak_speed_m_s == pytest.approx(c["loc"].peak_speed_m_s, rel=1e-12)  # the default


def test_peak_speed_is_reported_beside_the_measurement(bristle_rows, c) -> None:
    rows = bristle_rows
    r = rows["peak speed, m = 0 (measured)"]
    assert r.paper == 47.0 and r.unit == "mm/s" and r.tolerance == "factor 2"  # mm/s, as every command prints
    assert r.difference == pytest.approx(r.softbot - 47.0)
    assert r.within is (0.5 <= r.softbot / 47.0 <= 2.0)
    assert r.softbot == pytest.approx(1e3 * c["loc"].peak_speed_m_s, rel=1e-12)


def test_square_wave_speed_modal_equals_direct(c) -> None:
    from softbot.analyses.frame_response import response as frame_response

    robot = c["robot"]
    freq = np.array([6.0, 12.0, 23.0, 30.0])
    a = frame_response(robot, freq, waveform="square", method="modal")
    b = frame_response(robot, freq, waveform="square", method="direct")
    np.testing.assert_allclose(a.speed_m_s, b.speed_m_s, rtol=1e-6)


def test_first_mode_symmetric_second_antisymmetric_and_unexcited(c) -> None:
    from softbot.analyses.frame_response import modal_contributions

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
    assert c["rayleigh_printed"].frequency_hz < f1
    assert c["rayleigh_printed"].strain["EF"] < 0.5 * c["arch_stiffness"]  # below ½ (YI/Γ) δx² per δx²
    assert not c["rayleigh_printed"].above_castigliano and c["rayleigh_normal"].above_castigliano


def test_frame_static_stiffness_equals_castigliano(c) -> None:
    from softbot.analyses.harmonic import static

    robot = c["robot"]
    m = robot.model
    u = static(m, robot.drive_pattern()).u
    k_per_end = 1.0 / abs(m.value(u, "D", "x"))
    # arch YI/Γ (Appendix, DE rigid; softbot's DE is a stiff elastic plate) + the DEA's 2k
    assert k_per_end == pytest.approx(c["arch_stiffness"] + 59.70, rel=0.01)


def test_payload_lowers_both_estimates(bristle_computed) -> None:
    light, heavy = bristle_computed("0 g"), bristle_computed("9 g")
    assert heavy["modes"].frequencies_hz[0] < light["modes"].frequencies_hz[0]
    assert heavy["rayleigh"].frequency_hz < light["rayleigh"].frequency_hz
    # the crown mass adds (m/2)·(δF/δx)² per half in the Rayleigh quotient: exact check of Eq. 16
    kl, kh = light["rayleigh"].kinetic, heavy["rayleigh"].kinetic
    assert kh["mass"] - kl["mass"] == pytest.approx(0.009 / 4 * light["ratio"] ** 2, rel=1e-9)


def test_reproduction_rows_are_complete(bristle_rows) -> None:
    rows = bristle_rows
    assert rows["f_n Rayleigh, m = 0, transverse = normal (reference)"].within is False  # reported
    assert rows["f_n Rayleigh, m = 0, Eq. 6 as printed"].within is False
    ident = rows["f_n FEM, m = 0 (identification: L_BD fitted)"]
    assert ident.within is None and ident.tolerance == "fitted"  # an identification fact is never judged
    assert rows["speed peak frequency, m = 0 (measured)"].within is True
    # the layout is an identification (pads under D: on the pads the supported 22.79 Hz), never judged
    lay = rows["layout: on-pads fundamental, m = 0 (identification: = rollers at D)"]
    assert lay.within is None and lay.tolerance == "identified" and lay.softbot == pytest.approx(22.79, rel=5e-3)
    # the walking engine's runs exceed the small-deflection bound: the rows say OUTSIDE THE MODEL with the
    # flag and its value and give no verdict; the time step and the stance are inside (no such flag named)
    for name in ("walking: speed peak frequency, m = 0 (measured)", "walking: peak speed, m = 0 (measured)",
                 "walking: resin pads, largest speed 5-30 Hz (measured: no net motion)"):
        r = rows[name]
        assert r.note.startswith("OUTSIDE THE MODEL: deflection_not_small") and r.within is None, name
        assert "modes_unresolved" not in r.note and "stance_slips" not in r.note
    assert abs(rows["walking: speed peak frequency, m = 0 (measured)"].softbot - 23.0) <= 2.0
    assert rows["walking: reversed pads (> 35 deg, conjectured), peak speed"].softbot < 0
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


PORTAL = {
    "kind": "frame",
    "name": "portal frame",
    "parameters": {"a": "40 mm", "h": "30 mm", "k": "29.85 N/m"},
    "sections": {"s": {"material": "polystyrene", "width": "20 mm", "thickness": "1.5 mm"}},
    "nodes": {
        "D": {"x": "-40 mm", "y": "0 mm"},
        "C": {"x": "-40 mm", "y": "30 mm"},
        "F": {"x": "0 mm", "y": "30 mm"},
        "C2": {"x": "40 mm", "y": "30 mm"},
        "D2": {"x": "40 mm", "y": "0 mm"},
    },
    "members": [
        {"from": "D", "to": "C", "section": "s", "elements": 3},
        {"from": "C", "to": "F", "section": "s", "elements": 4},
        {"from": "F", "to": "C2", "section": "s", "elements": 4},
        {"from": "C2", "to": "D2", "section": "s", "elements": 3},
    ],
    "springs": [{"between": ["D", "D2"], "k": "k", "name": "DEA"}],
    "supports": [{"node": "D", "fix": ["y"]}, {"node": "D2", "fix": ["y"]}, {"node": "F", "fix": ["x"]}],
    "symmetry": {"x": "0 mm"},
    "drive": {"between": ["D", "D2"], "static_stroke": "1 mm", "measure": {"between": ["D", "D2"]}},
}


def test_static_stiffness_at_D_equals_a_hand_calculation_for_a_portal() -> None:
    # The bristle robot's static scheme on a portal (rollers at D, D', the crown held in x, the DEA a
    # spring k between D and D'): a horizontal force X at D bends the column with M = X y and the beam
    # with M = X h, and compresses the beam by X a / EA, so (Castigliano)
    #   δ_D / X = (h³/3 + h² a) / EI + a / EA,   k_D = 1 / that + 2k  (the spring sees 2 δ_D).
    from softbot.studies.engines import fit as fitting

    E, b, t, a, h, k = 1.172e9, 0.020, 1.5e-3, 0.040, 0.030, 29.85
    EI, EA = E * b * t**3 / 12, E * b * t
    k_hand = 1.0 / ((h**3 / 3 + h**2 * a) / EI + a / EA) + 2 * k
    out = fitting.evaluate(PORTAL, ["drive_stiffness", "drive_force"])
    # the drive's stroke is the change of length D-D' = 2 δ_D: per end, twice the pair's stiffness
    assert 2 * out["drive_stiffness"] == pytest.approx(k_hand, rel=1e-9)
    assert out["drive_force"] == pytest.approx(k_hand * 0.5e-3, rel=1e-9)


def test_rayleigh_normal_bounds_the_fem_from_above_on_the_same_geometry() -> None:
    # The six-sub-system quotient with the normal component is an admissible Rayleigh quotient of a
    # model stiffer than the frame (DE, BD, AB rigid) with the same geometry and masses: above the
    # frame's f1 for every open length, direction of AB and payload tried; Eq. 6 as printed is not
    # (its strain energy is below the Castigliano minimum in every case).
    from softbot.analyses.modes import modes
    from softbot.models.rayleigh_arch import rayleigh
    from softbot.robotfile.document import with_values
    from softbot.robotfile.frame_robot import load as load_frame

    base = load_doc()
    for L_BD in ("5 mm", "18.12 mm", "30 mm"):
        for payload in ("0 g", "9 g"):
            for inward in (False, True):
                doc = with_values(base, {"L_BD": L_BD, "payload": payload})
                # the quotient's geometry (Eqs. 10, 12): B-D along the arch's tangent at D, A-B horizontal
                doc["nodes"]["B"] = {"from": "D", "length": "L_BD", "tangent_of": "arch", "sense": -1}
                ang = "0 deg" if inward else "180 deg"
                doc["nodes"]["P"] = {"from": "B", "length": "pad_at", "angle": ang}
                doc["nodes"]["A"] = {"from": "B", "length": "L_AB", "angle": ang}
                doc["rayleigh"]["AB"] = "inward" if inward else "outward"
                robot = load_frame(doc)
                f1 = modes(robot.model, n=1).frequencies_hz[0]
                rn = rayleigh(robot.rayleigh_model(transverse="normal"))
                rp = rayleigh(robot.rayleigh_model(transverse="printed"))
                assert rn.frequency_hz > f1, (L_BD, payload, inward)
                assert rn.above_castigliano and not rp.above_castigliano


def test_printed_eq_6_is_w_y_sin_alpha_minus_w_x_cos_alpha() -> None:
    import jax.numpy as jnp

    from softbot.models.rayleigh_arch import RayleighArch, _dy, _shape, _w_tr_of_x, castigliano_ratio

    p = RayleighArch(transverse="printed")
    pn = RayleighArch(transverse="normal")
    r = castigliano_ratio(p)["ratio"]
    from softbot.models.rayleigh_arch import _arc

    for x in np.linspace(-0.046, -0.001, 7):
        a = float(jnp.arctan(_dy(p, x)))
        wx, wy = (float(v) for v in _shape(p, r, _arc(p, x)))
        assert float(_w_tr_of_x(p, r, x)) == pytest.approx(wy * np.sin(a) - wx * np.cos(a), abs=1e-12)
        assert float(_w_tr_of_x(pn, r, x)) == pytest.approx(wy * np.cos(a) - wx * np.sin(a), abs=1e-12)
