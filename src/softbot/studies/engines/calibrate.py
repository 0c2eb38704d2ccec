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
(``softbot.studies.papers.identify``). A square system that has no exact solution is reported as not converged.

The validity envelope (``data/validity/blocks.toml``): every block the rows describe (their D, L, lambda1
and extra columns, with the other parameters at their given or default values and the fitted ones at
their starting values) is checked as ``softbot block`` checks its inputs
(``robotfile.block_inputs.check_values``): an impossible one is refused (``InputError`` naming the row).
The answer then carries a ``Flag`` for each validity bound the data or the fit cross (``envelope_flags``):
measured voltages and loads beyond the calibrated ones, measured angles that strain the rods past NiTi's
linear range, geometry beyond the look-up table's (with the
fitted parameters in place: a fitted stretch or cap length counts), the fitted parameters describing no
real block (``fitted_impossible``), and a particle-swarm parameter that ended at the end of its search
range (``fit_at_bound``: not an interior optimum). Least squares is unbounded, so no bound can stop it.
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

from softbot import validity
from softbot.analyses.equilibrium import Newton
from softbot.components import dea_block as blk
from softbot.components.block_defaults import envelope_inputs
from softbot.errors import InputError
from softbot.models import single_block as sb
from softbot.results import Flag, dataset_attrs, header, json_ready
from softbot.robotfile.block_inputs import check_values
from softbot.studies.engines.sweep import PointStore
from softbot.studies.materials.measurements import Measurements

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
    envelope: tuple[Flag, ...] = ()  # the data and the fit against the validity envelope (envelope_flags)

    @property
    def flags(self) -> tuple[Flag, ...]:
        out = list(self.envelope)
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
    start, fixed = check_request(meas, names, fixed)
    square = len(meas) == len(names)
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
        from softbot.studies.engines.fit import plain_status

        x, ok, nit, msg = sol.x, bool(sol.success), int(sol.nfev), plain_status(int(sol.status))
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
    se, solved, said = _standard_errors(r, J, start, square)
    ok, msg = ok and solved, msg + said
    theta_model = r + y
    nz = np.abs(y) > 1e-12
    mape = float(np.mean(np.abs(r[nz] / y[nz])) * 100) if np.any(nz) else float("nan")
    fitted = dict(zip(names, (x * start).tolist(), strict=True))
    envelope = envelope_flags(meas, fixed, fitted)
    if method == "pso":
        envelope += search_bound_flags(tnames, start, np.asarray(x, dtype=float), bounds)
    return Calibration(
        names=tnames,
        start=dict(zip(names, start.tolist(), strict=True)),
        fitted=fitted,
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
        envelope=envelope,
    )


def _standard_errors(r: np.ndarray, J: np.ndarray, start: np.ndarray, square: bool) -> tuple[np.ndarray, bool, str]:
    """The fitted parameters' standard errors from the residuals ``r`` and Jacobian ``J`` at the optimum
    (relative parameters, scaled by ``start``); whether an exactly determined system was solved (a fit is);
    and what the message adds."""
    n, k = J.shape
    if not square:
        s2 = float(r @ r) / (n - k)
        try:
            cov = np.linalg.inv(J.T @ J) * s2
            return np.sqrt(np.clip(np.diag(cov), 0, None)) * start, True, ""
        except np.linalg.LinAlgError:
            return np.full(k, np.inf), True, ""
    # exactly determined: solved, not fitted. No degrees of freedom are left to estimate the scatter.
    msg = "; exactly determined (as many rows as parameters): no standard error follows"
    if np.max(np.abs(r)) > SQUARE_TOL_RAD:
        return np.full(k, np.nan), False, msg + (f"; no exact solution found (largest residual "
                                                 f"{np.degrees(np.max(np.abs(r))):.3g} deg)")
    if np.linalg.matrix_rank(J) < k:
        return np.full(k, np.nan), False, msg + "; the Jacobian is singular there: the solution is not locally unique"
    return np.full(k, np.nan), True, msg


def check_request(meas: Measurements, names: list[str], fixed: dict[str, float] | None = None,
                  ) -> tuple[np.ndarray, dict[str, float]]:
    """Refuse (``InputError``) a calibration that cannot be made, before any compute (and before a
    store is claimed): unknown or repeated names, fewer rows than parameters, no starting value, or a
    row whose block is impossible (``check_values``: the refusals of ``softbot block``, the field
    named ``DATA: row i, NAME``). Returns the starting values of ``names`` and the parameters held."""
    fixed = dict(fixed or {})
    for k in names:
        if k not in FITTABLE:
            raise InputError("--fit", f"cannot fit {k!r}; fittable: {', '.join(FITTABLE)}")
        if k in meas.extra:
            raise InputError("--fit", f"{k!r} is a column of the data; it cannot also be fitted")
    if len(set(names)) != len(names):
        raise InputError("--fit", "a parameter is named twice")
    if len(meas) < len(names):
        raise InputError(meas.source, f"{len(meas)} rows cannot determine {len(names)} parameters")
    start = np.array([fixed.pop(k, blk.PAPER_DEFAULTS.get(k, np.nan)) for k in names], dtype=float)
    if np.any(~np.isfinite(start)) or np.any(start == 0):
        bad = [k for k, s in zip(names, start, strict=True) if not np.isfinite(s) or s == 0]
        raise InputError("--fit", f"{', '.join(bad)} has no non-zero starting value; give one with --set")
    _check_rows(meas, {**fixed, **dict(zip(names, start.tolist(), strict=True))})
    return start, fixed


def _check_rows(meas: Measurements, params: dict[str, float]) -> tuple[list[dict[str, float]], np.ndarray]:
    """Each distinct row block over ``params`` refused as ``softbot block`` refuses its inputs, the first
    offending row named (``DATA: row i, NAME``); returns the blocks and, per row, its block's index."""
    blocks, first, inverse = meas.row_blocks(params)
    for i in np.argsort(first):
        check_values(blocks[i], where=f"{meas.source}: row {int(first[i]) + 2}, ")
    return blocks, inverse


# the block parameters each envelope quantity of a block is computed from (robotfile.block_inputs)
_FROM = {"rod_diameter": ("D",), "free_length": ("L",), "film_thickness": ("t0",),
         "block_mass": ("block_mass",), "lambda1": ("lambda1",), "lambda2": ("lambda2", "stretch_product"),
         "slenderness": ("L", "D"), "cap_fraction": ("L", "L_rigid")}


def envelope_flags(meas: Measurements, fixed: dict[str, float], fitted: dict[str, float]) -> tuple[Flag, ...]:
    """The data and the fit against the blocks' validity envelope: one ``Flag`` per validity bound
    crossed by the measured voltages, loads and bending strains (of the measured angles) or by the
    rows' geometry, its value the worst one (the largest measured voltage, say), its reason the envelope's,
    prefixed with how many rows cross it and which is the worst. The geometry is each row's block with
    the ``fitted`` parameters in place; fitted parameters that make a block impossible give one
    ``fitted_impossible`` flag (a fit is an answer, so it is flagged, not refused), and the geometry is
    then checked at the parameters held instead."""
    flags: list[Flag] = []
    at = f" (at the fitted {', '.join(fitted)})" if fitted else ""
    measured = {"voltage": meas.voltage, "payload": meas.load,
                "niti_strain": validity.niti_bending_strain(meas.D, meas.theta, meas.L)}  # of the measured angles
    for f in validity.BLOCKS.check(measured):
        flags.append(_rows_flag(f, meas, measured[_quantity(f)], "measured "))
    try:
        blocks, inverse = _check_rows(meas, {**fixed, **fitted})
    except InputError as exc:
        name = exc.field.rsplit(", ", 1)[-1]
        flags.append(Flag("fitted_impossible", float(fitted.get(name, math.nan)), math.nan,
                          f"the fitted parameters describe no real block{at}: {exc.field}: {exc.message}"))
        blocks, _, inverse = meas.row_blocks(fixed)  # the geometry at the parameters held
        fitted = {}
    inputs = [envelope_inputs(b) for b in blocks]
    # cap_bore is only the limit of an impossible bound, checked per block by check_values above
    values = {q: np.array([x[q] for x in inputs])[inverse] for q in inputs[0] if q != "cap_bore"}
    for f in validity.BLOCKS.check(values):
        q = _quantity(f)
        by_fit = [k for k in _FROM.get(q, ()) if k in fitted]
        flags.append(_rows_flag(f, meas, values[q], f"with the fitted {', '.join(by_fit)}, " if by_fit else ""))
    return tuple(flags)


def _quantity(f: Flag) -> str:
    return next(b.quantity.name for b in validity.bounds("blocks") if b.name == f.name)


def _rows_flag(f: Flag, meas: Measurements, xs: np.ndarray, what: str) -> Flag:
    """``f`` with its reason saying how many of the rows cross its bound and which row is the worst."""
    bound = next(b for b in validity.bounds("blocks") if b.name == f.name)
    xs = np.asarray(xs, dtype=float)
    k = sum(bound.crossed(float(x), f.limit) for x in xs)
    worst = int(np.flatnonzero(xs == f.value)[0]) + 2
    return Flag(f.name, f.value, f.limit,
                f"{what}in {k} of {len(xs)} rows of {meas.source} (the worst: row {worst}): {f.reason}")


def search_bound_flags(names: tuple[str, ...], start: np.ndarray, x: np.ndarray,
                       bounds: tuple[float, float]) -> tuple[Flag, ...]:
    """A ``fit_at_bound`` flag for each parameter the particle swarm left at an end of its search range
    ``bounds`` (x = p / p_start): the best value found there is not an interior optimum, the least-squares
    optimum may lie beyond it."""
    lo, hi = bounds
    tol = 1e-9 * (hi - lo)
    out = []
    for k, s, xi in zip(names, start, x, strict=True):
        for end, side in ((lo, "lower"), (hi, "upper")):
            if abs(xi - end) <= tol:
                out.append(Flag("fit_at_bound", float(xi * s), float(end * s),
                                f"{k} = {xi * s:.6g} ended at the {side} end of the particle swarm's search range "
                                f"({lo:g} to {hi:g} times its start {s:.6g}): not an interior optimum, the best fit "
                                f"may lie beyond it; start {k} nearer with --set, or fit it by least squares"))
    return tuple(out)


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
        pos[0] = np.clip(1.0, lo, hi)  # the starting values are one of the particles (within the range)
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
