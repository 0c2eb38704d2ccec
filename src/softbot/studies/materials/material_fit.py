"""Fitting a viscohyperelastic law to uniaxial tests, and predicting tests it never saw.

Least squares (SciPy trust region) in the model's unconstrained θ (``laws.elastomer_models``: every
parameter physical by construction), the Jacobian by forward-mode autodiff through the whole implicit
time integration (``laws.viscoelastic``: exact derivatives of each step by the implicit function
theorem). Residuals are (P_model − P_measured) / (range of the curve's stress): every curve counts
alike whatever its stress level, and the sum of squares per curve is n · nRMSE².

What is reported, and what it rests on:

* each parameter with its SI unit and standard error, s² (JᵀJ)⁻¹ with s² = SSR/(n − k) in θ, carried
  to the physical value by the delta method (dp/dθ). The residuals of digitised curves are correlated
  from row to row, so these errors assume more independent information than the data hold: read them
  as lower bounds, and the identifiability report as the sturdier statement;
* identifiability: the rank of J (singular values above 1e-8 of the largest), its condition number, and
  the pairs of parameters whose estimates correlate beyond |ρ| = 0.95;
* per curve R² = 1 − SS_res/SS_tot and nRMSE = RMSE / (max − min);
* AIC = n ln(SSR/n) + 2k and BIC = n ln(SSR/n) + k ln n on the weighted residuals, for choosing a model
  (the lower, the better; the same caveat on independence applies to both).

Flags: ``not_converged`` (the optimiser's own verdict), ``integration_not_converged`` (a Newton residual
above 1e-8 anywhere), ``integration_error`` (the answer moves by more than 1 % of a curve's stress range
when the time steps are quartered), ``not_identifiable`` (rank below the number of parameters), and in
``predict`` ``outside_fitted_stretch`` / ``outside_fitted_rate`` for histories beyond what was fitted.
"""

from __future__ import annotations

import math
import time as _time
import tomllib
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from softbot.errors import InputError
from softbot.laws import viscoelastic as ve
from softbot.laws.elastomer_models import NUMBER, PRESSURE, TIME, ModelSpec, parse_model
from softbot.results import Flag, dataset_attrs, header, json_ready
from softbot.studies.materials.material_data import Curve

SI_UNIT = {PRESSURE: "Pa", TIME: "s", NUMBER: ""}
RANK_RTOL = 1e-8
CORR_LIMIT = 0.95
SUBSTEPS = 1  # implicit steps between the rows of a test (the integration_error flag checks 4x)
INTEGRATION_TOL = 1e-2  # of a curve's stress range: quartering the steps must move the answer less
NEWTON_RES_TOL = 1e-8


# ------------------------------------------------------------------------------------------ batches
@dataclass(frozen=True)
class Batch:
    """Curves padded to one length (the last row repeated, dt = 0, masked out) for one vmapped solve."""

    t: np.ndarray  # (curves, rows) s
    lam: np.ndarray
    stress: np.ndarray  # Pa
    mask: np.ndarray  # bool
    scale: np.ndarray  # (curves,) the stress range of each curve, Pa

    @classmethod
    def of(cls, curves: Sequence[Curve]) -> Batch:
        n = max(len(c) for c in curves)

        def pad(a: np.ndarray) -> np.ndarray:
            return np.pad(a, (0, n - len(a)), mode="edge")

        mask = np.stack([np.arange(n) < len(c) for c in curves])
        scale = np.array([max(float(np.ptp(c.stress)), 1e-12) for c in curves])
        return cls(np.stack([pad(c.t) for c in curves]), np.stack([pad(c.lam) for c in curves]),
                   np.stack([pad(c.stress) for c in curves]), mask, scale)


@lru_cache(maxsize=64)
def _compiled(spec: ModelSpec, substeps: int, scheme: str) -> Any:
    """jit-compiled (stress, Newton residual) of a batch and (residuals, Jacobian in θ), one per model."""

    def stress(theta: jax.Array, t: jax.Array, lam: jax.Array) -> tuple[jax.Array, jax.Array]:
        law = spec.law(theta)
        P, _, res = jax.vmap(lambda a, b: ve.uniaxial_history(law, a, b, scheme, substeps))(t, lam)
        return P, res

    def residuals(theta: jax.Array, t: jax.Array, lam: jax.Array, y: jax.Array, mask: jax.Array,
                  scale: jax.Array) -> jax.Array:
        P, _ = stress(theta, t, lam)
        return jnp.where(mask, (P - y) / scale[:, None], 0.0).ravel()

    def value_and_jac(theta: jax.Array, *data: jax.Array) -> tuple[jax.Array, jax.Array]:
        J, r = jax.jacfwd(lambda th: (residuals(th, *data), residuals(th, *data)), has_aux=True)(theta)
        return r, J

    return jax.jit(stress), jax.jit(value_and_jac)


def model_stress(spec: ModelSpec, values: np.ndarray, curves: Sequence[Curve], substeps: int = SUBSTEPS,
                 scheme: str = "backward_euler") -> tuple[list[np.ndarray], float]:
    """Each curve's predicted nominal stress (Pa) at the physical ``values``; and the worst Newton residual."""
    theta = jnp.asarray([p.theta(float(v)) for p, v in zip(spec.params, values, strict=True)])
    return _stress_at(spec, theta, curves, substeps, scheme)


def _stress_at(spec: ModelSpec, theta: jax.Array, curves: Sequence[Curve], substeps: int = SUBSTEPS,
               scheme: str = "backward_euler") -> tuple[list[np.ndarray], float]:
    b = Batch.of(curves)
    f, _ = _compiled(spec, substeps, scheme)
    P, res = f(theta, jnp.asarray(b.t), jnp.asarray(b.lam))
    P = np.asarray(P)
    return [P[i, : len(c)] for i, c in enumerate(curves)], float(np.max(np.asarray(res)))


# ------------------------------------------------------------------------------------------ results
def curve_scores(curve: Curve, predicted: np.ndarray) -> dict[str, float]:
    e = predicted - curve.stress
    ss_tot = float(np.sum((curve.stress - curve.stress.mean()) ** 2))
    rmse = float(np.sqrt(np.mean(e**2)))
    return {"r2": 1.0 - float(np.sum(e**2)) / ss_tot if ss_tot > 0 else math.nan,
            "nrmse": rmse / max(float(np.ptp(curve.stress)), 1e-300), "rmse_pa": rmse}


@dataclass(frozen=True)
class MaterialFit:
    model: str
    names: tuple[str, ...]
    units: tuple[str, ...]  # SI
    values: np.ndarray
    stderr: np.ndarray  # inf where not identifiable
    curves: tuple[dict[str, Any], ...]  # per curve: file, name, n, r2, nrmse, stress_model (Pa)
    identifiability: dict[str, Any]
    ssr: float
    n: int
    aic: float
    bic: float
    converged: bool
    message: str
    nfev: int
    starts: int
    seconds: float
    fitted_range: dict[str, float]  # stretch and stretch-rate envelope of the fitted data
    flags: tuple[Flag, ...] = ()
    method: str = field(default="least squares (SciPy trf), autodiff Jacobian through backward-Euler integration")

    @property
    def k(self) -> int:
        return len(self.names)

    @property
    def mean_r2(self) -> float:
        return float(np.mean([c["r2"] for c in self.curves]))

    def parameters(self) -> dict[str, dict[str, Any]]:
        return {n: {"value": float(v), "unit": u, "stderr": float(s)}
                for n, u, v, s in zip(self.names, self.units, self.values, self.stderr, strict=True)}

    def to_json(self) -> dict[str, Any]:
        return {**header(self), **json_ready({
            "model": self.model, "message": self.message, "parameters": self.parameters(),
            "identifiability": self.identifiability,
            "curves": [{k: v for k, v in c.items() if k != "stress_model"} for c in self.curves],
            "mean_r2": self.mean_r2, "n_points": self.n, "n_parameters": self.k, "ssr": self.ssr,
            "aic": self.aic, "bic": self.bic, "evaluations": self.nfev, "starts": self.starts,
            "seconds": self.seconds, "fitted_range": self.fitted_range,
        })}

    def to_dataset(self) -> Any:
        import xarray as xr

        ds = xr.Dataset(
            {"value": ("parameter", self.values, {"units": "SI (see unit)"}),
             "stderr": ("parameter", self.stderr, {"units": "SI (see unit)"}),
             "unit": ("parameter", list(self.units), {"units": ""}),
             "r2": ("curve", [c["r2"] for c in self.curves], {"units": ""}),
             "nrmse": ("curve", [c["nrmse"] for c in self.curves], {"units": ""})},
            coords={"parameter": ("parameter", list(self.names), {"units": ""}),
                    "curve": ("curve", [c["file"] for c in self.curves], {"units": ""})},
            attrs={**dataset_attrs(self), "model": self.model, "aic": self.aic, "bic": self.bic},
        )
        return ds


# ---------------------------------------------------------------------------------------------- fit
def fit(curves: Sequence[Curve], model: str | ModelSpec, starts: int = 4, seed: int = 0, max_nfev: int = 300,
        substeps: int = SUBSTEPS) -> MaterialFit:
    """Fit ``model`` to ``curves`` from ``starts`` starting points (the first the model's default, the others
    spread about it, seeded): the best least-squares optimum is kept."""
    from scipy.optimize import least_squares

    if not curves:
        raise InputError("FILE", "give at least one test to fit")
    spec = model if isinstance(model, ModelSpec) else parse_model(model)
    b = Batch.of(curves)
    n = int(b.mask.sum())
    if n <= len(spec.params):
        raise InputError("FILE", f"{n} data rows cannot determine the {len(spec.params)} parameters of {spec.name}")
    if starts < 1:
        raise InputError("--starts", f"must be at least 1, got {starts}")
    _, vjac = _compiled(spec, substeps, "backward_euler")
    data = tuple(jnp.asarray(a) for a in (b.t, b.lam, b.stress, b.mask, b.scale))
    cache: dict[bytes, tuple[np.ndarray, np.ndarray]] = {}
    count = [0]

    def both(th: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        key = np.asarray(th, dtype=float).tobytes()
        if key not in cache:
            count[0] += 1
            r, J = vjac(jnp.asarray(th), *data)
            r, J = np.asarray(r), np.asarray(J)
            if not (np.all(np.isfinite(r)) and np.all(np.isfinite(J))):  # a step into a failed integration
                r, J = np.where(np.isfinite(r), r, 1e3), np.where(np.isfinite(J), J, 0.0)
            cache.clear()
            cache[key] = (r, J)
        return cache[key]

    stress_scale = float(np.max(np.abs(b.stress)))
    duration = float(np.max(b.t))
    rng = np.random.default_rng(seed)
    clock = _time.perf_counter()
    best = None
    for s in range(starts):
        v0 = spec.start(stress_scale, duration, rng if s else None)
        th0 = np.array([p.theta(v) for p, v in zip(spec.params, v0, strict=True)])
        sol = least_squares(lambda th: both(th)[0], th0, jac=lambda th: both(th)[1], method="trf",
                            x_scale="jac", xtol=1e-10, ftol=1e-12, gtol=1e-10, max_nfev=max_nfev)
        if best is None or sol.cost < best.cost:
            best = sol
    assert best is not None
    seconds = _time.perf_counter() - clock
    theta = best.x
    r, J = both(theta)
    spec_values = np.asarray(spec.values(jnp.asarray(theta)))
    k = len(theta)
    ssr = float(r @ r)
    ident, cov_theta = _identifiability(J, spec.names, ssr, n)
    dv = np.array([float(p.dvalue_dtheta(jnp.asarray(t))) for p, t in zip(spec.params, theta, strict=True)])
    se = np.sqrt(np.maximum(np.diag(cov_theta), 0.0)) * dv
    se = np.where(np.isfinite(np.diag(cov_theta)), se, np.inf)
    preds, newton = _stress_at(spec, jnp.asarray(theta), curves, substeps)
    fine, _ = _stress_at(spec, jnp.asarray(theta), curves, 4 * substeps)
    rows = []
    flags: list[Flag] = []
    for c, p, q in zip(curves, preds, fine, strict=True):
        rows.append({"file": Path(c.path).name, "name": c.name, "n": len(c), **curve_scores(c, p), "stress_model": p})
        moved = float(np.max(np.abs(p - q))) / max(float(np.ptp(c.stress)), 1e-300)
        if moved > INTEGRATION_TOL:
            flags.append(Flag("integration_error", moved, INTEGRATION_TOL,
                              f"{c.name}: quartering the time steps moves the fitted stress by {moved:.2%} of the "
                              "curve's range: the relaxation times are short against the rows' spacing"))
    flags += _solution_flags(spec, spec_values, newton, best, max_nfev, ident, stress_scale, duration)
    logl = n * math.log(max(ssr, 1e-300) / n)
    return MaterialFit(
        model=spec.name, names=spec.names, units=tuple(SI_UNIT[p.dimension] for p in spec.params),
        values=spec_values, stderr=se, curves=tuple(rows), identifiability=ident, ssr=ssr, n=n,
        aic=logl + 2 * k, bic=logl + k * math.log(n), converged=bool(best.success), message=str(best.message),
        nfev=count[0], starts=starts, seconds=seconds, fitted_range=fitted_range(curves), flags=tuple(flags))


def _solution_flags(spec: ModelSpec, spec_values: np.ndarray, newton: float, best: Any, max_nfev: int,
                    ident: dict[str, Any], stress_scale: float, duration: float) -> list[Flag]:
    """What the optimum says of itself: a viscous step's Newton solve not converged, the fit not converged,
    a parameter driven to its bound, parameter combinations the data do not fix."""
    out: list[Flag] = []
    k = len(spec.params)
    if newton > NEWTON_RES_TOL:
        out.append(Flag("integration_not_converged", newton, NEWTON_RES_TOL,
                          "a step's Newton solve of the viscous flow did not converge at the fitted parameters"))
    if not best.success:
        out.append(Flag("not_converged", float(best.nfev), float(max_nfev), f"the fit did not converge: "
                                                                                f"{best.message}"))
    scale = {PRESSURE: stress_scale, TIME: duration, NUMBER: 1.0}
    for prm, v in zip(spec.params, spec_values, strict=True):
        if not prm.free and v - prm.offset < 1e-9 * scale[prm.dimension]:
            out.append(Flag("parameter_vanished", float(v), prm.offset,
                              f"the fit drove {prm.name} to its bound {prm.offset:g}: the data do not want that term; "
                              "a smaller model describes them as well"))
    if ident["rank"] < k:
        out.append(Flag("not_identifiable", float(ident["rank"]), float(k),
                          f"the data fix {ident['rank']} of {k} parameter combinations: those touching the others "
                          "have no finite standard error"))
    return out


def _identifiability(J: np.ndarray, names: Sequence[str], ssr: float, n: int) -> tuple[dict[str, Any], np.ndarray]:
    k = J.shape[1]
    _, s, Vt = np.linalg.svd(J, full_matrices=False)
    rank = int(np.sum(s > RANK_RTOL * s[0])) if s.size and s[0] > 0 else 0
    s2 = ssr / max(n - k, 1)
    cov = (Vt[:rank].T / s[:rank] ** 2) @ Vt[:rank] * s2
    null = Vt[rank:]
    touched = np.linalg.norm(null, axis=0) > 1e-6 if null.size else np.zeros(k, bool)
    diag = np.where(touched, np.inf, np.diag(cov))
    cov = cov.copy()
    np.fill_diagonal(cov, diag)
    sd = np.sqrt(np.where(np.isfinite(diag), np.maximum(diag, 1e-300), np.nan))
    corr = cov / np.outer(sd, sd)
    pairs = [{"a": names[i], "b": names[j], "rho": float(corr[i, j])}
             for i in range(k) for j in range(i + 1, k)
             if np.isfinite(corr[i, j]) and abs(corr[i, j]) > CORR_LIMIT]
    pairs.sort(key=lambda p: -abs(p["rho"]))
    return {"rank": rank, "n_parameters": k, "condition": float(s[0] / s[rank - 1]) if rank else None,
            "singular_values": s.tolist(), "correlated_pairs": pairs, "correlation_limit": CORR_LIMIT}, cov


def fitted_range(curves: Sequence[Curve]) -> dict[str, float]:
    rates = [np.abs(np.diff(c.lam)) / np.maximum(np.diff(c.t), 1e-300) for c in curves]
    typical = [float(np.median(r[np.isfinite(r) & (r > 0)])) for r in rates]
    return {"stretch_min": float(min(c.lam.min() for c in curves)),
            "stretch_max": float(max(c.lam.max() for c in curves)),
            "rate_min_per_s": min(typical), "rate_max_per_s": max(typical)}


# ------------------------------------------------------------------------------------------ predict
@dataclass(frozen=True)
class Prediction:
    model: str
    curves: tuple[dict[str, Any], ...]  # file, r2, nrmse, stress_predicted (in the file's units)
    flags: tuple[Flag, ...]
    converged: bool = True
    method: str = "forward integration of the fitted law (backward Euler), the measured stretch history imposed"

    def to_json(self) -> dict[str, Any]:
        return {**header(self), **json_ready({"model": self.model, "curves": list(self.curves)})}

    def to_dataset(self) -> Any:
        import xarray as xr

        return xr.Dataset({"r2": ("curve", [c["r2"] for c in self.curves], {"units": ""}),
                           "nrmse": ("curve", [c["nrmse"] for c in self.curves], {"units": ""})},
                          coords={"curve": ("curve", [c["file"] for c in self.curves], {"units": ""})},
                          attrs={**dataset_attrs(self), "model": self.model})


def predict(spec: ModelSpec, values: np.ndarray, curves: Sequence[Curve], envelope: dict[str, float] | None = None,
            substeps: int = SUBSTEPS) -> Prediction:
    if not curves:
        raise InputError("FILE", "give at least one test to predict")
    preds, newton = model_stress(spec, values, curves, substeps)
    rows = []
    flags: list[Flag] = []
    for c, p in zip(curves, preds, strict=True):
        rows.append({"file": Path(c.path).name, **curve_scores(c, p), "stress_unit": c.stress_unit,
                     "stress_predicted": p / c.stress_factor})
    if newton > NEWTON_RES_TOL:
        flags.append(Flag("integration_not_converged", newton, NEWTON_RES_TOL,
                          "a step's Newton solve of the viscous flow did not converge"))
    if envelope:
        here = fitted_range(curves)
        if here["stretch_max"] > envelope["stretch_max"] * (1 + 1e-9):
            flags.append(Flag("outside_fitted_stretch", here["stretch_max"], envelope["stretch_max"],
                              f"stretch up to {here['stretch_max']:.4g}, beyond the {envelope['stretch_max']:.4g} the "
                              "law was fitted to: an extrapolation"))
        lo, hi = envelope["rate_min_per_s"], envelope["rate_max_per_s"]
        for key, lim, side in (("rate_max_per_s", hi, "above"), ("rate_min_per_s", lo, "below")):
            v = here[key]
            if (v > lim * 1.05) if side == "above" else (v < lim / 1.05):
                flags.append(Flag("outside_fitted_rate", v, lim,
                                  f"typical stretch rate {v:.3g} /s, {side} the fitted {lo:.3g}-{hi:.3g} /s"))
    return Prediction(spec.name, tuple(rows), tuple(flags))


# -------------------------------------------------------------------------------------- PARAMS.toml
def params_toml(result: MaterialFit, name: str, sources: Sequence[Curve]) -> str:
    """A materials entry (softbot/data/materials style: quantities with units, a source) of the fit."""
    def q(v: float, u: str) -> str:
        return f'"{float(v)!r} {u}"' if u else repr(float(v))

    files = ", ".join(Path(c.path).name for c in sources)
    units = "; ".join(sorted({c.units_from for c in sources}))
    lines = [f"[{name}]", 'kind = "elastomer"', 'law = "viscohyperelastic"', f'model = "{result.model}"',
             f'source = "softbot material fit of {files} (units: {units}); mean R2 {result.mean_r2:.4f}"']
    lines.append(f"[{name}.parameters]")
    lines += [f'"{n}" = {q(v, u)}' for n, u, v in zip(result.names, result.units, result.values, strict=True)]
    lines.append(f"[{name}.stderr]")
    lines += [f'"{n}" = {q(s, u) if math.isfinite(s) else chr(34) + "inf" + chr(34)}'
              for n, u, s in zip(result.names, result.units, result.stderr, strict=True)]
    fr = result.fitted_range
    lines.append(f"[{name}.fitted_range]")
    lines += [f"stretch_min = {float(fr['stretch_min'])!r}", f"stretch_max = {float(fr['stretch_max'])!r}",
              f'rate_min = "{float(fr["rate_min_per_s"])!r} 1/s"', f'rate_max = "{float(fr["rate_max_per_s"])!r} 1/s"']
    return "\n".join(lines) + "\n"


@dataclass(frozen=True)
class FittedLaw:
    name: str
    spec: ModelSpec
    values: np.ndarray  # SI
    envelope: dict[str, float]
    source: str

    def law(self) -> ve.ViscoHyperelastic:
        return self.spec.build(jnp.asarray(self.values))


def load_params(path: str | Path, field: str = "PARAMS.toml") -> FittedLaw:
    """Read a ``PARAMS.toml`` written by ``softbot material fit`` (one entry); refusals name the field."""
    from softbot.units import parse_quantity

    p = Path(path)
    if not p.is_file():
        raise InputError(field, f"no such file {str(p)!r}")
    try:
        doc = tomllib.loads(p.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise InputError(p.name, f"not a valid TOML file ({exc})") from None
    entries = [k for k, v in doc.items() if isinstance(v, dict)]
    if len(entries) != 1:
        raise InputError(p.name, f"must hold exactly one material entry, found {len(entries)}")
    name = entries[0]
    e = doc[name]
    if e.get("law") != "viscohyperelastic" or "model" not in e or "parameters" not in e:
        raise InputError(f"{p.name}: {name}", 'needs law = "viscohyperelastic", model and [parameters] '
                                              "(as softbot material fit writes them)")
    spec = parse_model(str(e["model"]), f"{p.name}: {name}.model")
    given = e["parameters"]
    vals = []
    for prm in spec.params:
        if prm.name not in given:
            raise InputError(f"{p.name}: {name}.parameters", f"missing {prm.name!r} (model {spec.name})")
        v = parse_quantity(given[prm.name], prm.dimension, f"{p.name}: {name}.parameters.{prm.name}")
        # a free parameter (an Ogden exponent) takes either sign, as the fit does (it writes -0.27 for VHB's
        # slow tests), but not 0, where the Ogden term 2a/α² (Σ λ^α − 3) has no limit the law evaluates
        if prm.free and v == 0:
            raise InputError(f"{p.name}: {name}.parameters.{prm.name}", "must be nonzero (either sign), got 0")
        if not prm.free and (v < prm.offset or (v == prm.offset and prm.dimension == TIME)):
            raise InputError(f"{p.name}: {name}.parameters.{prm.name}", f"must be > {prm.offset:g}, got {v:g}")
        vals.append(v)
    extra = sorted(set(given) - set(spec.names))
    if extra:
        raise InputError(f"{p.name}: {name}.parameters", f"unknown {', '.join(extra)} for model {spec.name}")
    fr = e.get("fitted_range", {})
    env = {}
    if fr:
        try:
            env = {"stretch_min": float(fr["stretch_min"]), "stretch_max": float(fr["stretch_max"]),
                   "rate_min_per_s": parse_quantity(fr["rate_min"], "frequency", f"{name}.fitted_range.rate_min"),
                   "rate_max_per_s": parse_quantity(fr["rate_max"], "frequency", f"{name}.fitted_range.rate_max")}
        except (KeyError, TypeError, ValueError):
            raise InputError(f"{p.name}: {name}.fitted_range", "needs stretch_min, stretch_max, rate_min, rate_max") \
                from None
    return FittedLaw(name, spec, np.array(vals), env, str(e.get("source", "")))


def search(curves: Sequence[Curve], models: Sequence[str], starts: int = 3, seed: int = 0,
           progress: Any = None) -> list[MaterialFit]:
    """Fit each model; the list sorted by BIC (best first)."""
    out = []
    for m in models:
        out.append(fit(curves, m, starts=starts, seed=seed))
        if progress is not None:
            progress(m)
    return sorted(out, key=lambda r: r.bic)
