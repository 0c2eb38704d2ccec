"""The spike crawler: closed-form statics, symmetry, the paper's trends, lift-off, bad input."""

from __future__ import annotations

import dataclasses
import importlib.util
import json
import math
from pathlib import Path

import numpy as np
import pytest

import softbot  # noqa: F401
from softbot.errors import InputError
from softbot.interfaces.cli import main as cli_main
from softbot.models import crawler as cr
from softbot.models import crawler_statics as cs
from softbot.robots import load_robot_file, with_values

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "piezo_crawler.toml"


@pytest.fixture
def cli(monkeypatch):
    # only the sub-commands present in this checkout (others arrive from other branches)
    present = [c for c in cli_main.COMMANDS if importlib.util.find_spec(f"softbot.interfaces.cli.{c}")]
    monkeypatch.setattr(cli_main, "COMMANDS", present)
    return cli_main.main


@pytest.fixture(scope="module")
def doc():
    return load_robot_file(EXAMPLE)


def crawler(doc, **values):
    return cr.load(with_values(doc, {k: v for k, v in values.items()}))


# ----------------------------------------------------------------------------- statics


def test_foot_stroke_linear_part_is_leg_rotation_and_bending_is_second_order():
    M, l0, EI, L, L1, th = 2e-3, 0.029, 0.15, 0.1, 0.05, math.radians(45)
    s1 = cs.foot_stroke(M, l0, EI, L, L1, th)
    s2 = cs.foot_stroke(2 * M, l0, EI, L, L1, th)
    phi = M / EI * l0
    assert s1.end_slope == pytest.approx(phi)
    assert s1.half_stroke_linear == pytest.approx(L1 * math.sin(th) * phi)
    assert s2.beam_shortening == pytest.approx(4 * s1.beam_shortening, rel=1e-12)
    # the legs dominate the horizontal stroke (the paper's remark on Eq. 4)
    assert s1.leg_part > 100 * s1.beam_shortening
    assert s1.half_stroke == pytest.approx(s1.half_stroke_linear, rel=1e-3)


def test_foot_compliance_of_a_hanging_leg_matches_hand_calculation():
    EI, EA, b, a = 0.15, 1.1e5, 0.05, 0.04
    C = cs.foot_compliance(2 * b, 0.0, a, math.pi / 2, EI, EI, EA, EA, EI, EA)
    # beam half of length b clamped at the centre, leg of length a hanging straight down
    assert C[0, 0] == pytest.approx(a**3 / (3 * EI) + a**2 * b / EI + b / EA, rel=1e-10)
    assert C[1, 1] == pytest.approx(b**3 / (3 * EI) + a / EA, rel=1e-10)
    assert C[0, 1] == pytest.approx(a * b**2 / (2 * EI), rel=1e-10)
    assert np.allclose(C, C.T)


# ----------------------------------------------------------------------------- dynamics


def _with_friction(c, mu):
    spec = dataclasses.replace(c.spec, friction=mu, frequency=240.0)
    return cr.build(spec)


def test_equal_friction_gives_no_net_motion_and_reversed_friction_reverses(doc):
    c = crawler(doc, frequency="240 Hz")
    sym = cr.walk(_with_friction(c, (0.8, 0.8, 0.8, 0.8)))
    fwd = cr.walk(_with_friction(c, (0.6249, 2.05, 0.6249, 2.05)))
    back = cr.walk(_with_friction(c, (2.05, 0.6249, 2.05, 0.6249)))
    assert fwd.step_um > 1.0
    assert abs(sym.step_um) < 1e-9 * fwd.step_um
    assert back.step_um == pytest.approx(-fwd.step_um, rel=1e-9)


def test_speed_falls_as_leg_angle_grows_at_each_resonance(doc):
    for L1 in ("40 mm", "70 mm"):
        speeds = [
            cr.walk(crawler(doc, leg_length=L1, leg_angle=f"{a} deg", frequency="resonance")).speed_mm_s
            for a in (30, 45, 60, 75)
        ]
        assert all(x > y for x, y in zip(speeds, speeds[1:], strict=False)), (L1, speeds)


def _speeds_by_spike_angle(doc):
    walks = [cr.walk(crawler(doc, spike_angle=f"{a} deg", frequency="resonance")) for a in (30, 40, 50, 60)]
    return [w.speed_mm_s for w in walks]


def test_spike_angle_extremes_ordered_as_friction_difference(doc):
    s = _speeds_by_spike_angle(doc)
    assert s[0] == max(s) and s[3] == min(s)  # largest difference (30 deg) fastest, smallest (60 deg) slowest
    assert s[0] > s[1] and s[2] > s[3]


@pytest.mark.xfail(strict=True, reason="softbot puts 50 deg slightly ahead of 40 deg (its lower forward "
                   "friction 0.7002 < 0.7265 outweighs the larger difference); see docs/piezo_crawler.md")
def test_spike_angle_full_order_as_friction_difference(doc):
    s = _speeds_by_spike_angle(doc)
    assert s[0] > s[1] > s[2] > s[3]


def test_lift_off_reported_at_high_voltage_only_and_threshold_voltage(doc):
    c = crawler(doc, frequency="resonance")
    low = cr.walk(c, voltage=60.0)
    high = cr.walk(c, voltage=200.0)
    tiny = cr.walk(c, voltage=20.0)
    assert not low.lift_off and low.airborne_fraction == 0.0
    assert high.lift_off and high.airborne_fraction > 0.0
    # below a threshold the stroke is taken up by the legs' give under static friction: no walking
    assert abs(tiny.speed_mm_s) < 1e-3 * high.speed_mm_s


def test_trajectories_feet_stay_on_or_above_ground(doc):
    c = crawler(doc, frequency="resonance")
    r = cr.walk(c, voltage=200.0, trajectories=True)
    tr = r.trajectories
    assert min(tr["left_z_um"]) >= -1e-9 and min(tr["right_z_um"]) >= -1e-9
    assert max(tr["right_z_um"]) > 0.0  # it does hop
    assert len(tr["t_ms"]) == len(tr["centre_of_mass_x_um"]) > 100


def test_unmeasured_spike_angle_is_refused(doc):
    with pytest.raises(InputError, match="spike_angle.*measured: 30 deg, 40 deg, 50 deg, 60 deg"):
        crawler(doc, spike_angle="35 deg")


# ----------------------------------------------------------------------------- CLI


def test_walk_json_keys(cli, capsys):
    assert cli(["walk", str(EXAMPLE), "--freq", "240Hz", "--voltage", "120V", "--cycles", "20",
                "--trajectories", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("speed_mm_s", "step_um", "lift_off", "trajectories", "method", "steady", "frequency_hz"):
        assert key in out
    assert out["frequency_hz"] == 240.0 and out["cycles"] == 20
    assert out["speed_mm_s"] == pytest.approx(out["step_um"] * 1e-3 * 240.0)
    assert {"t_ms", "right_x_um", "left_x_um", "centre_of_mass_x_um"} <= set(out["trajectories"])


@pytest.mark.parametrize(
    "args,needle",
    [
        (["--freq", "240"], "--freq"),
        (["--voltage", "12 mm"], "--voltage"),
        (["--voltage=-5V"], "--voltage"),
        (["--set", "spike_angle=35deg"], "spike_angle"),
        (["--set", "no_such_field=3mm"], "no_such_field"),
        (["--set", "leg_angle=95deg"], "leg_angle"),
        (["--set", "damping_ratio=2"], "damping_ratio"),
        (["--cycles", "1"], "--cycles"),
        (["--plot", "x.pdf"], "--plot"),
    ],
)
def test_walk_bad_input_one_line_exit_2(cli, capsys, args, needle):
    assert cli(["walk", str(EXAMPLE), *args]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and needle in err and "Traceback" not in err


def test_walk_missing_file_exit_2(cli, capsys, tmp_path):
    assert cli(["walk", str(tmp_path / "nope.toml")]) == 2
    assert "no such robot file" in capsys.readouterr().err


@pytest.mark.parametrize("ratio", [0.5, 1.6])
def test_eq7_consistent_form_against_the_engine(ratio):
    """A body on a vertical spring whose rest height is driven: below and above its resonance."""
    import jax
    import jax.numpy as jnp

    from softbot.analyses import stickslip as ss
    from softbot.analyses import stickslip_examples as ex
    from softbot.pytree import pytree_dataclass

    k, m, p = 2.0e3, 5e-3, 1e-6
    w = ratio * math.sqrt(k / m)
    q = cs.body_vertical_amplitude(k, m, p, w)
    assert (q > p) if ratio < 1 else (q < 0)  # in phase below resonance, in anti-phase above

    @pytree_dataclass
    class P:
        w: object

    def force(t, x, v, prm):
        return jnp.stack([-k * (x[0] - p * jnp.sin(prm.w * t)), 0.0 * x[1]])

    system = ss.ContactSystem(
        mass=jnp.array([m, m]), friction=ex.friction(1.0, 1.0, 1.0, 1.0), params=P(jnp.asarray(w)),
        force=force, tangent_dof=(1,), normal_dof=(-1,), normal_force=lambda t, x, v, prm: jnp.ones(1),
    )
    n = 4000
    period = 2 * math.pi / w
    state = ss.init_fn(system, jnp.zeros(2), jnp.array([q * w, 0.0]))  # on the particular solution
    _, ts, xs = jax.jit(ss.simulate_dense, static_argnums=(3,))(system, state, period / n, 2 * n)
    y = np.asarray(xs[:, 0])
    assert np.max(np.abs(y)) == pytest.approx(abs(q), rel=5e-3)


@pytest.mark.parametrize(
    "old,new,needle",
    [
        ("[patch]", "[patchx]", "patch"),
        ('spike_angle = "30 deg"', "spike_angle = 30", "feet.spike_angle"),
        ('material = "RESIN_8200"', 'material = "STEEL"', "body.material"),
        ('material = "PZT_RONGZHI"', 'material = "RESIN_8200"', "patch.material"),
        ('frequency = "peak"', 'frequency = "fast"', "drive.frequency"),
        ('patch_length = "60 mm"', 'patch_length = "200 mm"', "patch.patch_length"),
        ("kinetic_ratio = 1.0", "kinetic_ratio = 1.5", "feet.kinetic_ratio"),
        ('kind = "crawler"', 'kind = "boat"', "kind"),
    ],
)
def test_bad_robot_file_one_line_exit_2(cli, capsys, tmp_path, old, new, needle):
    text = EXAMPLE.read_text()
    assert old in text
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace(old, new, 1))
    assert cli(["walk", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and needle in err and "Traceback" not in err
