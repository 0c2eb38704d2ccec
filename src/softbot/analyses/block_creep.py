"""A building block whose film is viscohyperelastic, driven by a voltage history: the bending angle in time.

Quasi-static at every instant (the block's inertia is far faster than the film's relaxation, seconds
to minutes for VHB): at each time the angle minimises the block's energy (``models.single_block``)
with the film held at its current viscous state (``laws.viscoelastic.Frozen``), while that state obeys
the film's flow rule at the film's stretches λ1(θ), λ2 = λpre2. Each step solves the two together by
backward Euler, unknowns (θ, x): ∂U/∂θ(θ; V, x) = 0 and x − x_n − dt f(λ1(θ), λ2, x) = 0 (Newton on
1 + 2·branches unknowns).

The film's state before the history starts (``initial``):

``relaxed``  (default) the block has sat at the history's first voltage long enough for the film to
    relax: θ0 is the equilibrium of the *relaxed* law (the equilibrium network alone) and every branch's
    viscous stretch equals the film's stretch there (no overstress). A step then answers at t = 0⁺ with
    the branches acting elastically about that state, and creeps towards the relaxed law's equilibrium.
``fresh``  the film was stretched onto the block at t = 0 (x = 0): t = 0⁺ is the equilibrium of the
    instantaneous law (equilibrium network plus every branch), and the block creeps even at 0 V.

A history with a jump at t = 0 (a step) is written with two rows at t = 0 (before and after): the
zero-length step between them is the exact instantaneous response.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from softbot.analyses.bending import film_flags, solve_block
from softbot.components import dea_block as blk
from softbot.laws import viscoelastic as ve
from softbot.models import single_block as sb
from softbot.pytree import replace
from softbot.results import Flag, dataset_attrs, header, json_ready

NEWTON_ITERS = 60
TOL = 1e-12


@dataclass(frozen=True)
class CreepResult:
    t: np.ndarray  # s
    voltage: np.ndarray  # V
    theta: np.ndarray  # rad (NaN after the equilibrium is lost, flagged)
    converged: np.ndarray  # per row
    stable: np.ndarray
    field: np.ndarray  # V/m
    slack: np.ndarray
    theta_instantaneous: float  # the t = 0⁺ answer of the law frozen at the initial state, at V(0⁺)
    theta_relaxed: float  # the relaxed law's equilibrium at the last voltage (t → ∞ of a held end)
    initial: str
    flags: tuple[Flag, ...] = ()
    method: str = dataclasses.field(
        default="quasi-static backward Euler: angle and film state solved together each step")

    def to_json(self) -> dict[str, Any]:
        return {**header(self), **json_ready({
            "initial": self.initial, "t_s": self.t, "voltage_kV": self.voltage / 1e3,
            "theta_deg": np.degrees(self.theta), "stable": self.stable, "slack": self.slack,
            "field_V_per_um": self.field * 1e-6, "theta_instantaneous_deg": np.degrees(self.theta_instantaneous),
            "theta_relaxed_deg": np.degrees(self.theta_relaxed)})}

    def to_dataset(self) -> Any:
        import xarray as xr

        return xr.Dataset(
            {"theta": ("t", self.theta, {"units": "rad"}), "voltage": ("t", self.voltage, {"units": "V"}),
             "field": ("t", self.field, {"units": "V/m"}), "converged": ("t", self.converged, {"units": ""}),
             "stable": ("t", self.stable, {"units": ""}), "slack": ("t", self.slack, {"units": ""})},
            coords={"t": ("t", self.t, {"units": "s"})}, attrs={**dataset_attrs(self), "initial": self.initial})


def _with_film(p: blk.BlockParams, film: Any) -> blk.BlockParams:
    return replace(p, film=film)


def relaxed_state(theta: jax.Array, p: blk.BlockParams, n_branches: int) -> jax.Array:
    """Every branch's viscous stretch equal to the film's stretches at angle θ (no overstress), (branches, 2)."""
    return jnp.tile(jnp.stack([jnp.log(blk.film_stretch(theta, p)), jnp.log(p.lambda_pre2)]), (n_branches, 1))


def viscous_residual(law: ve.ViscoHyperelastic, p: blk.BlockParams, theta: jax.Array, x: jax.Array,
                     x_n: jax.Array, dt: jax.Array) -> jax.Array:
    """Backward Euler on the film's flow rule at the block's stretches λ1(θ), λ2 = λpre2, (branches, 2)."""
    return x - x_n - dt * law.flow(blk.film_stretch(theta, p), p.lambda_pre2, x)


def newton(residual: Any, z0: jax.Array, linear: Any = None) -> tuple[jax.Array, jax.Array]:
    """Newton on one step's coupled unknowns (angles, film states) from the last step's answer; each
    update clipped to 0.1 (rad, ln λv) so that a step across a fold cannot jump far. ``linear(z)``, if
    given, returns (residual, Jacobian) at once (a chain assembles its structured Jacobian); otherwise the
    Jacobian is autodiff's. Returns (z, converged)."""

    def both(z: jax.Array) -> tuple[jax.Array, jax.Array]:
        return (residual(z), jax.jacfwd(residual)(z)) if linear is None else linear(z)

    def body(c: tuple[jax.Array, jax.Array, jax.Array]) -> tuple[jax.Array, jax.Array, jax.Array]:
        z, _, k = c
        r, J = both(z)
        dz = jnp.clip(jnp.linalg.solve(J, r), -0.1, 0.1)
        return z - dz, jnp.max(jnp.abs(dz)), k + 1

    def going(c: tuple[jax.Array, jax.Array, jax.Array]) -> jax.Array:
        return (c[1] > TOL) & (c[2] < NEWTON_ITERS)

    z, last, _ = jax.lax.while_loop(going, body, (z0, jnp.asarray(jnp.inf), jnp.asarray(0)))
    return z, jnp.isfinite(last) & (last <= 1e-9) & jnp.all(jnp.isfinite(z))


def history_flags(t: np.ndarray, voltage: np.ndarray, valid: np.ndarray, field: np.ndarray, slack: np.ndarray,
                  E_breakdown: np.ndarray) -> tuple[list[Flag], int | None]:
    """The flags of a creep history: ``valid`` (K,), ``field`` and ``slack`` (K, blocks), ``E_breakdown``
    (blocks,). Returns them and the first row with no equilibrium (None: every row has one). A chain's
    film flags come per block, the block named in the reason (a single block's are not). Their values
    are times (s) or the worst field, not the envelope's quantities, so no name is an envelope bound's
    (``film_slack``, not ``slack``: a bound's name is shown in the bound's quantity and unit)."""
    m = field.shape[1]
    flags: list[Flag] = []
    bad = np.flatnonzero(~valid)
    first = int(bad[0]) if bad.size else None
    if first is not None:
        flags.append(Flag("no_equilibrium", float(t[first]), float(t[-1]),
                          f"no converged stable equilibrium from t = {t[first]:.4g} s (V = {voltage[first] / 1e3:.4g}"
                          " kV): pull-in or loss of the film's tension; no angle is given from there"))
    for j in range(m):
        who = f"block {j + 1}: " if m > 1 else ""
        if np.any(slack[:, j]):
            k = int(np.flatnonzero(slack[:, j])[0])
            flags.append(Flag("film_slack", float(t[k]), float(t[-1]), f"{who}the film's net tension is <= 0 from "
                              f"t = {t[k]:.4g} s: it would wrinkle (model not valid)"))
        if np.any(field[:, j] > E_breakdown[j]):
            flags.append(Flag("film_breakdown", float(np.max(field[:, j])), float(E_breakdown[j]),
                              f"{who}the field in the film exceeds its breakdown strength"))
    return flags, first


def _step(law: ve.ViscoHyperelastic, p: blk.BlockParams, load: jax.Array, carry: tuple[jax.Array, jax.Array],
          row: tuple[jax.Array, jax.Array]) -> tuple[tuple[jax.Array, jax.Array], tuple[jax.Array, ...]]:
    theta_n, x_n = carry
    dt, v = row
    nb = law.n_branches

    def residual(z: jax.Array) -> jax.Array:
        th, x = z[0], z[1:].reshape(nb, 2)
        g = jax.grad(sb.energy)(th, v, load, _with_film(p, ve.Frozen(law, x)))
        return jnp.concatenate([g[None], viscous_residual(law, p, th, x, x_n, dt).ravel()])

    z, ok = newton(residual, jnp.concatenate([theta_n[None], x_n.ravel()]))
    th, x = z[0], z[1:].reshape(nb, 2)
    pf = _with_film(p, ve.Frozen(law, x))
    stiff = jax.grad(jax.grad(sb.energy))(th, v, load, pf)
    E, _, slack = film_flags(th, v, pf)
    return (th, x), (th, ok, stiff > 0, E, slack)


@jax.jit
def _history(law: ve.ViscoHyperelastic, p: blk.BlockParams, load: jax.Array, theta0: jax.Array, x0: jax.Array,
             dts: jax.Array, vs: jax.Array) -> Any:
    # law and block are arguments (pytrees), not constants: one compile serves every law of a structure
    return jax.lax.scan(lambda c, r: _step(law, p, load, c, r), (theta0, x0), (dts, vs))


def creep_block(p: blk.BlockParams, law: ve.ViscoHyperelastic, t: np.ndarray, voltage: np.ndarray,
                load: float = 0.0, initial: str = "relaxed") -> CreepResult:
    """The block's angle at each time of a voltage history (``t`` non-decreasing, s; ``voltage`` in V)."""
    t = np.asarray(t, dtype=float)
    voltage = np.asarray(voltage, dtype=float)
    if initial not in ("relaxed", "fresh"):
        raise ValueError(initial)
    load_ = jnp.asarray(float(load))
    v0 = jnp.asarray(voltage[0])
    if initial == "relaxed":
        eq = solve_block(_with_film(p, law.relaxed()), v0, load_)
        theta0 = eq.x
        x0 = relaxed_state(theta0, p, law.n_branches)
    else:
        x0 = law.rest_state()
        eq = solve_block(_with_film(p, law.instantaneous()), v0, load_)
        theta0 = eq.x
    _, (th, ok, stable, E, slack) = _history(law, p, load_, theta0, x0, jnp.asarray(np.diff(t)),
                                             jnp.asarray(voltage[1:]))
    theta = np.concatenate([[float(theta0)], np.asarray(th)])
    ok = np.concatenate([[bool(eq.converged)], np.asarray(ok)])
    stable = np.concatenate([[bool(eq.stable)], np.asarray(stable)])
    E0, _, s0 = film_flags(theta0, v0, _with_film(p, ve.Frozen(law, x0)))
    field_ = np.concatenate([[float(E0)], np.asarray(E)])
    slack_ = np.concatenate([[bool(s0)], np.asarray(slack)])
    flags, first = history_flags(t, voltage, ok & stable, field_[:, None], slack_[:, None],
                                 np.atleast_1d(np.asarray(p.E_breakdown, dtype=float)))
    if first is not None:
        theta[first:] = np.nan
    # the two limits the history lies between: t = 0⁺ of the frozen initial state, t → ∞ of the relaxed law
    k0 = 1 if len(t) > 1 and t[1] == t[0] else 0
    inst = solve_block(_with_film(p, ve.Frozen(law, x0)), jnp.asarray(voltage[k0]), load_, theta0=theta0)
    rel = solve_block(_with_film(p, law.relaxed()), jnp.asarray(voltage[-1]), load_, theta0=jnp.asarray(theta[-1])
                      if np.isfinite(theta[-1]) else theta0)
    def answer(e: Any) -> float:  # a limit with no converged stable equilibrium is no number
        return float(e.x) if bool(e.converged) and bool(e.stable) else float("nan")

    return CreepResult(t, voltage, theta, ok, stable, field_, slack_, answer(inst), answer(rel), initial,
                       tuple(flags))


def voltage_history(kind: str, amplitude: float, duration: float, n: int = 200, period: float | None = None,
                    ) -> tuple[np.ndarray, np.ndarray]:
    """Times and voltages of a ``step`` (two rows at t = 0, then log-spaced times: a creep curve spans
    decades), a ``ramp`` (0 to ``amplitude`` linearly over ``duration``) or a ``square`` wave (``period``,
    first half on; each edge written as two rows at one time)."""
    if kind == "step":
        t = np.concatenate([[0.0, 0.0], np.geomspace(duration * 1e-5, duration, n)])
        v = np.concatenate([[0.0], np.full(n + 1, amplitude)])
        return t, v
    if kind == "ramp":
        t = np.linspace(0.0, duration, n + 1)
        return t, amplitude * t / duration
    if kind == "square":
        if period is None or period <= 0:
            raise ValueError("period")
        edges = np.arange(0.0, duration + 1e-12 * duration, period / 2)
        ts: list[float] = []
        vs: list[float] = []
        per = max(2, n // max(len(edges), 1))
        for i, a in enumerate(edges):
            b = min(a + period / 2, duration)
            on = amplitude if i % 2 == 0 else 0.0
            ts += [a, *np.linspace(a, b, per + 1)[1:].tolist()]
            vs += [on] * (per + 1)
            if b >= duration:
                break
        t = np.concatenate([[0.0], ts])
        return t, np.concatenate([[0.0], vs])
    raise ValueError(kind)
