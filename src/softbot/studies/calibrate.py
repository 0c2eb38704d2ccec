"""Fitting named block parameters to measured bending angles.

``lsq``  Levenberg–Marquardt / trust-region least squares (SciPy) on the angle residuals, with the exact
         Jacobian through the equilibrium by implicit differentiation: at θ*(p), ∂U/∂θ = 0, so
         dθ*/dp = −(∂²U/∂θ²)⁻¹ ∂²U/∂θ∂p. It is obtained with autodiff from one Newton correction
         θ̂ = θ* − g(θ*, p)/H with θ* and H held constant, exact at the converged θ*.
``pso``  the paper's particle-swarm optimisation (seeded: the same seed gives the same answer). Its whole
         state (``Swarm``: positions, velocities, personal bests, the RNG's state, the iteration) can be
         kept after every iteration in a store (``--resume``): a resumed swarm continues from the last
         kept iteration and ends exactly where an uninterrupted one does.

Parameters are optimised relative to their starting values (x = p / p_start) for conditioning.
Standard errors come from s² (JᵀJ)⁻¹ at the optimum, s² = SSR / (n − k).

With as many rows as parameters (n = k) the system is *exactly determined*: the fit solves it (the
residuals go to zero where a solution exists) but the data say nothing about scatter, so no standard
error follows; ``stderr`` is then NaN (null in JSON) and ``exactly_determined`` is true. This is how the
building-block defaults t0 and h_c are identified from the two stated ends of the look-up table's range
(``softbot.studies.identify``). A square system that has no exact solution is reported as not converged.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
from scipy.optimize import least_squares

from softbot.analyses.equilibrium import Newton
from softbot.components import dea_block as blk
from softbot.errors import InputError
from softbot.models import single_block as sb
from softbot.results import Flag, dataset_attrs, header, json_ready
from softbot.studies.measurements import Measurements
from softbot.studies.sweep import PointStore

FITTABLE = tuple(k for k in blk.BLOCK_PARAMETERS if k not in ("D", "L", "lambda1"))
SQUARE_TOL_RAD = 1e-9  # an exactly determined system counts as solved when every residual is below this


@dataclass(frozen=True)
class Calibration:
    names: tuple[str, ...]
    start: dict[str, float]
    fitted: dict[str, float]
    stderr: dict[str, float]
    theta_model: np.ndarray  # rad, per row
    residual: np.ndarray  # rad, model − measured
    mape_percent: float
    max_abs_error_deg: float
    method: str
    converged: bool
    iterations: int
    message: str
    exactly_determined: bool = False  # n rows = k parameters: solved, no standard error follows

    @property
    def flags(self) -> tuple[Flag, ...]:
        out = []
        if not self.converged:
            out.append(Flag("not_converged", float(self.iterations), math.nan,
                            f"the fit did not converge: {self.message}"))
        bad = [k for k in self.names if not math.isfinite(self.stderr[k])]
        if bad and not self.exactly_determined:
            out.append(Flag("not_identifiable", float(len(bad)), 0.0,
                            f"the Jacobian is rank-deficient: {', '.join(bad)} not identifiable from these data"))
        return tuple(out)

    def to_json(self) -> dict[str, Any]:
        return {**header(self), **json_ready({
            "message": self.message, "n_points": len(self.residual), "start": self.start, "fitted": self.fitted,
            "stderr": self.stderr, "exactly_determined": self.exactly_determined,
            "mape_percent": self.mape_percent, "max_abs_error_deg": self.max_abs_error_deg,
        })}

    def to_dataset(self) -> Any:
        import xarray as xr

        ds = xr.Dataset(
            {"theta_model": ("row", self.theta_model, {"units": "rad"}),
             "residual": ("row", self.residual, {"units": "rad"})},
            coords={"parameter": ("parameter", list(self.names), {"units": ""})},
            attrs={**dataset_attrs(self), "fitted": json.dumps(self.fitted), "stderr": json.dumps(
                {k: (v if math.isfinite(v) else None) for k, v in self.stderr.items()})},
        )
        ds["row"] = ("row", np.arange(len(self.residual)), {"units": ""})
        return ds


def _row_values(meas: Measurements, fixed: dict[str, float], names: tuple[str, ...], x: jnp.ndarray,
                start: np.ndarray) -> dict[str, jnp.ndarray]:
    n = len(meas)
    vals: dict[str, jnp.ndarray] = {k: jnp.full(n, v) for k, v in fixed.items()}
    vals.update({k: jnp.asarray(v) for k, v in meas.extra.items()})
    vals.update({"D": jnp.asarray(meas.D), "L": jnp.asarray(meas.L), "lambda1": jnp.asarray(meas.lambda1)})
    for i, k in enumerate(names):
        vals[k] = jnp.full(n, x[i] * start[i])
    return vals


def make_predictor(meas: Measurements, fixed: dict[str, float], names: tuple[str, ...], start: np.ndarray):
    """θ_model(x) for every row, differentiable in x by implicit differentiation; and its Jacobian."""
    V = jnp.asarray(meas.voltage)
    W = jnp.asarray(meas.load)
    solver = Newton(max_iter=60)
    energy_grad = jax.grad(sb.energy)

    def params(x: jnp.ndarray) -> blk.BlockParams:
        vals = _row_values(meas, fixed, names, x, start)
        return jax.vmap(lambda d: blk.make_block(d))(vals)

    def solve(x: jnp.ndarray):
        p = params(x)
        return jax.vmap(lambda pp, v, w: solver.minimize(sb.energy, jnp.asarray(0.0), (v, w, pp)))(p, V, W)

    def predict(x: jnp.ndarray) -> jnp.ndarray:
        r = solve(jax.lax.stop_gradient(x))
        th = jax.lax.stop_gradient(r.x)
        p = params(x)
        g = jax.vmap(energy_grad)(th, V, W, p)
        H = jax.lax.stop_gradient(jax.vmap(jax.grad(energy_grad))(th, V, W, p))
        return th - g / H

    status = jax.jit(lambda x: (lambda r: (r.converged & r.stable))(solve(x)))
    return jax.jit(predict), jax.jit(jax.jacfwd(predict)), status


def calibrate(
    meas: Measurements,
    names: list[str],
    fixed: dict[str, float] | None = None,
    method: str = "lsq",
    seed: int = 0,
    bounds: tuple[float, float] = (0.5, 1.5),
    particles: int = 24,
    pso_iters: int = 60,
    store: PointStore | None = None,
) -> Calibration:
    """``store`` (``--method pso`` only): the swarm's state is kept there after every iteration, and a
    state it already holds (an interrupted run's) is continued from."""
    fixed = dict(fixed or {})
    for k in names:
        if k not in FITTABLE:
            raise InputError("--fit", f"cannot fit {k!r}; fittable: {', '.join(FITTABLE)}")
        if k in meas.extra:
            raise InputError("--fit", f"{k!r} is a column of the data; it cannot also be fitted")
    if len(set(names)) != len(names):
        raise InputError("--fit", "a parameter is named twice")
    if len(meas) < len(names):
        raise InputError("DATA", f"{len(meas)} rows cannot determine {len(names)} parameters")
    square = len(meas) == len(names)
    start = np.array([fixed.pop(k, blk.PAPER_DEFAULTS.get(k, np.nan)) for k in names], dtype=float)
    if np.any(~np.isfinite(start)) or np.any(start == 0):
        bad = [k for k, s in zip(names, start, strict=True) if not np.isfinite(s) or s == 0]
        raise InputError("--fit", f"{', '.join(bad)} has no non-zero starting value; give one with --set")
    tnames = tuple(names)
    predict, jac, status = make_predictor(meas, fixed, tnames, start)
    y = meas.theta

    def resid(x: np.ndarray) -> np.ndarray:
        return np.asarray(predict(jnp.asarray(x))) - y

    def jac_np(x: np.ndarray) -> np.ndarray:
        return np.asarray(jac(jnp.asarray(x)))

    x0 = np.ones(len(names))
    if method == "lsq":
        sol = least_squares(resid, x0, jac=jac_np, method="trf", x_scale="jac", xtol=1e-12, ftol=1e-14, gtol=1e-12)
        x, ok, nit, msg = sol.x, bool(sol.success), int(sol.nfev), str(sol.message)
    elif method == "pso":
        x, nit = _pso(lambda x: float(np.sum(resid(x) ** 2)), len(names), bounds, seed, particles, pso_iters, store)
        ok, msg = True, f"particle swarm: {particles} particles x {pso_iters} iterations, seed {seed}"
    else:
        raise InputError("--method", f"{method!r}; allowed: lsq, pso")
    if not bool(np.all(np.asarray(status(jnp.asarray(x))))):
        ok = False
        msg += "; some rows have no converged stable equilibrium at the optimum"
    r = resid(x)
    J = jac_np(x)
    n, k = J.shape
    if square:
        # exactly determined: solved, not fitted. No degrees of freedom are left to estimate the scatter.
        se = np.full(k, np.nan)
        msg += "; exactly determined (as many rows as parameters): no standard error follows"
        if np.max(np.abs(r)) > SQUARE_TOL_RAD:
            ok = False
            msg += f"; no exact solution found (largest residual {np.degrees(np.max(np.abs(r))):.3g} deg)"
        elif np.linalg.matrix_rank(J) < k:
            ok = False
            msg += "; the Jacobian is singular there: the solution is not locally unique"
    else:
        s2 = float(r @ r) / (n - k)
        try:
            cov = np.linalg.inv(J.T @ J) * s2
            se = np.sqrt(np.clip(np.diag(cov), 0, None)) * start
        except np.linalg.LinAlgError:
            se = np.full(k, np.inf)
    theta_model = r + y
    nz = np.abs(y) > 1e-12
    mape = float(np.mean(np.abs(r[nz] / y[nz])) * 100) if np.any(nz) else float("nan")
    return Calibration(
        names=tnames,
        start=dict(zip(names, start.tolist(), strict=True)),
        fitted=dict(zip(names, (x * start).tolist(), strict=True)),
        stderr=dict(zip(names, se.tolist(), strict=True)),
        theta_model=theta_model,
        residual=r,
        mape_percent=mape,
        max_abs_error_deg=float(np.degrees(np.max(np.abs(r)))),
        method=method,
        converged=ok,
        iterations=nit,
        message=msg,
        exactly_determined=square,
    )


@dataclass(frozen=True)
class Swarm:
    """A particle swarm's whole state after ``iteration`` iterations (0: just placed): what a resumed
    swarm continues from. The RNG's state is kept exactly, so the draws that follow are the same."""

    iteration: int
    pos: np.ndarray  # (particles, dim)
    vel: np.ndarray
    best: np.ndarray  # each particle's best position so far
    best_cost: np.ndarray  # (particles,)
    rng: dict[str, Any]  # numpy's PCG64 bit_generator.state

    def record(self) -> dict[str, Any]:
        """As a store's record: arrays of floats only (the RNG's 128-bit words in 32-bit pieces, exact)."""
        st = self.rng["state"]
        words = [float((int(v) >> (32 * k)) & 0xFFFFFFFF) for v in (st["state"], st["inc"]) for k in range(4)]
        words += [float(self.rng["has_uint32"]), float(self.rng["uinteger"])]
        return {"iteration": float(self.iteration), "pos": self.pos, "vel": self.vel, "best": self.best,
                "best_cost": self.best_cost, "rng": np.array(words)}

    @classmethod
    def from_record(cls, rec: dict[str, Any]) -> Swarm:
        w = [int(v) for v in np.asarray(rec["rng"])]
        state, inc = (sum(w[4 * j + k] << (32 * k) for k in range(4)) for j in (0, 1))
        rng = {"bit_generator": "PCG64", "state": {"state": state, "inc": inc}, "has_uint32": w[8], "uinteger": w[9]}
        pos, vel, best, cost = (np.array(rec[k], dtype=float) for k in ("pos", "vel", "best", "best_cost"))
        return cls(int(rec["iteration"]), pos, vel, best, cost, rng)


def kept_swarm(store: PointStore | None) -> Swarm | None:
    """The last swarm state a store holds (None for none)."""
    rec = store.done().get(0) if store is not None else None
    return Swarm.from_record(rec[0]) if rec is not None and rec[0] is not None else None


def _pso(f, dim: int, bounds: tuple[float, float], seed: int, n: int, iters: int,  # type: ignore[no-untyped-def]
         store: PointStore | None = None) -> tuple[np.ndarray, int]:
    """Global-best particle swarm (inertia 0.7, c1 = c2 = 1.5) on x ∈ [lo, hi]^dim; deterministic per seed.
    With a ``store``, the state after each iteration replaces the one kept before (one record, written
    whole or not at all), and a kept state is continued from."""
    rng = np.random.default_rng(seed)
    lo, hi = bounds
    s = kept_swarm(store)
    if s is not None:
        if s.pos.shape != (n, dim):
            raise InputError("--resume", f"the kept swarm has {s.pos.shape} particles x parameters, not {(n, dim)}")
        rng.bit_generator.state = s.rng
        pos, vel, best, best_cost, start = s.pos, s.vel, s.best.copy(), s.best_cost.copy(), s.iteration
    else:
        pos = rng.uniform(lo, hi, size=(n, dim))
        pos[0] = 1.0  # the starting values are one of the particles
        vel = rng.uniform(-(hi - lo), hi - lo, size=(n, dim)) * 0.1
        cost = np.array([f(p) for p in pos])
        best, best_cost, start = pos.copy(), cost.copy(), 0
        _keep_swarm(store, Swarm(0, pos, vel, best, best_cost, rng.bit_generator.state))
    g = int(np.argmin(best_cost))
    for it in range(start, iters):
        r1, r2 = rng.random((n, dim)), rng.random((n, dim))
        vel = 0.7 * vel + 1.5 * r1 * (best - pos) + 1.5 * r2 * (best[g] - pos)
        pos = np.clip(pos + vel, lo, hi)
        cost = np.array([f(p) for p in pos])
        better = cost < best_cost
        best[better], best_cost[better] = pos[better], cost[better]
        g = int(np.argmin(best_cost))
        _keep_swarm(store, Swarm(it + 1, pos, vel, best, best_cost, rng.bit_generator.state))
    return best[g], n * (iters + 1)


def _keep_swarm(store: PointStore | None, s: Swarm) -> None:
    if store is not None:
        store.keep({0: (s.record(), "")})
