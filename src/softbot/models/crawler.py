"""The piezoelectric spike crawler (robot kind ``"crawler"``): frame + piezo patch + legs + spiked feet.

Robot file (TOML, quantities with units; see examples/piezo_crawler.toml and its notes)::

    kind = "crawler"
    [body]     material, beam_length, body_width, body_thickness, leg_length, leg_angle, foot_mass
    [patch]    material, patch_length, patch_width, patch_thickness,
               adhesive_shear_modulus, adhesive_thickness
    [feet]     spike_angle (selects the measured friction pair), kinetic_ratio
    [drive]    voltage (amplitude U0), frequency ("240 Hz", "resonance" or "peak")
    [dynamics] damping_ratio, cycles, measure_cycles, peak_points

Model (a lumped, physically consistent form of the paper's Eqs. 6-12):

* the patch (``softbot.components.piezo_patch``) gives a moment pair ``M sin(wt)``; the closed-form
  statics (``softbot.models.crawler_statics``) turn it into each foot's free displacement relative
  to the beam centre, ``(u, w) sin(wt)`` (outwards, upwards);
* the frame between the beam centre and each foot is a 2x2 spring ``K`` (Castigliano compliance of
  the beam half and the leg) with stiffness-proportional damping, whose rest position the drive
  moves by ``(u, w) sin(wt)``;
* masses: the body (ceramic + beam + the legs' remaining mass) at the centre with horizontal and
  vertical coordinates ``X, Z``; each foot (pad + 33/140 of its leg, the tip-mass equivalent of a
  cantilever) with horizontal ``x`` and height ``z >= 0``; gravity on all;
* each foot touches the ground unilaterally (lift-off, flight, plastic touch-down) with the
  direction-dependent friction of its spikes; everything runs in softbot's general stick–slip
  engine (``softbot.analyses.stickslip``).

The paper's single-mass Eq. 8 with a sinusoidal friction term and Eq. 9's "step = A - A'" are not
used: the stick–slip engine resolves each stick and slip exactly instead.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import partial
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
from pydantic import BaseModel, ConfigDict, ValidationError, field_validator

from softbot.analyses import stickslip as ss
from softbot.components import piezo_patch as pp
from softbot.errors import InputError
from softbot.frictiondata import friction_names, get_friction
from softbot.laws.friction import DirectionalFriction
from softbot.materials import get_material
from softbot.models import crawler_statics as cs
from softbot.pytree import pytree_dataclass
from softbot.units import parse_quantity

G = 9.80665
TIP_MASS_FRACTION = 33.0 / 140.0  # Rayleigh: a cantilever's first mode as a tip mass
DOFS = ("body_x", "body_z", "left_x", "right_x", "left_z", "right_z")


# ----------------------------------------------------------------------------- robot file -> spec


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid")


class BodySpec(_Section):
    material: str = "RESIN_8200"
    beam_length: str | float
    body_width: str | float
    body_thickness: str | float
    leg_length: str | float
    leg_angle: str | float
    foot_mass: str | float


class PatchSpec(_Section):
    material: str = "PZT_RONGZHI"
    patch_length: str | float
    patch_width: str | float
    patch_thickness: str | float
    adhesive_shear_modulus: str | float
    adhesive_thickness: str | float


class FeetSpec(_Section):
    spike_angle: str | float
    kinetic_ratio: float = 1.0

    @field_validator("kinetic_ratio")
    @classmethod
    def _ratio(cls, v: float) -> float:
        if not 0.0 < v <= 1.0:
            raise ValueError("must be in (0, 1]: kinetic friction cannot exceed static friction")
        return v


class DriveSpec(_Section):
    voltage: str | float
    frequency: str | float


class DynamicsSpec(_Section):
    damping_ratio: float = 0.03
    cycles: int = 30
    measure_cycles: int = 10
    peak_points: int = 21

    @field_validator("damping_ratio")
    @classmethod
    def _zeta(cls, v: float) -> float:
        if not 0.0 <= v < 1.0:
            raise ValueError("must be in [0, 1)")
        return v

    @field_validator("cycles", "measure_cycles", "peak_points")
    @classmethod
    def _positive(cls, v: int) -> int:
        if v < 1 or v > 100_000:
            raise ValueError("must be a whole number from 1 to 100000")
        return v


class CrawlerFile(_Section):
    kind: str
    name: str = "crawler"
    notes: str | None = None
    body: BodySpec
    patch: PatchSpec
    feet: FeetSpec
    drive: DriveSpec
    dynamics: DynamicsSpec = DynamicsSpec()


@dataclass(frozen=True)
class CrawlerSpec:
    """A validated crawler in SI."""

    name: str
    beam_length: float
    body_width: float
    body_thickness: float
    leg_length: float
    leg_angle: float
    foot_mass: float
    body_E: float
    body_density: float
    patch: pp.PiezoPatch
    spike_angle: float
    friction: tuple[float, float, float, float]  # mu_s_fwd, mu_s_bwd, mu_k_fwd, mu_k_bwd
    friction_source: str
    voltage: float
    frequency: float | str  # Hz, or "resonance" / "peak"
    damping_ratio: float
    cycles: int
    measure_cycles: int
    peak_points: int
    materials: dict[str, str] = field(default_factory=dict)


def spike_friction(spike_angle: float, kinetic_ratio: float) -> tuple[tuple[float, float, float, float], str]:
    """The measured pair for this spike angle (rad); other angles are refused, not interpolated."""
    measured: dict[float, Any] = {}
    for name in friction_names():
        pair = get_friction(name)
        extra = dict(pair.extra)
        if "spike_angle" in extra:
            measured[parse_quantity(extra["spike_angle"], "angle", f"friction {name}")] = pair
    for ang, pair in measured.items():
        if abs(ang - spike_angle) < 1e-9:
            f, b = pair.mu_static_forward, pair.mu_static_backward
            return (f, b, kinetic_ratio * f, kinetic_ratio * b), pair.source
    have = ", ".join(f"{math.degrees(a):g} deg" for a in sorted(measured))
    raise InputError(
        "spike_angle", f"no measured friction for {math.degrees(spike_angle):g} deg; measured: {have}"
    )


def _loc(err: Any) -> str:
    return ".".join(str(p) for p in err.get("loc", ())) or "robot file"


def parse_doc(doc: dict[str, Any]) -> CrawlerSpec:
    data = {k: v for k, v in doc.items() if not k.startswith("__")}
    try:
        f = CrawlerFile.model_validate(data)
    except ValidationError as exc:
        e = exc.errors()[0]
        raise InputError(_loc(e), e["msg"]) from None
    if f.kind != "crawler":
        raise InputError("kind", f"expected 'crawler', got {f.kind!r}")
    b, p = f.body, f.patch

    def q(section: str, key: str, value: Any, dim: str, positive: bool = True) -> float:
        v = parse_quantity(value, dim, f"{section}.{key}")
        if positive and not v > 0:
            raise InputError(f"{section}.{key}", f"must be positive, got {value!r}")
        return v

    beam_length = q("body", "beam_length", b.beam_length, "length")
    leg_angle = q("body", "leg_angle", b.leg_angle, "angle")
    if not 0 < leg_angle < math.pi / 2:
        raise InputError("body.leg_angle", f"must be between 0 and 90 deg, got {b.leg_angle!r}")
    patch_length = q("patch", "patch_length", p.patch_length, "length")
    if patch_length > beam_length:
        raise InputError("patch.patch_length", "must not exceed body.beam_length")
    try:
        resin = get_material(b.material)
        resin.q("E", "pressure"), resin.q("density", "density")
    except InputError as exc:
        raise InputError("body.material", exc.message) from None
    try:
        pzt = pp.piezo_constants(p.material)
    except InputError as exc:
        raise InputError("patch.material", exc.message) from None
    patch = pp.PiezoPatch(
        length=patch_length,
        width=q("patch", "patch_width", p.patch_width, "length"),
        thickness=q("patch", "patch_thickness", p.patch_thickness, "length"),
        adhesive_shear_modulus=q("patch", "adhesive_shear_modulus", p.adhesive_shear_modulus, "pressure"),
        adhesive_thickness=q("patch", "adhesive_thickness", p.adhesive_thickness, "length"),
        **pzt,
    )
    spike = q("feet", "spike_angle", f.feet.spike_angle, "angle")
    friction, source = spike_friction(spike, f.feet.kinetic_ratio)
    freq: float | str
    if isinstance(f.drive.frequency, str) and f.drive.frequency.strip() in ("resonance", "peak"):
        freq = f.drive.frequency.strip()
    else:
        try:
            freq = q("drive", "frequency", f.drive.frequency, "frequency")
        except InputError as exc:
            raise InputError("drive.frequency", f"{exc.message}; or 'resonance' / 'peak'") from None
    voltage = parse_quantity(f.drive.voltage, "voltage", "drive.voltage")
    if voltage < 0:
        raise InputError("drive.voltage", f"is an amplitude and must be >= 0, got {f.drive.voltage!r}")
    if f.dynamics.measure_cycles >= f.dynamics.cycles:
        raise InputError("dynamics.measure_cycles", "must be smaller than dynamics.cycles (transient first)")
    return CrawlerSpec(
        name=f.name,
        beam_length=beam_length,
        body_width=q("body", "body_width", b.body_width, "length"),
        body_thickness=q("body", "body_thickness", b.body_thickness, "length"),
        leg_length=q("body", "leg_length", b.leg_length, "length"),
        leg_angle=leg_angle,
        foot_mass=q("body", "foot_mass", b.foot_mass, "mass"),
        body_E=resin.q("E", "pressure"),
        body_density=resin.q("density", "density"),
        patch=patch,
        spike_angle=spike,
        friction=friction,
        friction_source=source,
        voltage=voltage,
        frequency=freq,
        damping_ratio=f.dynamics.damping_ratio,
        cycles=f.dynamics.cycles,
        measure_cycles=f.dynamics.measure_cycles,
        peak_points=f.dynamics.peak_points,
        materials={"body": b.material, "patch": p.material},
    )


# ----------------------------------------------------------------------------- the lumped model


@dataclass(frozen=True)
class Crawler:
    spec: CrawlerSpec
    beam: pp.BeamSection
    K: np.ndarray  # 2x2 stiffness of the right foot relative to the body [N/m]
    body_mass: float  # inertia of the body coordinates [kg]
    foot_mass: float  # inertia of each foot's coordinates [kg]
    total_mass: float  # the robot's real mass [kg]
    body_weight: float  # real masses that gravity pulls on [kg]
    foot_weight: float
    modes_hz: np.ndarray  # lumped linear modes, feet on the ground and free to slide
    resonance_hz: float  # the working mode: upper symmetric mode, feet on the ground (bending, feet spread)
    omega_max: float  # highest lumped frequency, feet held, sliding or flying [rad/s]: sets the step
    mass_model: str  # how the mass was split between body and feet
    fem_modes_hz: tuple[float, ...] | None = None  # frame FEM, symmetric, feet sliding
    fem_held_modes_hz: tuple[float, ...] | None = None  # frame FEM, symmetric, feet held


def build(spec: CrawlerSpec) -> Crawler:
    beam = pp.BeamSection(E=spec.body_E, width=spec.body_width, thickness=spec.body_thickness)
    EI_c, _ = pp.composite_section(spec.patch, beam)
    EA_c = float(beam.EA) + float(spec.patch.c11_E * spec.patch.width * spec.patch.thickness)
    C = cs.foot_compliance(
        spec.beam_length, float(spec.patch.length), spec.leg_length, spec.leg_angle,
        float(beam.EI), float(EI_c), float(beam.EA), EA_c, float(beam.EI), float(beam.EA),
    )
    K = np.linalg.inv(C)
    rho_a = spec.body_density * spec.body_width * spec.body_thickness  # mass per length of the body
    leg_mass = rho_a * spec.leg_length
    foot = spec.foot_mass + TIP_MASS_FRACTION * leg_mass
    body = float(spec.patch.mass) + rho_a * spec.beam_length + 2 * (1 - TIP_MASS_FRACTION) * leg_mass
    total = body + 2 * foot
    body_weight, foot_weight = body, foot
    mass_model = "Rayleigh: 33/140 of each leg at its foot (frame FEM not available)"
    fem = None
    from softbot.models import crawler_frame

    if crawler_frame.available():
        fem = crawler_frame.frame_modes(_Partial(spec, beam))
        matched = _match_working_mode(K, body, fem.working_hz)
        if matched is not None:
            foot = matched
            mass_model = (
                f"each foot a point mass of {foot * 1e3:.3g} g (inertia), chosen so that the lumped working "
                f"mode equals the frame FEM's ({fem.working_hz:.4g} Hz: the legs' distributed mass); "
                "gravity acts on the real masses"
            )
        else:
            mass_model = "Rayleigh: 33/140 of each leg at its foot (no foot inertia matches the FEM mode)"
    modes, _ = _lumped_modes(K, body, foot, feet_held=False)
    held, _ = _lumped_modes(K, body, foot, feet_held=True)
    res = _symmetric_working_hz(K, body, foot)
    # a foot in flight vibrates on its leg alone
    w_fly = float(np.sqrt(np.max(np.linalg.eigvalsh(K)) / foot))
    return Crawler(
        spec=spec, beam=beam, K=K, body_mass=body, foot_mass=foot, total_mass=total,
        body_weight=body_weight, foot_weight=foot_weight,
        modes_hz=modes, resonance_hz=res,
        omega_max=float(max(2 * np.pi * max(np.max(held), np.max(modes)), w_fly)),
        mass_model=mass_model,
        fem_modes_hz=None if fem is None else tuple(float(f) for f in fem.sliding_hz),
        fem_held_modes_hz=None if fem is None else tuple(float(f) for f in fem.held_hz),
    )


@dataclass(frozen=True)
class _Partial:
    spec: CrawlerSpec
    beam: pp.BeamSection


def _symmetric_working_hz(K: np.ndarray, mb: float, mf: float) -> float:
    """Upper symmetric mode (feet spreading) of body height Z and spread s, feet on the ground."""
    Ks = 2.0 * np.array([[K[1, 1], -K[0, 1]], [-K[0, 1], K[0, 0]]])
    Ms = np.diag([mb, 2.0 * mf])
    w2 = np.linalg.eigvalsh(np.linalg.solve(np.sqrt(Ms), np.linalg.solve(np.sqrt(Ms), Ks).T))
    return float(np.sqrt(max(w2[-1], 0.0)) / (2 * np.pi))


def _match_working_mode(K: np.ndarray, body: float, target_hz: float) -> float | None:
    """The foot inertia that puts the lumped working mode at ``target_hz`` (the body's kept)."""
    from scipy.optimize import brentq

    def g(mf: float) -> float:
        return _symmetric_working_hz(K, body, mf) - target_hz

    lo, hi = 1e-5 * body, 100.0 * body
    if g(lo) * g(hi) > 0:
        return None
    return float(brentq(g, lo, hi, xtol=1e-12 * body))


def _mirror(K: np.ndarray) -> np.ndarray:
    S = np.diag([-1.0, 1.0])
    return S @ K @ S


def _stiffness_matrix(K: np.ndarray) -> np.ndarray:
    """6x6 stiffness in DOFS order (right foot spring K, left foot its mirror image)."""
    Kg = np.zeros((6, 6))
    for Kf, (fx, fz) in ((K, (3, 5)), (_mirror(K), (2, 4))):
        idx = [0, 1, fx, fz]
        B = np.array([[-1.0, 0.0, 1.0, 0.0], [0.0, -1.0, 0.0, 1.0]])  # relative displacement
        Kg[np.ix_(idx, idx)] += B.T @ Kf @ B
    return Kg


def _lumped_modes(K: np.ndarray, mb: float, mf: float, feet_held: bool) -> tuple[np.ndarray, float]:
    from scipy.linalg import eigh

    Kg = _stiffness_matrix(K)
    Mg = np.diag([mb, mb, mf, mf, mf, mf])
    keep = [0, 1] if feet_held else [0, 1, 2, 3]  # feet on the ground: heights held; held: all held
    Kr, Mr = Kg[np.ix_(keep, keep)], Mg[np.ix_(keep, keep)]
    w2, vecs = eigh(Kr, Mr)
    freqs = np.sqrt(np.maximum(w2, 0.0)) / (2 * np.pi)
    elastic = freqs > 1e-6 * max(float(np.max(freqs)), 1e-300)
    if feet_held:
        return freqs[elastic], float(np.min(freqs[elastic]))
    # working mode: the largest relative foot spread (right - left) per unit kinetic norm
    spread = np.abs(vecs[3, :] - vecs[2, :]) if vecs.shape[0] > 3 else np.zeros(len(freqs))
    spread = np.where(elastic, spread, -1.0)
    return freqs[elastic], float(freqs[int(np.argmax(spread))])


@pytree_dataclass
class DriveParams:
    K: Any  # (2, 2)
    beta: Any  # stiffness-proportional damping [s]
    omega: Any
    u: Any  # free foot displacement amplitude, outwards [m]
    w: Any  # free foot displacement amplitude, upwards [m]
    mb: Any
    mf: Any
    gb: Any  # body mass gravity pulls on
    gf: Any  # foot mass gravity pulls on


def _forces(t: Any, x: Any, v: Any, p: DriveParams) -> Any:
    s, c = jnp.sin(p.omega * t), jnp.cos(p.omega * t)
    K = p.K
    Kl = K * jnp.array([[1.0, -1.0], [-1.0, 1.0]])  # the left leg is the mirror image
    pre = jnp.array([0.0, -0.5 * p.gb * G])  # each leg pushes its foot down with half the body weight
    # right: spring deformation relative to the driven rest position (outwards = +x)
    dr = jnp.stack([x[3] - x[0] - p.u * s, x[5] - x[1] - p.w * s])
    vr = jnp.stack([v[3] - v[0] - p.u * p.omega * c, v[5] - v[1] - p.w * p.omega * c])
    fr = -K @ (dr + p.beta * vr) + pre
    # left: outwards is -x
    dl = jnp.stack([x[2] - x[0] + p.u * s, x[4] - x[1] - p.w * s])
    vl = jnp.stack([v[2] - v[0] + p.u * p.omega * c, v[4] - v[1] - p.w * p.omega * c])
    fl = -Kl @ (dl + p.beta * vl) + pre
    return jnp.stack([
        -(fr[0] + fl[0]),
        -(fr[1] + fl[1]) - p.gb * G,
        fl[0],
        fr[0],
        fl[1] - p.gf * G,
        fr[1] - p.gf * G,
    ])


@pytree_dataclass
class CrawlerArrays:
    """Everything the time stepping needs, as traced leaves: one compile serves every design."""

    patch: pp.PiezoPatch
    beam: pp.BeamSection
    beam_length: Any
    leg_length: Any
    leg_angle: Any
    K: Any
    beta: Any
    mb: Any
    mf: Any
    gb: Any
    gf: Any
    mu: Any  # (4,) mu_s_fwd, mu_s_bwd, mu_k_fwd, mu_k_bwd


def arrays(crawler: Crawler) -> CrawlerArrays:
    spec = crawler.spec
    f = lambda v: jnp.asarray(v, dtype=jnp.float64)  # noqa: E731
    return CrawlerArrays(
        patch=jax.tree_util.tree_map(f, spec.patch),
        beam=jax.tree_util.tree_map(f, crawler.beam),
        beam_length=f(spec.beam_length),
        leg_length=f(spec.leg_length),
        leg_angle=f(spec.leg_angle),
        K=f(crawler.K),
        beta=f(2 * spec.damping_ratio / (2 * np.pi * crawler.resonance_hz)),
        mb=f(crawler.body_mass),
        mf=f(crawler.foot_mass),
        gb=f(crawler.body_weight),
        gf=f(crawler.foot_weight),
        mu=f(spec.friction),
    )


def drive_amplitudes(a: CrawlerArrays, frequency: Any, voltage: Any) -> tuple[Any, Any]:
    """(u, w): free displacement amplitude of a foot (outwards, upwards) [m], linear in M (JAX)."""
    M, l0, EI_c = pp.equivalent_moment(a.patch, a.beam, voltage, 2 * jnp.pi * frequency)
    kappa = M / EI_c
    phi = kappa * l0
    w_end = kappa * l0**2 / 2 + phi * (a.beam_length / 2 - l0)
    u = a.leg_length * jnp.sin(a.leg_angle) * phi
    w = w_end + a.leg_length * jnp.cos(a.leg_angle) * phi
    return u, w


def system(a: CrawlerArrays, frequency: Any, voltage: Any) -> ss.ContactSystem:
    omega = 2 * jnp.pi * frequency
    u, w = drive_amplitudes(a, frequency, voltage)
    fr = DirectionalFriction(
        mu_static_forward=jnp.full(2, a.mu[0]),
        mu_static_backward=jnp.full(2, a.mu[1]),
        mu_kinetic_forward=jnp.full(2, a.mu[2]),
        mu_kinetic_backward=jnp.full(2, a.mu[3]),
    )
    return ss.ContactSystem(
        mass=jnp.stack([a.mb, a.mb, a.mf, a.mf, a.mf, a.mf]),
        friction=fr,
        params=DriveParams(K=a.K, beta=a.beta, omega=omega, u=u, w=w, mb=a.mb, mf=a.mf, gb=a.gb, gf=a.gf),
        force=_forces,
        tangent_dof=(2, 3),
        normal_dof=(4, 5),
    )


_STEP_LADDER = (200, 300, 400, 600, 800, 1200, 1600, 2400, 3200, 4800, 6400, 9600, 12800, 19200, 25600)


def steps_per_cycle(crawler: Crawler, frequency: float) -> int:
    """Enough steps that h * omega_max <= 0.25 (damping included), from a short ladder of sizes
    so that designs share compiled code."""
    zeta_hi = crawler.spec.damping_ratio * crawler.omega_max / (2 * np.pi * crawler.resonance_hz)
    wmax = crawler.omega_max * (1.0 + 2.0 * zeta_hi)
    n = int(math.ceil(wmax / (0.25 * frequency)))
    n = max(n, 400)  # accuracy: the step error is first order, ~0.1 % at 400 steps per cycle
    for rung in _STEP_LADDER:
        if rung >= n:
            return rung
    raise InputError("frequency", f"{frequency:g} Hz is too low for this frame ({n} steps per cycle needed)")


def run_one(a: CrawlerArrays, f: Any, U: Any, n_cycles: int, n_steps: int, n_measure: int) -> dict[str, Any]:
    """Steady-state measures of one run (pure JAX; vmap over f, U or designs ``a``)."""
    sysm = system(a, f, U)
    state = ss.init_fn(sysm, jnp.zeros(6))
    final, saves = ss.simulate(sysm, state, 1.0 / (f * n_steps), n_cycles, n_steps)
    X = saves.x[:, 0]
    k = n_measure
    h = max(k // 2, 1)
    step = (X[-1] - X[-1 - k]) / k
    air = saves.airborne_steps[-1] - saves.airborne_steps[-1 - k]
    slip = saves.slip_steps[-1] - saves.slip_steps[-1 - k]
    return {
        "step": step,
        "step_first_half": (X[-1 - k + h] - X[-1 - k]) / h,
        "step_second_half": (X[-1] - X[-1 - k + h]) / max(k - h, 1),
        "airborne_fraction": jnp.max(air) / (k * n_steps),
        "slip_fraction": jnp.mean(slip) / (k * n_steps),
        "finite": jnp.all(jnp.isfinite(saves.x)),
    }


@partial(jax.jit, static_argnums=(3, 4, 5))
def _run_batch(
    a: CrawlerArrays, frequencies: Any, voltages: Any, n_cycles: int, n_steps: int, n_measure: int
) -> dict[str, Any]:
    return jax.vmap(lambda f, U: run_one(a, f, U, n_cycles, n_steps, n_measure))(frequencies, voltages)


@dataclass(frozen=True)
class WalkResult:
    frequency_hz: float
    voltage_v: float
    speed_mm_s: float
    step_um: float
    lift_off: bool
    airborne_fraction: float
    slip_fraction: float
    steady: bool
    free_stroke_um: float  # each foot's free (unloaded) horizontal amplitude from the statics
    resonance_hz: float
    cycles: int
    steps_per_cycle: int
    method: str = "Moreau stick-slip time stepping (softbot.analyses.stickslip), lumped frame"
    trajectories: dict[str, list[float]] | None = None

    def as_dict(self) -> dict[str, Any]:
        d = {k: getattr(self, k) for k in self.__dataclass_fields__ if k != "trajectories"}
        if self.trajectories is not None:
            d["trajectories"] = self.trajectories
        return d


def _steady(step: float, a: float, b: float) -> bool:
    return bool(abs(a - b) <= 0.02 * abs(step) + 1e-9)


def walk_many(crawler: Crawler, frequencies: np.ndarray, voltage: float | np.ndarray) -> list[WalkResult]:
    """Steady-state walking at several frequencies (and voltages), batched with vmap."""
    spec = crawler.spec
    freqs = np.atleast_1d(np.asarray(frequencies, float))
    volts = np.broadcast_to(np.asarray(voltage, float), freqs.shape).copy()
    if np.any(freqs <= 0):
        raise InputError("frequency", "must be positive")
    n = steps_per_cycle(crawler, float(np.min(freqs)))
    a = arrays(crawler)
    out = _run_batch(a, jnp.asarray(freqs), jnp.asarray(volts), spec.cycles, n,
                     spec.measure_cycles)
    out = {k: np.asarray(v) for k, v in out.items()}
    results = []
    for i, (f, U) in enumerate(zip(freqs, volts, strict=True)):
        if not bool(out["finite"][i]):
            raise RuntimeError(f"the simulation at {f:g} Hz, {U:g} V diverged (non-finite state)")
        u, _ = drive_amplitudes(a, f, U)
        step = float(out["step"][i])
        results.append(
            WalkResult(
                frequency_hz=float(f),
                voltage_v=float(U),
                speed_mm_s=float(step * f * 1e3),
                step_um=step * 1e6,
                lift_off=bool(out["airborne_fraction"][i] > 0),
                airborne_fraction=float(out["airborne_fraction"][i]),
                slip_fraction=float(out["slip_fraction"][i]),
                steady=_steady(step, float(out["step_first_half"][i]), float(out["step_second_half"][i])),
                free_stroke_um=abs(float(u)) * 1e6,
                resonance_hz=crawler.resonance_hz,
                cycles=spec.cycles,
                steps_per_cycle=n,
            )
        )
    return results


def peak_search_frequencies(crawler: Crawler) -> np.ndarray:
    return crawler.resonance_hz * np.linspace(0.5, 1.5, crawler.spec.peak_points)


def walk(crawler: Crawler, frequency: float | str | None = None, voltage: float | None = None,
         trajectories: bool = False) -> WalkResult:
    spec = crawler.spec
    f = spec.frequency if frequency is None else frequency
    U = spec.voltage if voltage is None else voltage
    if f == "resonance":
        f = crawler.resonance_hz
    if f == "peak":
        cands = walk_many(crawler, peak_search_frequencies(crawler), U)
        best = max(cands, key=lambda r: r.speed_mm_s)
        f = best.frequency_hz
        res = best
    else:
        res = walk_many(crawler, np.array([float(f)]), U)[0]
    if trajectories:
        res = _with_trajectories(crawler, res)
    return res


def _with_trajectories(crawler: Crawler, res: WalkResult, last_cycles: int = 3) -> WalkResult:
    f, U = res.frequency_hz, res.voltage_v
    n = res.steps_per_cycle
    sysm = system(arrays(crawler), f, U)
    state = ss.init_fn(sysm, jnp.zeros(6))
    sim = jax.jit(ss.simulate, static_argnums=(3, 4))
    state, _ = sim(sysm, state, 1.0 / (f * n), crawler.spec.cycles - last_cycles, n)
    dense = jax.jit(ss.simulate_dense, static_argnums=(3,))
    final, ts, xs = dense(sysm, state, 1.0 / (f * n), last_cycles * n)
    stride = max(1, (last_cycles * n) // 600)
    ts, xs = np.asarray(ts)[::stride], np.asarray(xs)[::stride]
    traj = {"t_ms": (ts * 1e3).tolist()}
    for j, name in enumerate(DOFS):
        traj[f"{name}_um"] = (xs[:, j] * 1e6).tolist()
    com = (crawler.body_weight * xs[:, 0] + crawler.foot_weight * (xs[:, 2] + xs[:, 3])) / crawler.total_mass
    traj["centre_of_mass_x_um"] = (com * 1e6).tolist()
    return WalkResult(**{**res.as_dict(), "trajectories": traj})


def load(doc: dict[str, Any]) -> Crawler:
    return build(parse_doc(doc))


def sweep_outputs(doc: dict[str, Any]) -> dict[str, float | bool]:
    """The scalars a sweep records for one crawler (the robots.py contract)."""
    crawler = load(doc)
    r = walk(crawler)
    return {
        "speed_mm_s": r.speed_mm_s,
        "step_um": r.step_um,
        "lift_off": r.lift_off,
        "frequency_hz": r.frequency_hz,
        "resonance_hz": crawler.resonance_hz,
        "free_stroke_um": r.free_stroke_um,
        "steady": r.steady,
    }
