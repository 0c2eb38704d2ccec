"""The spike crawler as a walking frame robot: statics against the closed form, the modal reduction
against the full FEM of the free frame, the half model (the centre-clamp regression), convergence,
contact-stiffness sensitivity, energy balance, rest, validity flags, and the CLI."""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sla

import softbot  # noqa: F401
from softbot.analyses import gait
from softbot.analyses.modal_reduction import reduce
from softbot.components import piezo_patch as pp
from softbot.models import crawler_statics as cst
from softbot.models.actuators import point_load
from softbot.robotfile.document import load_robot_file, with_values
from softbot.robotfile.frame import builder_from_doc
from softbot.studies.kinds.walk_answers import free_document, load

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "piezo_crawler.toml"


@pytest.fixture(scope="module")
def doc():
    """The example with 40 cycles, 10 measured: these tests check mechanisms, not a gait number's
    statistics (tests/test_gait_stats.py does)."""
    d = load_robot_file(EXAMPLE)
    d["walk"].update(cycles=40, measure_cycles=10)
    return d


def _design(doc, L=60, a=30, **more):
    return with_values(doc, {"leg_length": f"{L} mm", "leg_angle": f"{a} deg", **more})


def _model(d, supports=None, impose=None):
    d = copy.deepcopy(free_document(d))
    if supports:
        d["supports"] = supports
    if impose:
        d["symmetry"]["impose"] = impose
    fb, _, _ = builder_from_doc(d)
    return fb.build()


@pytest.mark.parametrize("L1,angle", [(40, 30), (70, 75)])
def test_frame_statics_equal_the_closed_form_foot_stroke(doc, L1, angle):
    """The patch's moment pair on the frame FEM (consistent loads inside elements, centre held by
    symmetry) gives the closed form's linear foot stroke (Eqs. 4-5, consistent form) exactly."""
    from softbot.analyses.harmonic import static

    d = _design(doc, L1, angle)
    robot = load(d)
    m = _model(d, supports=[{"node": "C", "fix": ["x", "y", "rotation"]}])
    c = pp.piezo_constants("PZT_RONGZHI")
    patch = pp.PiezoPatch(length=60e-3, width=20e-3, thickness=0.2e-3, adhesive_shear_modulus=1e9,
                          adhesive_thickness=20e-6, density=c["density"], Y=c["Y"], d31=c["d31"])
    beam = pp.BeamSection(E=2733.5e6, width=20e-3, thickness=2e-3)
    M, l0, EI_c = (float(v) for v in pp.equivalent_moment(patch, beam, 120.0, 2 * math.pi * 240))
    t = np.array([1.0, 0.0])
    f = point_load(m, np.array([l0, 0.0]), 0.0, M, t, "test") + point_load(m, np.array([-l0, 0.0]), 0.0, -M, t, "test")
    u = static(m, f).u
    closed = cst.foot_stroke(M, l0, EI_c, 0.1, L1 * 1e-3, math.radians(angle))
    dx = float(m.value(u, "FR", "x") - m.value(u, "C", "x"))
    dz = float(m.value(u, "FR", "y") - m.value(u, "C", "y"))
    assert dx == pytest.approx(closed.half_stroke_linear, rel=1e-7)
    assert dz == pytest.approx(closed.lift_linear, rel=1e-7)
    assert robot.model.total_mass == pytest.approx(m.total_mass)


def _free_free_hz(m):
    w2, _ = sla.eigh(m.Kr + 1.0 * m.Mr, m.Mr)
    return np.sqrt(np.maximum(w2 - 1.0, 0.0)) / (2 * math.pi)


def test_reduced_modes_equal_the_full_free_frame_fem(doc):
    d = _design(doc)
    m = _model(d)
    full = _free_free_hz(m)
    assert np.all(full[:3] < 1e-2) and full[3] > 10.0  # three rigid-body modes: x, y, rotation
    p = gait.prepare(load(d))
    kept = np.sort(p.reduced.omega[np.array([k == "elastic" for k in p.reduced.kind])]) / (2 * math.pi)
    assert len(kept) == 8
    assert np.allclose(kept, full[3:11], rtol=1e-8)
    # the basis is mass-orthonormal and contains the rigid-body motions exactly
    B = p.reduced.basis
    assert np.allclose(B.T @ (m.M @ B), np.eye(B.shape[1]), atol=1e-9)


def _half_document(d):
    """The right half of the crawler: the centre node on the mirror plane, the right beam and leg."""
    h = copy.deepcopy(free_document(d))
    keep = {"C", "PR", "ER", "FR", "FL", "EL"}  # EL, FL only to define FR from (no member)
    h["nodes"] = {k: v for k, v in h["nodes"].items() if k in keep}
    h["members"] = [m for m in h["members"] if m["from"] in {"C", "PR", "ER"} and m["to"] in {"PR", "ER", "FR"}]
    h["masses"] = [m for m in h["masses"] if m["node"] == "FR"]
    for k in ("feet", "walk"):
        h.pop(k)
    h["symmetry"]["impose"] = "symmetric"
    return h


def _eig_hz(m, shift=1.0):
    w2 = sla.eigh(m.Kr + shift * m.Mr, m.Mr, eigvals_only=True) - shift
    return np.sqrt(np.maximum(w2, 0.0)) / (2 * math.pi)


def test_half_model_gives_exactly_the_symmetric_modes_of_the_free_frame(doc):
    """The regression test for the old centre clamp: the half model (the right half, u = θ = 0 on
    the plane, nothing else held) has exactly the free frame's symmetric modes; the plane's
    condition applied to the *full* frame (what softbot once did: a frame clamped at its centre) is
    refused, and clamping the centre of the half model moves the modes."""
    from softbot.errors import InputError

    d = _design(doc)
    full = _model(d)
    red = reduce(full, 12)
    perm, sign = full.mirror
    B = red.basis[:, 3:]
    score = np.einsum("ij,ij->j", B, full.M @ (sign[:, None] * B[perm]))
    sym_hz = np.sort(red.omega[3:][score > 0.5]) / (2 * math.pi)
    fb, _, _ = builder_from_doc(_half_document(d))
    half_hz = _eig_hz(fb.build())
    assert half_hz[0] < 1e-2 and half_hz[1] > 10.0  # the vertical rigid-body mode stays: the half is free
    assert np.allclose(half_hz[1:5], sym_hz[:4], rtol=1e-7)
    with pytest.raises(InputError, match="half models"):
        _model(d, impose="symmetric")
    h = _half_document(d)
    h["supports"] = [{"node": "C", "fix": ["y"]}]
    fb, _, _ = builder_from_doc(h)
    clamped_hz = _eig_hz(fb.build(), shift=0.0)
    assert abs(clamped_hz[0] / sym_hz[0] - 1) > 0.1


@pytest.fixture(scope="module")
def stickslip(doc):
    """60 mm / 30 deg at 240 Hz, 40 V: a steady stick-slip gait (feet always on the ground)."""
    return load(_design(doc))


def test_convergence_in_time_step_and_mode_count(stickslip):
    p8 = gait.prepare(stickslip)
    v = [gait.walk(stickslip, 240.0, 40.0, prepared=p8, steps_per_cycle=n).speed for n in (200, 400, 800, 1600)]
    assert v[0] > 0
    assert max(abs(x - v[3]) for x in v[:3]) < 0.005 * v[3]  # 0.5 % from 200 steps per cycle on
    m4 = gait.walk(stickslip, 240.0, 40.0, prepared=gait.prepare(stickslip, n_elastic=4)).speed
    m16 = gait.walk(stickslip, 240.0, 40.0, prepared=gait.prepare(stickslip, n_elastic=16)).speed
    assert abs(m4 - m16) < 0.03 * m16 and abs(v[1] - m16) < 0.03 * m16


def test_compliant_contact_converges_to_the_impact_law(doc):
    """The sensitivity to contact stiffness: a stiffer compliant contact approaches the impact law."""
    base = _design(doc)
    impact = gait.walk(load(base), 240.0, 40.0).speed
    errs = []
    for kc in ("1e5 N/m", "1e7 N/m"):
        d = copy.deepcopy(base)
        d["walk"].update(contact="compliant", contact_stiffness=kc, restitution=0.05, steps_per_cycle=4000)
        errs.append(abs(gait.walk(load(d), 240.0, 40.0).speed - impact) / impact)
    assert errs[1] < 0.05
    assert errs[1] < errs[0]


def test_energy_balance_is_exact_for_the_trapezoidal_scheme(stickslip):
    for V in (40.0, 200.0):  # stick-slip; hopping with landings
        g = gait.walk(stickslip, 240.0, V)
        assert abs(g.energy_residual) < 1e-8


def test_rest_without_drive_and_the_coercive_field_flag(doc, stickslip):
    g0 = gait.walk(load(_design(doc, 50, 60)), 240.0, 0.0)  # a stance that holds under its own weight
    assert abs(g0.speed) < 1e-9 and np.all(g0.flight_fraction == 0)
    assert not g0.flags
    # the flat 30 deg legs splay under the robot's own weight beyond the forward friction: flagged
    assert [f.name for f in gait.walk(stickslip, 240.0, 0.0).flags] == ["stance_slips"]
    g = gait.walk(stickslip, 240.0, 300.0, cycles=6, measure_cycles=2)
    flag = [f for f in g.flags if f.name == "above_coercive_field"]
    assert flag and flag[0].value == pytest.approx(300.0 / 0.2e-3) and "depolarises" in flag[0].reason
    g1 = gait.walk(stickslip, 240.0, 190.0, cycles=6, measure_cycles=2)
    assert not [f for f in g1.flags if f.name == "above_coercive_field"]  # 0.95 kV/mm: inside


def _with_mu(robot, mu):
    feet = tuple(type(f)(**{**f.__dict__, "mu": mu}) for f in robot.feet)
    return type(robot)(**{**robot.__dict__, "feet": feet})


def test_zero_anisotropy_does_not_walk_and_the_lower_friction_side_leads(doc):
    """Symmetry: equal friction both ways, no net motion; with anisotropy the robot goes the way
    of lower friction, and swapping the coefficients reverses it (stick-slip regime, 5 V)."""
    robot = load(_design(doc, 50, 45))
    p = gait.prepare(robot)
    sym = gait.walk(_with_mu(robot, (0.87,) * 4), 240.0, 5.0)
    assert abs(sym.speed) < 1e-9 and sym.regime == "stick-slip"
    assert sym.step_mean[0] == pytest.approx(-sym.step_mean[1], abs=1e-12)  # mirror-image feet
    fwd = gait.walk(robot, 240.0, 5.0, prepared=p)
    rev = gait.walk(_with_mu(robot, (0.87, 0.7002, 0.87, 0.7002)), 240.0, 5.0)
    assert fwd.speed > 1e-4 and rev.speed < -1e-5


def test_cli_walk_json_and_animation(tmp_path, capsys):
    from softbot.interfaces.cli.main import main

    gif = tmp_path / "gait.gif"
    assert main(["walk", str(EXAMPLE), "--freq", "240Hz", "--voltage", "40V", "--cycles", "6", "--json",
                 "--animate", str(gif)]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("speed_mm_s", "step_um", "step_positive_um", "flight_fraction", "jumping", "regime", "steady",
                "energy_residual", "flags"):
        assert key in out
    assert gif.exists() and out["animation"]["frames"] > 10
    assert main(["walk", str(EXAMPLE), "--freq", "200:260:30Hz", "--cycles", "6", "--json"]) == 0
    curve = json.loads(capsys.readouterr().out)
    assert curve["freq_hz"] == [200.0, 230.0, 260.0] and len(curve["speed_mm_s"]) == 3


@pytest.mark.parametrize("args,needle", [
    (["--voltage=-3V"], "--voltage"),
    (["--freq", "0Hz"], "--freq"),
    (["--amplitude", "3N"], "--amplitude"),
    (["--animate", "x.png"], "--animate"),
    (["--set", "spike_angle=35deg"], "spike_angle"),
    (["--cycles", "1", "--voltage", "oops"], "--cycles"),  # the counts first, before the drive's strings
    (["--voltage", "120V", "--set", "walk.actuator=piezo"], "walk.actuator"),  # the file's fault, named so
])
def test_cli_walk_bad_input_one_line_exit_2(capsys, args, needle):
    from softbot.interfaces.cli.main import main

    assert main(["walk", str(EXAMPLE), *args]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and needle in err and "Traceback" not in err


def test_set_reaches_array_tables_and_friction_can_be_a_parameter(doc):
    from softbot.robotfile.document import resolve_name, settable_names

    assert "feet.1.kinetic_ratio" in settable_names(doc)
    d = with_values(doc, {"feet.1.kinetic_ratio": 0.5})
    assert d["feet"][1]["kinetic_ratio"] == 0.5 and doc["feet"][1]["kinetic_ratio"] == 1.0
    from softbot.errors import InputError

    with pytest.raises(InputError, match="ambiguous"):
        resolve_name(doc, "kinetic_ratio")  # two feet: name the entry
    d = copy.deepcopy(doc)
    d["parameters"]["spikes_family"] = "spikes"
    for f in d["feet"]:
        f["friction"] = "spikes_family"
    robot = load(d)
    assert robot.feet[0].friction_name == "spikes_30deg"


def test_speed_spread_is_zero_for_a_periodic_gait_and_not_for_hopping(stickslip):
    g = gait.walk(stickslip, 240.0, 40.0)  # steady stick-slip
    assert g.steady and g.speed_spread < 0.01 * g.speed
    h = gait.walk(stickslip, 340.0, 120.0)  # hopping near the free frame's symmetric mode
    assert h.regime in ("hopping", "jumping") and h.speed_spread > 0.02 * abs(h.speed)


def test_eq7_in_its_consistent_form_resonates_where_the_printed_one_cannot():
    """crawler_statics.body_vertical_amplitude: Eq. 7 with the denominator its own Eq. 6 gives, k_y - m w^2
    (the paper prints k_y + m w^2, which never resonates): the static limit is the drive, the response
    grows towards w^2 = k_y/m and changes sign beyond it."""
    from softbot.models.crawler_statics import body_vertical_amplitude

    k, m, p = 2.0e4, 0.01, 1e-5
    w0 = (k / m) ** 0.5
    assert body_vertical_amplitude(k, m, p, 1e-6 * w0) == pytest.approx(p, rel=1e-9)
    below = [body_vertical_amplitude(k, m, p, r * w0) for r in (0.5, 0.9, 0.99)]
    assert below == sorted(below) and below[-1] > 50 * p
    assert body_vertical_amplitude(k, m, p, 1.01 * w0) < 0
    assert body_vertical_amplitude(k, m, p, 0.5 * w0) == pytest.approx(p / (1 - 0.25), rel=1e-12)
