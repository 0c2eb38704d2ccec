"""softbot's walking engine: a reduced linear structure whose feet touch the ground with friction.

The structure is any linear model in generalised coordinates ``q`` (in softbot: the modal reduction
of a free frame, ``softbot.analyses.modal_reduction``) with mass ``M``, damping ``C``, stiffness
``K``, a constant load ``f0`` (gravity), a drive ``b · a · w(ωt)`` (load vector, amplitude, waveform)
and contacts. Contact ``i`` has a normal row ``Wn[i]`` (its height above the ground is
``gap0[i] + Wn[i] · q``) and a tangential row ``Wt[i]`` (its slip coordinate, +x = forward), and
either

* a **unilateral** ground contact — the impact law (``ImpactLaw``: Signorini at velocity level,
  Newton restitution ``e``: a landing foot is stopped, or bounced with ``e``) or a compliant normal
  law (``CompliantLaw``: a spring ``k_c`` with the dashpot that gives restitution ``e``) — or
* a **prescribed** normal force ``normal_force(t)`` (tests, and robots pressed by a known load).

Friction is the direction-dependent Coulomb law of ``softbot.laws.friction`` (``[forward,
backward] x [static, kinetic]``): a sticking foot stays at exactly zero slip velocity (up to the
contact solver's tolerance, which the state reports), a sliding one meets the kinetic coefficient.

Time stepping (``MoreauJean``) is Moreau–Jean's event-capturing scheme: the smooth part with the
θ-method (``Theta(0.5)``: trapezoidal, unconditionally stable, so fast modes and stiff static
corrections do not limit the step) or ``SymplecticEuler()`` (explicit; exactly softbot's older
``softbot.analyses.stickslip`` engine, which the tests check); the contacts
as impulses over each step, coupled through the Delassus matrix ``G = W M̂⁻¹ Wᵀ`` and solved by
projected Gauss–Seidel with each contact's exact local law (``iterations`` sweeps, fixed so that the
step stays a pure function). The state accumulates the energy terms (drive work, damping, friction
and impact losses) so that the balance over a run can be checked.

The choices are values, diffrax style, not strings: the step scheme (``Theta``, ``SymplecticEuler``),
the normal contact law (``ImpactLaw(restitution)``, ``CompliantLaw(stiffness, restitution)``: pytrees,
so their numbers batch under ``vmap``) and the drive waveform (``Sine``, ``Square``, ``OnOff``,
``DeaSine``). Each value's methods are the branch, chosen in Python when ``step_fn`` is traced;
``waveform_of`` and ``contact_law_of`` turn a robot file's words into them.

jax-md style: ``init_fn(system, q0)`` and ``step_fn(system, state)``; ``simulate`` scans. Nothing
here knows about any robot; everything is pure JAX, so ``jit`` and ``vmap`` (over frequencies,
voltages, designs) apply.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar

import jax
import jax.numpy as jnp

# the drive waveforms and the normal contact laws are values of softbot.laws (a robot file is read into them
# at its boundary); their names stay importable from here
from softbot.laws.contact import CONTACT_LAWS as CONTACT_LAWS
from softbot.laws.contact import CompliantLaw as CompliantLaw
from softbot.laws.contact import ContactLaw as ContactLaw
from softbot.laws.contact import ImpactLaw as ImpactLaw
from softbot.laws.contact import contact_law_of as contact_law_of
from softbot.laws.friction import DirectionalFriction, friction_impulse
from softbot.laws.waveforms import WAVEFORMS as WAVEFORMS
from softbot.laws.waveforms import DeaSine as DeaSine
from softbot.laws.waveforms import OnOff as OnOff
from softbot.laws.waveforms import Sine as Sine
from softbot.laws.waveforms import Square as Square
from softbot.laws.waveforms import Waveform as Waveform
from softbot.laws.waveforms import waveform_of as waveform_of
from softbot.pytree import pytree_dataclass, static_field

Array = Any


def _no_normal_force(t: Array, params: Any) -> Array:
    raise ValueError("a prescribed contact needs normal_force(t, params)")


@pytree_dataclass
class WalkingSystem:
    """A reduced structure with contacts; arrays may carry a leading batch axis under ``vmap``."""

    M: Array  # (n, n) mass, or (n,) its diagonal (then C and K are diagonals too: modal coordinates)
    C: Array  # (n, n) damping, or (n,)
    K: Array  # (n, n) stiffness, or (n,)
    f0: Array  # (n,) constant load (gravity)
    b: Array  # (n,) drive load per unit amplitude
    amplitude: Array  # drive amplitude (V, N, ...)
    omega: Array  # drive angular frequency [rad/s]
    Wn: Array  # (nc, n) contact heights
    Wt: Array  # (nc, n) contact slip coordinates (+ forward)
    gap0: Array  # (nc,) heights at q = 0
    friction: DirectionalFriction  # (nc,) each
    contact: ContactLaw  # the normal law of the unilateral contacts, with its per-contact numbers
    params: Any = None  # handed to normal_force
    drive: Waveform = static_field(default=Sine())
    prescribed: tuple[bool, ...] = static_field(default=())  # per contact; () = none prescribed
    normal_force: Callable[[Array, Any], Array] = static_field(default=_no_normal_force)

    @property
    def n_contacts(self) -> int:
        return int(self.Wn.shape[-2])

    def drive_load(self, t: Array) -> Array:
        return self.b * self.amplitude * self.drive(self.omega * t)


@pytree_dataclass
class WalkingState:
    t: Array
    q: Array
    v: Array
    stuck: Array  # (nc,) bool
    in_contact: Array  # (nc,) bool: pressed on the ground during the last step
    p_n: Array  # (nc,) normal impulse of the last step [N s]
    p_t: Array  # (nc,) friction impulse of the last step [N s]
    drive_work: Array  # [J] since init
    damping_loss: Array
    friction_loss: Array
    impact_loss: Array
    projection_energy: Array  # energy changed by removing the θ-scheme's penetration drift [J]
    residual: Array  # largest contact-law residual of any step [m/s]: stick velocity, penetration rate
    airborne_steps: Array  # (nc,) steps each foot spent off the ground
    slip_steps: Array  # (nc,) steps each foot spent sliding on the ground
    body_airborne_steps: Array  # steps with every foot off the ground
    flight_run: Array  # steps of the body's current flight
    longest_body_flight: Array  # the longest body flight so far [steps]
    steps: Array


def _prescribed_mask(system: WalkingSystem) -> Array:
    nc = system.n_contacts
    pres = system.prescribed or (False,) * nc
    return jnp.asarray(pres, dtype=bool)


def init_fn(system: WalkingSystem, q0: Array, v0: Array | None = None, t0: float = 0.0) -> WalkingState:
    q0 = jnp.asarray(q0, dtype=jnp.float64)
    v0 = jnp.zeros_like(q0) if v0 is None else jnp.asarray(v0, dtype=jnp.float64)
    nc = system.n_contacts
    z = jnp.zeros(nc)
    s = jnp.asarray(0.0)
    return WalkingState(
        t=jnp.asarray(t0, dtype=jnp.float64), q=q0, v=v0,
        stuck=(system.Wt @ v0) == 0.0, in_contact=jnp.ones(nc, dtype=bool), p_n=z, p_t=z,
        drive_work=s, damping_loss=s, friction_loss=s, impact_loss=s, projection_energy=s, residual=s,
        airborne_steps=jnp.zeros(nc, dtype=jnp.int64), slip_steps=jnp.zeros(nc, dtype=jnp.int64),
        body_airborne_steps=jnp.asarray(0, dtype=jnp.int64), flight_run=jnp.asarray(0, dtype=jnp.int64),
        longest_body_flight=jnp.asarray(0, dtype=jnp.int64), steps=jnp.asarray(0, dtype=jnp.int64),
    )


@pytree_dataclass
class StepOperators:
    """What a step needs that does not change from step to step (computed once per system)."""

    h: Array
    Minv: Array  # M̂⁻¹
    W: Array  # (2nc, n) contact rows [normal..., tangential...]
    G: Array  # (2nc, 2nc) Delassus matrix W M̂⁻¹ Wᵀ
    WMinv: Array  # (2nc, n) W M̂⁻¹


def _mul(A: Array, x: Array) -> Array:
    """A x for a matrix, or for a diagonal given as a vector."""
    return A * x if A.ndim == 1 else A @ x


# --- the smooth part's schemes (hashable values: part of the compiled step) ---

@dataclass(frozen=True)
class Theta:
    """The θ-method: 0.5 (trapezoidal, energy-conserving for the smooth part) to 1 (implicit Euler).
    Its small penetration drift of pressed feet is removed by a position projection."""

    theta: float = 0.5
    projects: ClassVar[bool] = True

    def iteration_matrix(self, system: WalkingSystem, h: Array) -> Array:
        th = self.theta
        return system.M + th * h * system.C + th**2 * h**2 * system.K

    def free_velocity(self, system: WalkingSystem, ops: StepOperators, t: Array, q: Array, v: Array) -> Array:
        h, th = ops.h, self.theta
        f = system.f0 + system.drive_load(t + th * h)
        rhs = h * (f - _mul(system.C, v) - _mul(system.K, q + th * h * v))
        return v + _mul(ops.Minv, rhs)

    def positions(self, h: Array, q: Array, v: Array, v_new: Array) -> Array:
        return q + h * ((1.0 - self.theta) * v + self.theta * v_new)

    def start_velocity(self, ops: StepOperators, v: Array, u_free: Array) -> Array:
        """The contact velocities an impulse's work is measured from (with the ones after it)."""
        return ops.W @ v


@dataclass(frozen=True)
class SymplecticEuler:
    """Symplectic Euler (explicit): exactly softbot's older stick–slip engine."""

    projects: ClassVar[bool] = False

    def iteration_matrix(self, system: WalkingSystem, h: Array) -> Array:
        return system.M

    def free_velocity(self, system: WalkingSystem, ops: StepOperators, t: Array, q: Array, v: Array) -> Array:
        f = system.f0 + system.drive_load(t)
        return v + ops.h * _mul(ops.Minv, f - _mul(system.C, v) - _mul(system.K, q))

    def positions(self, h: Array, q: Array, v: Array, v_new: Array) -> Array:
        return q + h * v_new

    def start_velocity(self, ops: StepOperators, v: Array, u_free: Array) -> Array:
        return u_free


Scheme = Theta | SymplecticEuler


@pytree_dataclass
class MoreauJean:
    """The time-stepping solver (a value, scikit-fem/diffrax style).

    ``steps_per_cycle``: steps per drive period; ``scheme``: ``Theta(theta)`` or ``SymplecticEuler()``;
    ``iterations``: Gauss–Seidel sweeps of the contact problem per step.
    """

    steps_per_cycle: int = static_field(default=400)
    scheme: Scheme = static_field(default=Theta())
    iterations: int = static_field(default=10)


def spd_inverse(A: Array) -> Array:
    """The inverse of a symmetric positive definite matrix by Gauss–Jordan elimination without pivoting
    (stable for SPD matrices: every pivot is a positive Schur complement), in plain XLA operations.

    Why not ``jnp.linalg.inv``: on a CPU it is a LAPACK call (``getrf``/``trsm``) that, batched under
    ``vmap``, splits its batch over XLA's intra-op thread pool and waits for it. Two walking runs side by
    side (``gait_run._run_items``) each did so from a thread of that pool; with two cores the pool had
    no thread left to run the parts, and both waited for ever (a cold CI run hung so, twice: gdb showed
    both pool threads in ``jax::ParallelBatchMap`` under ``lapack_dgetrf_ffi``/``lapack_dtrsm_ffi``).
    The walking program now has no custom call at all (a test checks its compiled text)."""
    n = A.shape[-1]

    def eliminate(k: Any, X: Array) -> Array:
        p = X[k, k]
        row = X[k].at[k].set(1.0) / p
        col = X[:, k].at[k].set(0.0)
        X = X.at[:, k].set(0.0) - col[:, None] * row[None, :]
        return X.at[k].set(row)

    return jax.lax.fori_loop(0, n, eliminate, A)


def operators(system: WalkingSystem, solver: MoreauJean, steps: Array | None = None) -> StepOperators:
    """The step's operators at ``solver.steps_per_cycle`` steps per drive period, or at ``steps`` (a
    traced count: one compiled run serves every time step, softbot.analyses.gait_run)."""
    n = solver.steps_per_cycle if steps is None else steps
    h = 2.0 * math.pi / system.omega / n
    Mh = solver.scheme.iteration_matrix(system, h)
    W = jnp.concatenate([system.Wn, system.Wt], axis=0)
    if Mh.ndim == 1:  # a diagonal (modal) structure: everything smooth is elementwise
        Minv = 1.0 / Mh
        WMinv = W * Minv[None, :]
    else:
        Minv = spd_inverse(Mh)
        WMinv = W @ Minv
    return StepOperators(h=h, Minv=Minv, W=W, G=WMinv @ W.T, WMinv=WMinv)


def _impulses(system: WalkingSystem, ops: StepOperators, iterations: int, u_free: Array, P: Array,
              active: Array, target: Array | None, solve_normal: Array, stuck: Array) -> tuple[Array, Array]:
    """The step's contact impulses P = [normal..., tangential...] by projected Gauss–Seidel, each
    contact with its exact local law; returns (P, which feet stick).

    Symmetric Gauss–Seidel: the sweep order alternates, so no foot is favoured by its index. A forward and
    a backward sweep make one trip of a ``fori_loop`` (an odd last sweep is forward): the same operations
    in the same order as the sweeps written out (the gaits are bit for bit those of the sweeps unrolled),
    but traced and compiled once, not ``iterations`` times: the bristle robot's program lowers in 1.1 s
    instead of 2.7 s and compiles in 4.4 s instead of 6.2 s, and runs as fast on one core. The gap
    projection's four sweeps stay unrolled: as a loop, the same program took 2.5x the CPU time on two
    cores (its wall time on one core unchanged), which two test workers or two batches side by side pay."""
    nc, G = system.n_contacts, ops.G

    def update(i: int, P: Array, sticks: Array) -> tuple[Array, Array]:
        if target is not None:  # the normal impulse is solved here (impact law)
            r = u_free[i] + G[i] @ P
            pn_i = jnp.maximum(0.0, P[i] - (r - target[i]) / G[i, i])
            pn_i = jnp.where(solve_normal[i], jnp.where(active[i], pn_i, 0.0), P[i])
            P = P.at[i].set(pn_i)
        j = nc + i
        vt_i = u_free[j] + G[j] @ P - G[j, j] * P[j]  # slip velocity without its own friction
        fr_i = jax.tree_util.tree_map(lambda x: x[i], system.friction)
        p_t, _, st = friction_impulse(fr_i, vt_i, 1.0 / G[j, j], P[i], stuck[i])
        return P.at[j].set(p_t), sticks.at[i].set(st)

    def sweep(order: range, c: tuple[Array, Array]) -> tuple[Array, Array]:
        for i in order:
            c = update(i, *c)
        return c

    def both_ways(_: Any, c: tuple[Array, Array]) -> tuple[Array, Array]:
        return sweep(range(nc - 1, -1, -1), sweep(range(nc), c))

    c = jax.lax.fori_loop(0, iterations // 2, both_ways, (P, stuck))
    return sweep(range(nc), c) if iterations % 2 else c


def step_fn(system: WalkingSystem, state: WalkingState, solver: MoreauJean,
            ops: StepOperators | None = None) -> WalkingState:
    """Advance one step (``ops`` from ``operators``; computed here if not given)."""
    ops = operators(system, solver) if ops is None else ops
    scheme, law = solver.scheme, system.contact
    h, nc = ops.h, system.n_contacts
    t, q, v = state.t, state.q, state.v
    v_free = scheme.free_velocity(system, ops, t, q, v)
    u_free = ops.W @ v_free  # contact velocities without contact impulses
    un_old = system.Wn @ v
    gap = system.gap0 + system.Wn @ q
    pres = _prescribed_mask(system)
    pn_fixed, active, target = law.predict(ops, gap, un_old, u_free[:nc])
    if any(system.prescribed):
        pn_given = h * jnp.maximum(system.normal_force(t, system.params), 0.0)
        pn_fixed = jnp.where(pres, pn_given, pn_fixed)
        active = active | pres
    solve_normal = (~pres) & law.solves_normal
    P, sticks = _impulses(system, ops, solver.iterations, u_free, jnp.concatenate([pn_fixed, jnp.zeros(nc)]),
                          active, target, solve_normal, state.stuck)
    v_new = v_free + ops.WMinv.T @ P  # M̂⁻¹ Wᵀ P (M̂ symmetric)
    q_new = scheme.positions(h, q, v, v_new)
    projection = jnp.asarray(0.0)
    if scheme.projects and law.solves_normal:
        q_raw = q_new
        q_new = _project_gaps(system, ops, q_new, (P[:nc] > 0.0) & solve_normal, solver.iterations)
        projection = _potential(system, q_new) - _potential(system, q_raw)
    u_old = scheme.start_velocity(ops, v, u_free)
    return _advanced(system, ops, state, q_new, v_new, P, sticks, u_old, target, solve_normal, pres, projection)


def _advanced(system: WalkingSystem, ops: StepOperators, state: WalkingState, q_new: Array, v_new: Array, P: Array,
              sticks: Array, u_old: Array, target: Array | None, solve_normal: Array, pres: Array,
              projection: Array) -> WalkingState:
    """The state after the step, with its energy terms, contact residuals and flight counts."""
    h, nc, v = ops.h, system.n_contacts, state.v
    pn, pt = P[:nc], P[nc:]
    u_new = ops.W @ v_new
    un_new, ut_new = u_new[:nc], u_new[nc:]
    touching = pn > 0.0
    v_mid = 0.5 * (v + v_new)
    res = jnp.max(jnp.where(sticks & touching, jnp.abs(ut_new), 0.0), initial=0.0)  # a stuck foot's slip
    if target is not None:  # and a pressed foot's penetration rate
        res = jnp.maximum(res, jnp.max(jnp.where(touching & solve_normal, jnp.abs(jnp.minimum(un_new - target, 0.0)),
                                                 0.0), initial=0.0))
    airborne = (~pres) & (~touching) & (system.gap0 + system.Wn @ q_new > 0.0)
    body_air = jnp.all(airborne)
    run = jnp.where(body_air, state.flight_run + 1, 0)
    return WalkingState(
        t=state.t + h, q=q_new, v=v_new, stuck=sticks, in_contact=touching, p_n=pn, p_t=pt,
        airborne_steps=state.airborne_steps + airborne.astype(jnp.int64),
        slip_steps=state.slip_steps + (touching & ~sticks).astype(jnp.int64),
        body_airborne_steps=state.body_airborne_steps + body_air.astype(jnp.int64),
        flight_run=run, longest_body_flight=jnp.maximum(state.longest_body_flight, run),
        drive_work=state.drive_work + h * system.drive_load(state.t + 0.5 * h) @ v_mid,
        damping_loss=state.damping_loss + h * v_mid @ _mul(system.C, v_mid),
        # the work of an impulse is P times the mean of the velocities before and after it (for the
        # θ = 1/2 scheme the step's own mean velocity, which makes the discrete balance exact)
        friction_loss=state.friction_loss - jnp.sum(pt * 0.5 * (u_old[nc:] + ut_new)),
        impact_loss=state.impact_loss - jnp.sum(pn * 0.5 * (u_old[:nc] + un_new)),
        projection_energy=state.projection_energy + projection,
        residual=jnp.maximum(state.residual, res),
        steps=state.steps + 1,
    )


def _project_gaps(system: WalkingSystem, ops: StepOperators, q: Array, touching: Array, sweeps: int) -> Array:
    """Remove the θ-scheme's small penetration of pressed feet by a mass-weighted position
    projection (velocities untouched: no energy is injected, nothing bounces)."""
    nc = system.n_contacts
    MinvWn = ops.WMinv[:nc]  # (nc, n): rows of M̂⁻¹ Wnᵀ
    Gnn = ops.G[:nc, :nc]
    g = system.gap0 + system.Wn @ q
    lam = jnp.zeros(nc)
    for _ in range(max(1, min(sweeps, 4))):
        for i in range(nc):
            dl = jnp.where(touching[i] & (g[i] < 0.0), -g[i] / Gnn[i, i], 0.0)
            lam = lam.at[i].add(dl)
            g = g + Gnn[:, i] * dl
    return q + MinvWn.T @ lam


def _potential(system: WalkingSystem, q: Array) -> Array:
    return 0.5 * q @ _mul(system.K, q) - system.f0 @ q


def energy(system: WalkingSystem, state: WalkingState) -> Array:
    """Kinetic + elastic + load potential (gravity) of the smooth part; contact springs not included.

    Balance over a run: ``energy(end) - energy(start) = drive_work - damping_loss - friction_loss
    - impact_loss + projection_energy`` (exact for ``theta = 1/2`` with the impact law)."""
    return 0.5 * state.v @ _mul(system.M, state.v) + _potential(system, state.q)


def simulate(
    system: WalkingSystem, state: WalkingState, solver: MoreauJean, n_cycles: int, saves_per_cycle: int = 0,
    observe: Callable[[WalkingState], Any] | None = None,
) -> tuple[WalkingState, Any]:
    """Run ``n_cycles`` drive periods; with ``saves_per_cycle > 0`` also return ``observe(state)``
    (default: the whole state) saved that many times per cycle (leaves with a leading
    ``n_cycles * saves_per_cycle`` axis).

    ``solver.steps_per_cycle`` must be a multiple of ``saves_per_cycle``.
    """
    obs = observe or (lambda s: s)
    ops = operators(system, solver)

    def one(s: WalkingState, _: None) -> tuple[WalkingState, None]:
        return step_fn(system, s, solver, ops), None

    if saves_per_cycle <= 0:
        final, _ = jax.lax.scan(one, state, None, length=n_cycles * solver.steps_per_cycle)
        return final, None
    if solver.steps_per_cycle % saves_per_cycle:
        raise ValueError("steps_per_cycle must be a multiple of saves_per_cycle")
    inner = solver.steps_per_cycle // saves_per_cycle

    def outer(s: WalkingState, _: None) -> tuple[WalkingState, Any]:
        s, _ = jax.lax.scan(one, s, None, length=inner)
        return s, obs(s)

    return jax.lax.scan(outer, state, None, length=n_cycles * saves_per_cycle)
