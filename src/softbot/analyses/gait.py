"""Gaits of walking robots: a ``WalkingRobot`` (softbot.models.walker) through the modal reduction
(softbot.analyses.modal_reduction) and the walking engine (softbot.analyses.walking).

``walk(robot, frequency=..., amplitude=...)`` returns a ``Gait``:

* ``speed`` — the centre of mass's mean forward speed over the measured cycles [m/s], and
  ``speed_spread``, the standard deviation of the single cycles' speeds (zero for a periodic gait;
  a chaotic hopping gait scatters);
* per foot, Fig. 9's step per cycle: ``step_positive`` (forward travel within a cycle),
  ``step_negative`` (backward travel) and ``step_mean`` = positive − negative (net per cycle) [m];
* ``flight_fraction`` per foot (time off the ground), ``body_flight_fraction`` (all feet off at
  once), ``longest_body_flight`` in periods, its ballistic height ``flight_height`` = g t²/8, and
  ``jumping`` = a flight at least ``walk.jump_height`` high (default 0.1 mm: a hop a person sees on a
  palm-sized robot) — visible jumping, not a foot that leaves the ground within a step;
* ``regime``: "stuck" (no slip, no motion), "stick-slip", "sliding" (feet slip > 95 % of their
  contact time), "hopping" (feet leave the ground, the body does not fly) or "jumping";
* ``energy_residual``: (ΔE − W_drive + losses) / W_drive over the measured cycles;
* ``steady``: the running mean speed is settled: after half the measured cycles and after all of
  them it agrees to 10 % (``cycle_sensitivity``; softbot.analyses.gait_stats states the criterion);
* the statistics that make a gait number hold (softbot.analyses.gait_stats): ``measured_cycles``
  (100 by default), ``speed_sem`` (the mean's standard error, batch means), ``cycle_speeds``,
  ``cycle_sensitivity`` and, where the walk was run with ``check_dt``, ``dt_sensitivity`` (the mean's
  change when the time step is halved) and ``speed_fine``; ``not_converged`` flags a sensitivity
  over 10 %;
* ``contact_residual``: the largest contact-law residual of any step [m/s] (a stuck foot's slip
  speed, a landing foot's penetration rate), for the solver's honesty.
* ``flags``: the walk against its envelopes (``_flags``: the piezo drive, the stance's grip, the
  time step against the modes and the contact) and against small deflection (``deflection_flags``:
  the stance's sag and the elastic stroke over the measured cycles, the rigid travel apart), plus
  ``not_converged``.

The time step: by default ``steps_per_cycle`` is the robot file's, raised where the highest retained
mode (or a compliant contact) needs more so that ω_max h <= ``STEP_LIMIT`` (0.4, inside
``modes_unresolved``'s 0.5): ``default_steps``. The trajectories (``trajectories=True``) and the
small-deflection check cover the last ``FULL_CYCLES`` measured cycles (all 50 saves per cycle of the
whole state); the speeds, steps and flights all measured cycles.

The initial state is the static equilibrium under gravity with every foot held (a KKT solve), so
the transient is the drive's alone. ``walk_batch`` runs many (frequency, amplitude) pairs of one
robot under one ``vmap``; ``walk_designs`` many robots with the same mode count.
"""

from __future__ import annotations

import dataclasses
import math
import os
import threading
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from functools import partial
from typing import TYPE_CHECKING, Any

import jax
import jax.numpy as jnp
import numpy as np

from softbot import validity
from softbot.analyses import gait_stats as gs
from softbot.analyses import walking as wk
from softbot.analyses.frame_envelope import walk_values
from softbot.analyses.modal_reduction import ReducedFrame, reduce
from softbot.configuration import require_x64
from softbot.errors import InputError
from softbot.laws.friction import DirectionalFriction
from softbot.models.walker import WalkingRobot
from softbot.results import Flag, dataset_attrs, header, json_ready
from softbot.units import G

if TYPE_CHECKING:
    import xarray as xr


@dataclass(frozen=True)
class Gait:
    """The steady walk at one drive (a ``softbot.results.Result``; ``converged`` is ``steady``)."""

    frequency_hz: float
    amplitude: float
    amplitude_unit: str
    speed: float
    speed_spread: float  # standard deviation of the measured cycles' speeds (chaotic gaits scatter)
    step_positive: np.ndarray
    step_negative: np.ndarray
    step_mean: np.ndarray
    flight_fraction: np.ndarray
    body_flight_fraction: float
    longest_body_flight: float
    flight_height: float
    jumping: bool
    regime: str
    slip_fraction: np.ndarray
    energy_residual: float
    steady: bool
    contact_residual: float
    steps_per_cycle: int
    n_modes: int
    flags: tuple[Flag, ...] = ()
    trajectories: dict[str, Any] | None = field(default=None, repr=False)
    method: str = "walking engine (Moreau-Jean time stepping, modal reduction of the free frame)"
    # the statistics that make the number hold (softbot.analyses.gait_stats); added fields, defaults last
    measured_cycles: int = 0
    transient_cycles: int = 0  # cycles run from the stance before the measured ones
    speed_sem: float = math.nan  # standard error of the mean speed (batch means)
    cycle_sensitivity: float = 0.0  # running mean after half vs all measured cycles, relative
    dt_sensitivity: float = math.nan  # mean speed with half the time step vs this one, relative (NaN: not run)
    speed_fine: float = math.nan  # the mean speed with half the time step (NaN: not run)
    cycle_speeds: np.ndarray | None = field(default=None, repr=False)  # each measured cycle's mean speed

    @property
    def not_converged(self) -> bool:
        return any(f.name == "not_converged" for f in self.flags)

    def to_json(self) -> dict[str, Any]:
        d: dict[str, Any] = {
            **header(self),
            "frequency_hz": self.frequency_hz,
            "amplitude": self.amplitude,
            "amplitude_unit": self.amplitude_unit,
            "speed_mm_s": 1e3 * self.speed,
            "speed_spread_mm_s": 1e3 * self.speed_spread,
            "speed_sem_mm_s": 1e3 * self.speed_sem,
            "measured_cycles": self.measured_cycles,
            "transient_cycles": self.transient_cycles,
            "cycle_sensitivity": self.cycle_sensitivity,
            "dt_sensitivity": self.dt_sensitivity,
            "speed_half_step_mm_s": 1e3 * self.speed_fine,
            "step_um": (1e6 * self.step_mean).tolist(),
            "step_positive_um": (1e6 * self.step_positive).tolist(),
            "step_negative_um": (1e6 * self.step_negative).tolist(),
            "flight_fraction": self.flight_fraction.tolist(),
            "slip_fraction": self.slip_fraction.tolist(),
            "body_flight_fraction": self.body_flight_fraction,
            "longest_body_flight_periods": self.longest_body_flight,
            "flight_height_um": 1e6 * self.flight_height,
            "jumping": self.jumping,
            "lift_off": bool(np.any(self.flight_fraction > 0.0)),
            "regime": self.regime,
            "energy_residual": self.energy_residual,
            "steady": self.steady,
            "contact_residual_m_s": self.contact_residual,
            "steps_per_cycle": self.steps_per_cycle,
            "n_modes": self.n_modes,
        }
        if self.trajectories is not None:
            d["trajectories"] = {k: np.asarray(v).tolist() for k, v in self.trajectories.items()
                                 if k in ("t", "body_x", "body_y", "foot_x", "foot_y", "in_contact")}
        return json_ready(d)

    as_dict = to_json  # the name the CLI and the studies used before the one protocol

    @property
    def converged(self) -> bool:
        return self.steady

    def to_dataset(self) -> xr.Dataset:
        import xarray as xr

        def scalar(v: float, units: str) -> tuple[tuple[()], float, dict[str, str]]:
            return (), float(v), {"units": units}

        per_foot = {"step": (self.step_mean, "m"), "step_positive": (self.step_positive, "m"),
                    "step_negative": (self.step_negative, "m"), "flight_fraction": (self.flight_fraction, ""),
                    "slip_fraction": (self.slip_fraction, "")}
        data: dict[str, Any] = {k: ("foot", np.asarray(v), {"units": u}) for k, (v, u) in per_foot.items()}
        data.update(
            frequency=scalar(self.frequency_hz, "Hz"), speed=scalar(self.speed, "m/s"),
            speed_spread=scalar(self.speed_spread, "m/s"), speed_sem=scalar(self.speed_sem, "m/s"),
            cycle_sensitivity=scalar(self.cycle_sensitivity, ""), dt_sensitivity=scalar(self.dt_sensitivity, ""),
            body_flight_fraction=scalar(self.body_flight_fraction, ""),
            longest_body_flight=scalar(self.longest_body_flight, ""),  # in drive periods
            flight_height=scalar(self.flight_height, "m"),
            energy_residual=scalar(self.energy_residual, ""), contact_residual=scalar(self.contact_residual, "m/s"),
        )
        attrs = {**dataset_attrs(self), "amplitude": self.amplitude, "amplitude_unit": self.amplitude_unit,
                 "regime": self.regime, "jumping": int(self.jumping), "steady": int(self.steady),
                 "steps_per_cycle": self.steps_per_cycle, "n_modes": self.n_modes,
                 "measured_cycles": self.measured_cycles}
        return xr.Dataset(data, attrs=attrs)




@dataclass(frozen=True)
class SpeedCurve:
    """Gaits along a drive-frequency range at one amplitude (a ``softbot.results.Result``): the speed
    curve and its peak; ``converged`` where every gait is steady."""

    gaits: tuple[Gait, ...]

    @property
    def method(self) -> str:
        return self.gaits[0].method

    @property
    def converged(self) -> bool:
        return all(g.steady for g in self.gaits)

    @property
    def speeds(self) -> np.ndarray:
        return np.array([g.speed for g in self.gaits])

    @property
    def peak(self) -> int:
        return int(np.argmax(self.speeds))

    @property
    def peak_at_edge(self) -> bool:
        return self.peak in (0, len(self.gaits) - 1)

    @property
    def flags(self) -> tuple[Flag, ...]:
        out = [peak_at_edge_flag(self.gaits[self.peak].frequency_hz, "Hz")] if self.peak_at_edge else []
        seen = {f.name for f in out}
        for g in self.gaits:  # each kind of bound once, at its first frequency
            for f in g.flags:
                if f.name not in seen:
                    seen.add(f.name)
                    out.append(f)
        return tuple(out)

    def to_json(self) -> dict[str, Any]:
        g0, k = self.gaits[0], self.peak
        return json_ready({
            **header(self),
            "freq_hz": [g.frequency_hz for g in self.gaits],
            "speed_mm_s": (1e3 * self.speeds).tolist(),
            "step_um": [float(1e6 * np.mean(g.step_mean)) for g in self.gaits],
            "jumping": [g.jumping for g in self.gaits],
            "steady": [g.steady for g in self.gaits],
            "regime": [g.regime for g in self.gaits],
            "speed_spread_mm_s": [1e3 * g.speed_spread for g in self.gaits],
            "speed_sem_mm_s": [1e3 * g.speed_sem for g in self.gaits],
            "cycle_sensitivity": [g.cycle_sensitivity for g in self.gaits],
            "not_converged": [g.not_converged for g in self.gaits],
            "measured_cycles": g0.measured_cycles,
            "peak": {"freq_hz": self.gaits[k].frequency_hz, "speed_mm_s": 1e3 * float(self.speeds[k]),
                     "at_edge": self.peak_at_edge, "speed_sem_mm_s": 1e3 * self.gaits[k].speed_sem,
                     "dt_sensitivity": self.gaits[k].dt_sensitivity,
                     "not_converged": self.gaits[k].not_converged},
            "amplitude": g0.amplitude,
            "amplitude_unit": g0.amplitude_unit,
        })

    def to_dataset(self) -> xr.Dataset:
        import xarray as xr

        g0 = self.gaits[0]
        return xr.Dataset(
            {"speed": ("frequency", self.speeds, {"units": "m/s"}),
             "step": ("frequency", [float(np.mean(g.step_mean)) for g in self.gaits], {"units": "m"}),
             "jumping": ("frequency", [int(g.jumping) for g in self.gaits], {"units": ""}),
             "steady": ("frequency", [int(g.steady) for g in self.gaits], {"units": ""}),
             "speed_spread": ("frequency", [g.speed_spread for g in self.gaits], {"units": "m/s"}),
             "speed_sem": ("frequency", [g.speed_sem for g in self.gaits], {"units": "m/s"}),
             "regime": ("frequency", [g.regime for g in self.gaits], {"units": ""})},
            coords={"frequency": ("frequency", [g.frequency_hz for g in self.gaits], {"units": "Hz"})},
            attrs={**dataset_attrs(self), "amplitude": g0.amplitude, "amplitude_unit": g0.amplitude_unit},
        )


def peak_at_edge_flag(value: float, unit: str) -> Flag:
    """The flag of a peak search whose largest value sits at an end of the searched range."""
    return Flag("peak_at_edge", float(value), float(value),
                f"the fastest speed sits at an end of the searched range ({value:g} {unit}): no peak inside it; "
                "widen the window")


def measured_cycles(robot: WalkingRobot, cycles: int | None) -> int | None:
    """How many of ``cycles`` simulated drive cycles are measured: the last third, at most the robot
    file's ``measure_cycles`` (None: the file's own cycles and measure)."""
    if cycles is None:
        return None
    return min(robot.settings.measure_cycles, max(cycles // 3, 1))


@dataclass(frozen=True)
class Prepared:
    """A robot's reduced model and the pieces of its walking system that do not depend on the drive."""

    robot: WalkingRobot
    reduced: ReducedFrame
    K: np.ndarray
    C_modal: np.ndarray
    f0: np.ndarray
    b: np.ndarray
    Wn: np.ndarray
    Wt: np.ndarray
    gap0: np.ndarray
    xt0: np.ndarray
    com: np.ndarray  # (2, n) rows: centre-of-mass x, y
    friction: DirectionalFriction
    q0: np.ndarray  # the stance under gravity (softbot.analyses.gait._rest)
    hold_ok: bool  # every foot holds at rest without slipping
    contact: wk.ContactLaw  # the feet's normal law, its numbers per foot (NumPy)
    drive: wk.Waveform


def prepare(robot: WalkingRobot, n_elastic: int | None = None) -> Prepared:
    m = robot.model
    n_el = robot.settings.elastic_modes if n_elastic is None else n_elastic
    feet_idx = robot.foot_indices
    corr = []
    for i in feet_idx:
        for c in (0, 1):
            e = np.zeros(m.n_dof)
            e[3 * i + c] = 1.0
            corr.append(e)
    corr.append(robot.drive_vector)
    red = reduce(m, n_el, corr)
    ey = np.zeros(m.n_dof)
    ey[1::3] = 1.0
    ex = np.zeros(m.n_dof)
    ex[0::3] = 1.0
    f_grav = -G * (m.M @ ey)
    Wt = np.stack([red.basis[3 * i] for i in feet_idx])
    Wn = np.stack([red.basis[3 * i + 1] for i in feet_idx])
    gap0 = np.array([float(m.xy[i, 1]) - robot.ground_y for i in feet_idx])
    xt0 = np.array([float(m.xy[i, 0]) for i in feet_idx])
    mt = m.total_mass
    com = np.stack([(ex @ (m.M @ red.basis)) / mt, (ey @ (m.M @ red.basis)) / mt])
    mu = np.array([f.mu for f in robot.feet])
    fr = DirectionalFriction(
        mu_static_forward=jnp.asarray(mu[:, 0]), mu_static_backward=jnp.asarray(mu[:, 1]),
        mu_kinetic_forward=jnp.asarray(mu[:, 2]), mu_kinetic_backward=jnp.asarray(mu[:, 3]),
    )
    K = np.diag(red.omega**2)
    f0 = red.project(f_grav)
    q0, lam, slipped = _rest(K, f0, Wn, Wt, mu[:, :2])
    nc = len(feet_idx)
    hold_ok = bool(np.all(lam[:nc] >= 0) and not slipped.any())
    # the robot's law holds one number for all feet; the engine's, one per contact
    contact = jax.tree_util.tree_map(lambda x: np.full(nc, float(x)), robot.settings.contact)
    return Prepared(
        robot=robot, reduced=red, K=K, C_modal=red.damping_matrix(), f0=f0, b=red.project(robot.drive_vector),
        Wn=Wn, Wt=Wt, gap0=gap0, xt0=xt0, com=com, friction=fr, q0=q0, hold_ok=hold_ok, contact=contact,
        drive=robot.waveform,
    )


def _rest(K: np.ndarray, f0: np.ndarray, Wn: np.ndarray, Wt: np.ndarray,
          mu: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The robot standing under its own weight: K q = f0 + Wnᵀ λn + Wtᵀ λt with every foot on the
    ground (Wn q = 0) and each foot either held (Wt q = 0) or, where holding would need more than
    its static friction, slipping with λt at the limit (the weight applied slowly: a foot that
    slips stops where its friction holds). Active-set iteration; least squares for an
    indeterminate stance. Returns (q, λ = [λn, λt], slipping)."""
    nc, n = Wn.shape
    slip = np.zeros(nc, bool)
    sign = np.zeros(nc)
    for _ in range(2 * nc + 1):
        rows = [Wn] + [Wt[~slip]]
        W = np.concatenate(rows)
        # slipping feet: λt_i = sign_i mu_i λn_i enters the balance as a column on λn_i
        Wn_eff = Wn.copy()
        if mu is not None:
            for i in np.flatnonzero(slip):
                m_i = mu[i, 0] if sign[i] < 0 else mu[i, 1]
                Wn_eff[i] = Wn[i] + sign[i] * m_i * Wt[i]
        cols = np.concatenate([Wn_eff, Wt[~slip]])
        c = W.shape[0]
        A = np.block([[K, -cols.T], [W, np.zeros((c, c))]])
        sol = np.linalg.lstsq(A, np.concatenate([f0, np.zeros(c)]), rcond=None)[0]
        q, lam_n = sol[:n], sol[n:n + nc]
        lam_t = np.zeros(nc)
        lam_t[~slip] = sol[n + nc:]
        for i in np.flatnonzero(slip):
            m_i = mu[i, 0] if sign[i] < 0 else mu[i, 1]  # type: ignore[index]
            lam_t[i] = sign[i] * m_i * lam_n[i]
        if mu is None:
            break
        # a held foot pushed forward is held back by at most mu_s,forward N (and vice versa)
        over = (~slip) & ((lam_t < -mu[:, 0] * lam_n - 1e-12) | (lam_t > mu[:, 1] * lam_n + 1e-12))
        if not over.any():
            break
        k = int(np.flatnonzero(over)[0])
        slip[k] = True
        sign[k] = np.sign(lam_t[k])
    return q, np.concatenate([lam_n, lam_t]), slip


def damping_at(p: Prepared, frequency: float) -> np.ndarray:
    """Modal damping plus the frame's dashpots at the drive frequency (Kelvin–Voigt laws of f)."""
    C = p.C_modal.copy()
    for dp, pat in zip(p.robot.model.dashpots, p.reduced.dashpot_patterns, strict=True):
        C = C + float(dp.coefficient(np.asarray([frequency]))[0]) * pat
    return C


def _leaves(p: Prepared, frequency: float, amplitude: float) -> dict[str, Any]:
    """The numeric parts of one walking system (NumPy), diagonal where the frame has no dashpots."""
    n = p.K.shape[0]
    C = damping_at(p, frequency)
    diagonal = not np.any(C - np.diag(np.diag(C)))  # no dashpots: the modal structure stays diagonal
    M, K = (np.ones(n), np.diag(p.K)) if diagonal else (np.eye(n), p.K)
    fr = p.friction
    return {
        "M": M, "C": np.diag(C) if diagonal else C, "K": K, "f0": p.f0, "b": p.b, "amplitude": float(amplitude),
        "omega": 2 * math.pi * frequency, "Wn": p.Wn, "Wt": p.Wt, "gap0": p.gap0,
        "friction": (fr.mu_static_forward, fr.mu_static_backward, fr.mu_kinetic_forward, fr.mu_kinetic_backward),
        "contact": p.contact,
    }


def _assemble(leaves: dict[str, Any], drive: wk.Waveform) -> wk.WalkingSystem:
    f = leaves.pop("friction")
    contact = jax.tree_util.tree_map(jnp.asarray, leaves.pop("contact"))
    return wk.WalkingSystem(
        **{k: jnp.asarray(v) for k, v in leaves.items()},
        friction=DirectionalFriction(*(jnp.asarray(x) for x in f)), contact=contact, drive=drive,
    )


def system(p: Prepared, frequency: float, amplitude: float) -> wk.WalkingSystem:
    return _assemble(_leaves(p, frequency, amplitude), p.drive)


def batch_system(items: list[tuple[Prepared, float, float]]) -> wk.WalkingSystem:
    """Many walking systems stacked along a leading axis (built in NumPy, one transfer per leaf);
    they must share the engine's static settings (drive waveform, contact law) and sizes."""
    parts = [_leaves(p, f, a) for p, f, a in items]
    p0 = items[0][0]
    for p, _, _ in items:
        if (p.drive, type(p.contact)) != (p0.drive, type(p0.contact)):
            raise ValueError("batched walking systems need the same waveform and contact law")
    stacked: dict[str, Any] = {
        k: np.stack([np.asarray(x[k], float) for x in parts]) for k in parts[0] if k not in ("friction", "contact")
    }
    stacked["friction"] = tuple(np.stack([np.asarray(x["friction"][i]) for x in parts]) for i in range(4))
    stacked["contact"] = jax.tree_util.tree_map(lambda *xs: np.stack([np.asarray(x, float) for x in xs]),
                                                *(x["contact"] for x in parts))
    return _assemble(stacked, p0.drive)


def _observed(s: wk.WalkingState) -> tuple[Any, Any]:
    return s.q, s.in_contact


FULL_CYCLES = 10  # measured cycles whose whole state is kept (trajectories, the small-deflection check)


def _run(sys_: wk.WalkingSystem, q0: Any, com: Any, solver: wk.MoreauJean, n_transient: int, n_measure: int,
         n_full: int, saves: int):
    """The run in three scans over saves (one compiled step): the transient, saved nothing; the
    measured cycles before the last ``n_full``, the feet's slip and the centre of mass at every save;
    the last ``n_full`` cycles, the whole state (q, contact) too. ``s1`` is the state where the
    transient ends (flights reset there). Each phase's outputs are the scans' own stacked outputs:
    a buffer carried through one scan and written with a select at every save costs more than the
    8 steps between saves (the run was 2-3x slower that way)."""
    s0 = wk.init_fn(sys_, q0)
    ops = wk.operators(sys_, solver)
    inner = solver.steps_per_cycle // saves

    def one(s: wk.WalkingState, _: None) -> tuple[wk.WalkingState, None]:
        return wk.step_fn(sys_, s, solver, ops), None

    def cycle_part(s: wk.WalkingState) -> wk.WalkingState:
        return jax.lax.scan(one, s, None, length=inner)[0]

    def quiet(s: wk.WalkingState, _: None) -> tuple[wk.WalkingState, None]:
        return cycle_part(s), None

    def seen(s: wk.WalkingState, _: None) -> tuple[wk.WalkingState, Any]:
        s = cycle_part(s)
        return s, (sys_.Wt @ s.q, com @ s.q)

    def whole(s: wk.WalkingState, _: None) -> tuple[wk.WalkingState, Any]:
        s = cycle_part(s)
        return s, (s.q, s.in_contact)  # the slip and the centre of mass follow from q (``_gait``)

    s, _ = jax.lax.scan(quiet, s0, None, length=n_transient * saves)
    if n_transient > 0:  # flights are measured from the transient's end
        s = dataclasses.replace(s, flight_run=jnp.zeros_like(s.flight_run),
                                longest_body_flight=jnp.zeros_like(s.longest_body_flight))
    s1 = s
    s, part = jax.lax.scan(seen, s, None, length=(n_measure - n_full) * saves)
    s2, hist = jax.lax.scan(whole, s, None, length=n_full * saves)
    return s1, s2, part, hist, wk.energy(sys_, s1), wk.energy(sys_, s2)


@partial(jax.jit, static_argnames=("solver", "n_transient", "n_measure", "n_full", "saves"))
def _run_many(sys_b: wk.WalkingSystem, q0s: Any, coms: Any, solver: wk.MoreauJean, n_transient: int,
              n_measure: int, n_full: int, saves: int):
    """``_run`` of a batch of systems (leading axis), one compiled vmap: compiled once per batch shape
    and settings, not traced again for every batch."""
    return jax.vmap(lambda s, q0, com: _run(s, q0, com, solver, n_transient, n_measure, n_full, saves))(
        sys_b, q0s, coms)


STEP_LIMIT = 0.4  # omega_max h of the default time step: inside modes_unresolved's 0.5, with a margin


def _omega_max(p: Prepared) -> float:
    """The fastest motion the time step must resolve: the highest retained elastic mode, and a
    compliant contact's own frequency (the static-correction modes are handled quasi-statically by
    the trapezoidal rule and do not count)."""
    w = float(np.max(p.reduced.full_omega, initial=0.0))
    return max(w, float(np.max(contact_frequencies(p), initial=0.0)))


def contact_frequencies(p: Prepared) -> np.ndarray:
    """Each foot's own contact frequency [rad/s]: sqrt(k_c / G_nn) of a compliant law (modal M = I,
    G_nn = 1 / |Wn_i|²); none for the rigid impact law."""
    if not isinstance(p.contact, wk.CompliantLaw):
        return np.zeros(0)
    G_nn = 1.0 / np.einsum("ij,ij->i", p.Wn, p.Wn)
    return np.sqrt(np.asarray(p.contact.stiffness) / G_nn)


def default_steps(preps: list[Prepared] | Prepared, frequency: float | np.ndarray) -> int:
    """The default steps per drive cycle: the robot file's ``steps_per_cycle``, raised so that the
    highest retained mode is resolved (omega_max h <= STEP_LIMIT) at the lowest of ``frequency``,
    rounded up to a multiple of the 50 saves per cycle."""
    ps = [preps] if isinstance(preps, Prepared) else list(preps)
    f_min = float(np.min(np.atleast_1d(frequency)))
    n = max(p.robot.settings.steps_per_cycle for p in ps)
    w = max(_omega_max(p) for p in ps)
    if f_min > 0 and w > 0:
        n = max(n, int(math.ceil(w / (STEP_LIMIT * f_min))))
    return int(math.ceil(n / 50) * 50)


SETTLE = 3.0  # decay times of the slowest elastic mode the transient lasts at least (e^-3: 5 % left)
MAX_SETTLE = 100  # cycles: beyond this (a lightly damped frame) the running-mean check is the judge


def settle_cycles(preps: list[Prepared] | Prepared, frequency: float | np.ndarray) -> int:
    """The default transient before the measured cycles: the robot file's ``cycles - measure_cycles``,
    lengthened to ``SETTLE`` decay times 1/(ζ_k ω_k) of the slowest-decaying retained elastic mode
    (its damping from the loss factors and the dashpots at the drive) at the highest of
    ``frequency``: the drive's transient from the stance has then died to e^-3 (5 %). Whether the
    gait has settled is then checked by the running mean (softbot.analyses.gait_stats)."""
    ps = [preps] if isinstance(preps, Prepared) else list(preps)
    freqs = np.atleast_1d(np.asarray(frequency, float))
    n = max(p.robot.settings.cycles - p.robot.settings.measure_cycles for p in ps)
    tau = 0.0
    for p in ps:
        el = np.array([k == "elastic" for k in p.reduced.kind])
        if not el.any():
            continue
        for f in (float(np.min(freqs)), float(np.max(freqs))):
            c = np.diag(damping_at(p, f))[el]
            rate = 0.5 * c  # modal decay rate ζω (M = I)
            tau = max(tau, float(np.max(np.where(rate > 0, 1.0 / np.maximum(rate, 1e-300), np.inf))))
    if math.isfinite(tau) and tau > 0:
        n = max(n, min(MAX_SETTLE, int(math.ceil(SETTLE * tau * float(np.max(freqs))))))
    return n


def _solver(preps: list[Prepared], freqs: np.ndarray, steps: int | None) -> wk.MoreauJean:
    n = default_steps(preps, freqs) if steps is None else int(math.ceil(steps / 50) * 50)
    return wk.MoreauJean(steps_per_cycle=n)


def check_walk_size(cycles: int, steps_per_cycle: int, check_dt: bool = False) -> None:
    """Refuse, before compiling, a walk too long to run in a few minutes (frame.toml's walk_too_long:
    cycles x steps per cycle, the half-step rerun of ``check_dt`` counted at its share)."""
    steps = float(cycles) * steps_per_cycle * (3 if check_dt else 1)
    validity.FRAME.check({"walk_steps": steps}, {"walk_steps": "walk.cycles"})


SAVES = 50
BATCH = 256  # systems per vmapped call: larger batches fall out of the CPU's caches (1.1e6 vs 2e6 steps/s)


_COMPILED: dict[Any, Any] = {}
_COMPILING = threading.Lock()


def _compiled(args: tuple[Any, ...], solver: wk.MoreauJean, n_transient: int, n_measure: int, n_full: int) -> Any:
    """``_run_many`` compiled for batches shaped like ``args`` (kept: compiled once per shape and
    settings in a process), so that the batches' threads call one executable."""
    leaves, tree = jax.tree_util.tree_flatten(args)
    key = (tree, tuple((np.shape(x), np.result_type(x)) for x in leaves), solver, n_transient, n_measure, n_full)
    with _COMPILING:  # batches of threads side by side (softbot.studies.sweep) compile it once
        if key not in _COMPILED:
            _COMPILED[key] = _run_many.lower(*args, solver, n_transient, n_measure, n_full, SAVES).compile()
        return _COMPILED[key]


def cores() -> int:
    """The cores this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def _run_items(items: list[tuple[Prepared, float, float]], solver: wk.MoreauJean, n_cyc: int, n_meas: int,
               trajectories: bool, check_dt: bool = False) -> list[Gait]:
    """Gaits of (robot, frequency, amplitude) items under one vmap, in batches of ``BATCH`` systems
    padded to one shape (one compilation; batches that stay in cache run fastest on a CPU). With
    ``check_dt`` every item is run again with half the time step (``dt_sensitivity``)."""
    require_x64("the walking engine")
    if not 1 <= n_meas < n_cyc:
        raise InputError("--cycles", f"need more cycles ({n_cyc}) than measured cycles ({n_meas})")
    check_walk_size(n_cyc, solver.steps_per_cycle, check_dt)
    n_full = min(n_meas, FULL_CYCLES)
    q0s = np.stack([p.q0 for p, _, _ in items])
    coms = np.stack([p.com for p, _, _ in items])
    # equal batches of at most BATCH systems, the last padded with its last item: one shape, one
    # compilation; as many batches as there are cores at least (where there are two or more), run side
    # by side: XLA runs one batch on one core, and executions from separate threads run at once
    workers = cores()
    n_batches = -(-len(items) // BATCH)
    if n_batches > 1:
        n_batches = -(-n_batches // workers) * workers
    size = -(-len(items) // n_batches)
    starts = list(range(0, len(items), size))

    def batch_args(start: int) -> tuple[Any, ...]:
        part = items[start:start + size]
        pad = size - len(part)

        def padded(x: np.ndarray) -> Any:
            return jnp.asarray(np.concatenate([x[start:start + len(part)],
                                               np.repeat(x[start + len(part) - 1:][:1], pad, axis=0)]))

        return batch_system(part + [part[-1]] * pad), padded(q0s), padded(coms)

    first = batch_args(starts[0])
    run = _compiled(first, solver, n_cyc - n_meas, n_meas, n_full)

    def one_batch(k: int) -> Any:
        n = min(size, len(items) - starts[k])
        res = jax.device_get(run(*(first if k == 0 else batch_args(starts[k]))))
        return jax.tree_util.tree_map(lambda x: x[:n], res)

    if len(starts) == 1 or workers == 1:
        chunks = [one_batch(k) for k in range(len(starts))]
    else:
        with ThreadPoolExecutor(max_workers=min(workers, len(starts))) as pool:
            chunks = list(pool.map(one_batch, range(len(starts))))
    out = jax.tree_util.tree_map(lambda *xs: np.concatenate(xs), *chunks)
    gaits = [
        _gait(p, f, a, jax.tree_util.tree_map(lambda x, k=k: x[k], out), solver, n_meas, trajectories)
        for k, (p, f, a) in enumerate(items)
    ]
    if check_dt:
        gaits = with_time_step_check(items, gaits, solver, n_cyc, n_meas)
    return gaits


def peak_checked(curve: SpeedCurve, p: Prepared, cycles: int | None = None,
                 measure_cycles: int | None = None) -> SpeedCurve:
    """``curve`` (of robot ``p``) with its peak gait rerun at half the time step: the dt-sensitivity
    of the number a speed curve reports (the other frequencies keep ``dt_sensitivity`` NaN)."""
    if not curve.gaits:
        return curve
    k = curve.peak
    g = curve.gaits[k]
    gaits = list(curve.gaits)
    gaits[k] = checked(g, speed_at_half_step(p, g.frequency_hz, g.amplitude, g.steps_per_cycle, cycles,
                                             measure_cycles, transient=g.transient_cycles))
    return SpeedCurve(tuple(gaits))


def speed_at_half_step(p: Prepared, frequency: float, amplitude: float, steps_per_cycle: int,
                       cycles: int | None = None, measure_cycles: int | None = None,
                       transient: int | None = None) -> float:
    """The mean speed of the gait at (frequency, amplitude) run with ``2 * steps_per_cycle`` steps
    (``transient``: the cycles before the measured ones, default ``settle_cycles`` at ``frequency``;
    ``cycles``, if given, the whole run)."""
    r = p.robot
    n_meas = r.settings.measure_cycles if measure_cycles is None else measure_cycles
    n_cyc = (cycles if cycles is not None else
             (transient if transient is not None else settle_cycles(p, frequency)) + n_meas)
    solver = wk.MoreauJean(steps_per_cycle=2 * int(steps_per_cycle))
    return _run_items([(p, float(frequency), float(amplitude))], solver, n_cyc, n_meas, False)[0].speed


def half_step(solver: wk.MoreauJean) -> wk.MoreauJean:
    return dataclasses.replace(solver, steps_per_cycle=2 * solver.steps_per_cycle)


def with_time_step_check(items: list[tuple[Prepared, float, float]], gaits: list[Gait], solver: wk.MoreauJean,
                         n_cyc: int, n_meas: int) -> list[Gait]:
    """``gaits`` (of ``items``, run with ``solver``) with the mean speed of the same runs at half the
    time step: ``speed_fine``, ``dt_sensitivity`` and the ``not_converged`` flag updated."""
    fine = _run_items(items, half_step(solver), n_cyc, n_meas, False)
    return [checked(g, h.speed) for g, h in zip(gaits, fine, strict=True)]


def checked(g: Gait, speed_fine: float) -> Gait:
    """Gait ``g`` with the mean speed at half its time step (``speed_fine``) folded in."""
    dt = gs.dt_sensitivity(g.speed, speed_fine, g.frequency_hz)
    flags = [f for f in g.flags if f.name != "not_converged"]
    nc = gs.not_converged(g.cycle_sensitivity, dt, g.measured_cycles)
    return dataclasses.replace(g, speed_fine=float(speed_fine), dt_sensitivity=float(dt),
                               flags=tuple(flags + ([nc] if nc else [])))


def _pairs(frequencies: np.ndarray, amplitudes: np.ndarray) -> list[tuple[float, float]]:
    freqs = np.atleast_1d(np.asarray(frequencies, float))
    amps = np.broadcast_to(np.atleast_1d(np.asarray(amplitudes, float)), freqs.shape)
    return [(float(f), float(a)) for f, a in zip(freqs, amps, strict=True)]


def walk_batch(p: Prepared, frequencies: np.ndarray, amplitudes: np.ndarray, steps_per_cycle: int | None = None,
               cycles: int | None = None, measure_cycles: int | None = None, trajectories: bool = False,
               solver: wk.MoreauJean | None = None, check_dt: bool = False) -> list[Gait]:
    """Gaits of one robot at each (frequency, amplitude) pair (one vmap); ``check_dt``: each rerun
    with half the time step (``dt_sensitivity``)."""
    r = p.robot
    pairs = _pairs(frequencies, amplitudes)
    freqs = np.array([f for f, _ in pairs])
    n_meas = r.settings.measure_cycles if measure_cycles is None else measure_cycles
    n_cyc = settle_cycles(p, freqs) + n_meas if cycles is None else cycles
    items = [(p, f, a) for f, a in pairs]
    sol = solver or _solver([p], freqs, steps_per_cycle)
    return _run_items(items, sol, n_cyc, n_meas, trajectories, check_dt)


def walk_designs(preps: list[Prepared], frequencies: np.ndarray, amplitudes: np.ndarray,
                 steps_per_cycle: int | None = None, solver: wk.MoreauJean | None = None,
                 check_dt: bool = False) -> list[list[Gait]]:
    """Gaits of several robots (same mode count and engine settings), each at every (frequency,
    amplitude) pair, in one vmap: ``out[d][k]`` for design d, pair k. ``frequencies`` (and
    ``amplitudes``) may be 2-D, one row per design (each design's own window, same length)."""
    if not preps:
        return []
    r0 = preps[0].robot
    n0 = preps[0].K.shape[0]
    for p in preps:
        if p.K.shape[0] != n0 or p.robot.settings.cycles != r0.settings.cycles or \
                p.robot.settings.measure_cycles != r0.settings.measure_cycles:
            raise ValueError("walk_designs needs designs with the same mode count and cycle settings")
    F = np.asarray(frequencies, float)
    F = np.broadcast_to(F, (len(preps), F.shape[-1])) if F.ndim == 2 else np.broadcast_to(F, (len(preps), F.size))
    A = np.asarray(amplitudes, float)
    A = np.broadcast_to(A if A.ndim == 2 else np.broadcast_to(A, F.shape[1:]), F.shape)
    per = [_pairs(F[d], A[d]) for d in range(len(preps))]
    items = [(p, f, a) for p, pairs in zip(preps, per, strict=True) for f, a in pairs]
    sol = solver or _solver(preps, F, steps_per_cycle)
    n_meas = r0.settings.measure_cycles
    gaits = _run_items(items, sol, settle_cycles(preps, F) + n_meas, n_meas, False, check_dt)
    n = F.shape[1]
    return [gaits[d * n:(d + 1) * n] for d in range(len(preps))]


def walk(robot: WalkingRobot, frequency: float | None = None, amplitude: float | None = None,
         trajectories: bool = False, prepared: Prepared | None = None, **kw: Any) -> Gait:
    p = prepared or prepare(robot)
    f = robot.frequency if frequency is None else frequency
    a = robot.amplitude if amplitude is None else amplitude
    return walk_batch(p, np.array([f]), np.array([a]), trajectories=trajectories, **kw)[0]


def _gait(p: Prepared, f: float, a: float, out: Any, solver: wk.MoreauJean, n_meas: int, trajectories: bool) -> Gait:
    s1, s2, part, hist, e1, e2 = out
    r = p.robot
    T = 1.0 / f
    q = np.asarray(hist[0])  # (n_full * SAVES, n): the last measured cycles, whole state
    q1 = np.asarray(s1.q)[None]
    foot_x = np.concatenate([q1 @ p.Wt.T, np.asarray(part[0]), q @ p.Wt.T])  # displacements, every save
    com_x = np.concatenate([q1 @ p.com[0], np.asarray(part[1])[:, 0], q @ p.com[0]])
    speed = float(com_x[-1] - com_x[0]) / (n_meas * T)
    per_cycle = np.diff(com_x[::SAVES]) / T  # each measured cycle's mean speed
    st = gs.cycle_stats(per_cycle, f)
    d = np.diff(foot_x, axis=0)
    pos = np.sum(np.maximum(d, 0.0), axis=0) / n_meas
    neg = np.sum(np.maximum(-d, 0.0), axis=0) / n_meas
    mean = (foot_x[-1] - foot_x[0]) / n_meas
    steady = st.cycle_sensitivity <= gs.TOL
    steps = int(s2.steps - s1.steps)
    air = (np.asarray(s2.airborne_steps) - np.asarray(s1.airborne_steps)) / steps
    slip = (np.asarray(s2.slip_steps) - np.asarray(s1.slip_steps)) / steps
    body_air = float(s2.body_airborne_steps - s1.body_airborne_steps) / steps
    longest = float(s2.longest_body_flight) / solver.steps_per_cycle
    # a ballistic flight of duration t rises g t^2 / 8: "jumping" is a hop a person would see
    flight_height = G * (longest * T) ** 2 / 8.0
    jumping = flight_height >= r.jump_height
    contact_time = np.maximum(1.0 - air, 1e-12)
    if jumping:
        regime = "jumping"
    elif np.any(air > 0.01):
        regime = "hopping"
    elif np.all(slip < 1e-9) and abs(speed) < 1e-9:
        regime = "stuck"
    elif np.all(slip / contact_time > 0.95):
        regime = "sliding"
    else:
        regime = "stick-slip"
    work = float(s2.drive_work - s1.drive_work)
    losses = float((s2.damping_loss - s1.damping_loss) + (s2.friction_loss - s1.friction_loss)
                   + (s2.impact_loss - s1.impact_loss) - (s2.projection_energy - s1.projection_energy))
    de = float(e2 - e1)
    e_res = (de - work + losses) / work if abs(work) > 0 else 0.0
    q_meas = np.concatenate([q1, q]) if len(q) == n_meas * SAVES else q
    flags = list(_flags(p, f, a, solver, q_meas))
    nc = gs.not_converged(st.cycle_sensitivity, math.nan, n_meas)
    if nc is not None:
        flags.append(nc)
    traj = None
    if trajectories:  # the last FULL_CYCLES measured cycles, every save
        t = float(s2.t) - np.arange(len(q) - 1, -1, -1) * T / SAVES
        traj = {
            "t": t, "body_x": q @ p.com[0], "body_y": q @ p.com[1], "foot_x": p.xt0 + q @ p.Wt.T,
            "foot_y": p.gap0 + q @ p.Wn.T, "in_contact": np.asarray(hist[1]), "q": q,
        }
    return Gait(
        frequency_hz=float(f), amplitude=float(a), amplitude_unit=r.amplitude_unit, speed=speed,
        speed_spread=st.spread,
        step_positive=pos, step_negative=neg, step_mean=mean, flight_fraction=air,
        body_flight_fraction=body_air, longest_body_flight=longest, flight_height=flight_height,
        jumping=bool(jumping), regime=regime,
        slip_fraction=slip, energy_residual=float(e_res), steady=bool(steady),
        contact_residual=float(s2.residual), steps_per_cycle=solver.steps_per_cycle, n_modes=p.reduced.n,
        flags=tuple(flags), trajectories=traj, measured_cycles=n_meas, speed_sem=st.sem,
        transient_cycles=int(s1.steps) // solver.steps_per_cycle,
        cycle_sensitivity=st.cycle_sensitivity, cycle_speeds=per_cycle,
    )


def _flags(p: Prepared, f: float, a: float, solver: wk.MoreauJean, q: np.ndarray) -> list[Flag]:
    """The walk held against its envelopes (data/validity/piezo.toml, frame.toml), and the stance;
    ``q`` the measured states (``deflection``: the stance's sag and the elastic stroke against small
    deflection, checked in the one frame check with the time step's bounds)."""
    out: list[Flag] = []
    patch = p.robot.patch
    if patch is not None:
        out += validity.PIEZO.check({
            "piezo_voltage": abs(a), "piezo_field": validity.piezo_field(a, patch["thickness"]),
            "coercive_field": patch["coercive_field"],
        })
    if not p.hold_ok:
        out.append(Flag("stance_slips", math.nan, math.nan,
                        "under its own weight a foot needs more than its static friction to hold: the stance "
                        "starts where it has slid, once, to its friction limit (a settling slide, after which "
                        "friction holds it; the walk starts from there)"))
    values: dict[str, float] = deflection(p, q)
    if p.reduced.full_omega.size:
        values["mode_step"] = float(validity.step_ratio(np.max(p.reduced.full_omega), f, solver.steps_per_cycle))
        values["drive_over_modes"] = float(2.0 * np.pi * f / np.max(p.reduced.full_omega))
    w_c = contact_frequencies(p)
    if w_c.size:
        values["contact_step"] = float(validity.step_ratio(np.max(w_c), f, solver.steps_per_cycle))
    return out + list(validity.FRAME.check(values))


def deflection(p: Prepared, q: np.ndarray) -> dict[str, float]:
    """``deflection_ratio`` (largest elastic nodal translation over the thinnest beam's depth) and
    ``rotation`` (largest cross-section rotation, rigid pitch included) of a walk whose measured
    states are ``q`` (``(n_t, n)``, e.g. a gait's ``trajectories["q"]``), the stance ``p.q0`` it starts
    from included: the quantities of frame.toml's ``deflection_not_small`` and ``rotation_not_small``,
    of the motion the walk simulated. Rigid travel does not count (softbot.analyses.frame_envelope.
    elastic_motion gives the split and its reasoning). The states are the saved ones, 50 per drive
    cycle: the peak of the drive harmonic is caught to 1 - cos(pi/50) = 0.2 %."""
    return walk_values(p.robot.model, p.reduced, np.concatenate([p.q0[None, :], np.atleast_2d(q)]))


def deflection_flags(p: Prepared, q: np.ndarray) -> tuple[Flag, ...]:
    """The walk's small-deflection flags (``deflection``), with the names, limits and reasons of
    ``softbot response``'s (softbot.analyses.frame_envelope.deflection_flags): the stance's sag and
    the elastic stroke over the measured (steady) cycles, against one envelope."""
    return validity.FRAME.check(deflection(p, q))


def natural_frequencies_hz(p: Prepared) -> np.ndarray:
    """The free frame's elastic frequencies kept in the reduced model."""
    return p.reduced.full_omega / (2 * math.pi)



def frame_motion(p: Prepared, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Nodal (x, y) displacements along a trajectory ``q`` (n_t, n), for drawing: ``(u_travel,
    u_motion)``, each (n_t, n_nodes, 2). ``u_travel`` is the centre of mass's forward travel from the
    stance (true scale, every node alike); ``u_motion`` is everything else relative to the stance
    (vibration, pitch, flight), the part a drawing magnifies: a foot on the ground has no vertical
    ``u_motion``, so it stays on the ground line at any magnification."""
    B = p.reduced.basis
    n_nodes = B.shape[0] // 3
    qq = np.asarray(q)
    u = (qq - p.q0[None, :]) @ B.T
    u = u.reshape(len(qq), n_nodes, 3)[:, :, :2]
    travel = (qq - p.q0[None, :]) @ p.com[0]
    u_t = np.zeros_like(u)
    u_t[:, :, 0] = travel[:, None]
    return u_t, u - u_t


def drawing(p: Prepared, g: Gait) -> dict[str, Any]:
    """What a drawing of gait ``g`` needs (a gait with trajectories): the frame's nodes and members,
    the times, the motion split by ``frame_motion``, the feet, their contact and the ground."""
    tr = g.trajectories or {}
    if "q" not in tr:
        raise ValueError("drawing a gait needs its trajectories (walk(..., trajectories=True))")
    u_travel, u_motion = frame_motion(p, tr["q"])
    r = p.robot
    return {"xy0": r.model.xy, "elements": r.model.elements, "t": tr["t"], "u_rigid": u_travel,
            "u_elastic": u_motion, "feet": r.foot_indices, "in_contact": tr["in_contact"], "ground_y": r.ground_y}
