"""Fitting named parameters of a robot file (a frame or a chain) to stated facts (``softbot fit``).

Any numeric field of a robot file (a ``[parameters]`` entry such as ``L_BD`` or any dotted path, as
``--set`` takes them) can be freed; targets are the robot kind's outputs (``softbot.studies.kinds.registry``,
the one list sweep and design use too), by their names or the names fit knew them by::

    frame      f1_hz ... fN_hz (f1...)  natural frequencies, frame FEM
               drive_force_n (drive_force), drive_stiffness, modal_mass
                                        the static drive: force for the file's stroke, force per unit
                                        stroke, and drive_stiffness / (2π f1)² (mode 1's mass referred
                                        to the drive's measure)
               f_rayleigh_hz, f_rayleigh_normal_hz, f_rayleigh_printed_hz (f_rayleigh...)
                                        the [rayleigh] reduced model
               peak_freq_vertex_hz, peak_speed_vertex_m_s (peak_freq, peak_speed)
                                        Eq. 17 speed over the file's sweep (the vertex of the parabola
                                        through the grid's peak)
    walker     speed_mm_s ... (walk.<name>)   the walking engine's gait outputs
    chain      theta<j>_deg, total_theta_deg, tip_x_mm ... (chain.theta<j>, chain.tip_x ...)
    gripper    grasp_force_n, touch_voltage_kv (chain.grasp_force, chain.touch_voltage)

Each output has its unit; the fit converts it to SI (an angle in rad, a speed in m/s), as it reads the
targets. Each target is ``name=value unit`` with an optional
uncertainty ``± sigma unit`` (or ``+- sigma``); without one, a target is taken as exact to the
precision it is written with (half a unit of its last digit: "22.79 Hz" → σ = 0.005 Hz).

The fit is weighted least squares (SciPy trust-region) in relative parameters x = p / p_start, on the
residuals r = (y(p) − target) / σ. The Jacobian is

* ``"fd"``: central differences of the outputs (step 1e-4 relative), for any output;
* ``"implicit"``: for the modes and static outputs, the exact derivatives of the generalised
  eigenvalue, dλ = φᵀ(dK − λ dM)φ (φ mass-normalised), and of the static stroke by the adjoint,
  d(gᵀK⁻¹p) = dgᵀu + wᵀdp − wᵀ dK u with w = K⁻¹g — on the derivatives of the assembled reduced
  matrices and vectors (which are linear in masses, stiffnesses and moduli, and are differenced
  centrally in geometry); the other outputs fall back to central differences.

Standard errors are sqrt(diag(Jᵀ J)⁻¹) of the weighted Jacobian (so they propagate the targets' σ),
scaled by sqrt(SSR/(m − n)) when there are more targets than parameters and that factor is above 1.
The identifiability report is the SVD of the weighted Jacobian in log-parameters (∂r/∂ln p): its rank
(singular values above 1e-5 of the largest — the static solves on stiff plate meshes carry ~1e-6
relative noise — and above 1e-3, i.e. a factor e along the combination moves the targets by more than
a thousandth of their σ), its condition number, the combinations of ln p that the targets fix (right
singular vectors with non-zero singular value) and those they leave free (null space). A parameter
with a component above 1e-3 in the free space has no finite standard error. Parameters that no target
sees at the start (zero Jacobian column) are held at their start value.

Every model evaluation (parameters -> outputs, parameters -> Jacobian columns) goes through a
``Memo`` keyed by the exact parameter values. Given a store (``--out``, ``--resume``), each one is kept
there as it is computed; a resumed fit replays the optimizer from the start, answering every evaluation
it finds in the memo, so it takes the same steps to the same result without computing one twice.

The fit's inputs (outputs, parameters, targets) are ``softbot.studies.engines.fit_inputs``, its derivatives and
identifiability report ``softbot.studies.engines.fit_jacobian``; each name stays importable from here.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from softbot.errors import InputError
from softbot.results import Flag, dataset_attrs, header, json_ready
from softbot.robotfile.document import with_values as with_values  # fit.with_values, as before the split
from softbot.studies.engines.fit_inputs import OutputInfo as OutputInfo
from softbot.studies.engines.fit_inputs import Parameter as Parameter
from softbot.studies.engines.fit_inputs import Target as Target
from softbot.studies.engines.fit_inputs import evaluate as evaluate
from softbot.studies.engines.fit_inputs import output_info as output_info
from softbot.studies.engines.fit_inputs import parameter as parameter
from softbot.studies.engines.fit_inputs import parse_target as parse_target
from softbot.studies.engines.fit_inputs import with_parameters as with_parameters
from softbot.studies.engines.fit_jacobian import FD_STEP as FD_STEP
from softbot.studies.engines.fit_jacobian import FREE_TOL as FREE_TOL
from softbot.studies.engines.fit_jacobian import RANK_ATOL as RANK_ATOL
from softbot.studies.engines.fit_jacobian import RANK_RTOL as RANK_RTOL
from softbot.studies.engines.fit_jacobian import identifiability as identifiability
from softbot.studies.engines.fit_jacobian import jacobian_fd as jacobian_fd
from softbot.studies.engines.fit_jacobian import jacobian_implicit as jacobian_implicit
from softbot.studies.engines.sweep import PointStore

if TYPE_CHECKING:
    import xarray as xr

BOUND = 100.0  # a fitted parameter stays within a factor 100 of its start value


# ------------------------------------------------------------------------------------------ the fit
@dataclass
class FitResult:
    names: list[str]
    paths: list[str]
    units: list[str]
    start: dict[str, float]
    fitted: dict[str, float]
    stderr: dict[str, float]  # inf where not identifiable
    residuals: dict[str, dict[str, float]]
    identifiable: dict[str, Any]
    jacobian: str
    converged: bool
    message: str
    nfev: int
    outputs: dict[str, float] = field(default_factory=dict)
    flags: tuple[Flag, ...] = ()

    @property
    def method(self) -> str:
        return f"weighted least squares (SciPy trust-region); Jacobian: {self.jacobian}"

    def to_json(self) -> dict[str, Any]:
        """The softbot.results protocol: method, converged, flags, then ``as_dict``'s members."""
        return json_ready({**header(self), **self.as_dict()})

    def to_dataset(self) -> xr.Dataset:
        """Fitted parameters (SI values in the fitted field's base unit) and the targets' residuals."""
        import xarray as xr

        ds = xr.Dataset(
            {
                "start": ("parameter", [self.start[n] for n in self.names]),
                "fitted": ("parameter", [self.fitted[n] for n in self.names]),
                "stderr": ("parameter", [self.stderr[n] for n in self.names]),
                "target": ("output", [v["target"] for v in self.residuals.values()]),
                "sigma": ("output", [v["sigma"] for v in self.residuals.values()]),
                "model": ("output", [v["model"] for v in self.residuals.values()]),
                "normalised_residual": ("output", [v["normalised"] for v in self.residuals.values()]),
            },
            coords={"parameter": list(self.names), "output": list(self.residuals),
                    "unit": ("parameter", [u or "" for u in self.units])},
            attrs={**dataset_attrs(self), "message": self.message, "evaluations": self.nfev},
        )
        for name in ("start", "fitted", "stderr"):
            ds[name].attrs["units"] = "see the unit coordinate (SI base units per parameter)"
        for name in ("target", "sigma", "model"):
            ds[name].attrs["units"] = "SI (per output)"
        ds["normalised_residual"].attrs["units"] = ""
        ds["parameter"].attrs["units"] = ""
        ds["output"].attrs["units"] = ""
        ds["unit"].attrs["units"] = ""
        return ds

    def as_dict(self) -> dict[str, Any]:
        return {
            "fitted": {n: {"value": self.fitted[n], "unit": u or "1", "field": p, "start": self.start[n]}
                       for n, p, u in zip(self.names, self.paths, self.units, strict=True)},
            "stderr": {n: (self.stderr[n] if math.isfinite(self.stderr[n]) else None) for n in self.names},
            "residuals": self.residuals,
            "identifiable": self.identifiable,
            "jacobian": self.jacobian,
            "converged": self.converged,
            "message": self.message,
            "evaluations": self.nfev,
        }


class Memo:
    """Model evaluations by the exact parameter values that gave them: ``kind`` ("outputs" or
    "jacobian"), the Jacobian's parameter columns and the full parameter vector (SI) make the key.
    With a store, each computed one is kept there at once (one record per evaluation, written whole or
    not at all), and those an interrupted run kept answer again without being computed."""

    KINDS = ("outputs", "jacobian")

    def __init__(self, store: PointStore | None = None):
        self.store = store
        self.known: dict[tuple[str, tuple[int, ...], bytes], np.ndarray] = {}
        self.kept: set[tuple[str, tuple[int, ...], bytes]] = set()
        self.replayed = 0  # answered from an earlier run's kept evaluations
        self.computed = 0
        done = store.done() if store is not None else {}
        for rec, _ in done.values():
            if rec is not None:
                key = self._key(self.KINDS[int(rec["kind"])], [int(c) for c in np.atleast_1d(rec["cols"])],
                                np.atleast_1d(rec["values"]))
                self.known[key] = np.asarray(rec["value"], dtype=float)
        self.kept = set(self.known)
        self._next = max(done, default=-1) + 1

    @staticmethod
    def _key(kind: str, cols: Sequence[int], values: np.ndarray) -> tuple[str, tuple[int, ...], bytes]:
        return kind, tuple(int(c) for c in cols), np.asarray(values, dtype=float).tobytes()

    def __len__(self) -> int:
        return len(self.known)

    def get(self, kind: str, cols: Sequence[int], values: np.ndarray, compute: Callable[[], np.ndarray]) -> np.ndarray:
        key = self._key(kind, cols, values)
        if key in self.known:
            if key in self.kept:
                self.kept.discard(key)  # replayed once; a later ask of the same values is this run's own
                self.replayed += 1
            return self.known[key]
        value = np.asarray(compute(), dtype=float)
        self.computed += 1
        self.known[key] = value
        if self.store is not None:
            rec = {"kind": float(self.KINDS.index(kind)), "cols": np.asarray(cols, dtype=float),
                   "values": np.asarray(values, dtype=float), "value": value}
            self.store.keep({self._next: (rec, "")})
            self._next += 1
        return value


def plain_status(status: int) -> str:
    """SciPy's least_squares status, in words a user reads (never its raw message)."""
    return {
        -1: "stopped: the solver was given an improper problem",
        0: "stopped: the evaluation limit (--max-evaluations) was reached before convergence",
        1: "converged (the gradient vanished)",
        2: "converged (the residual stopped decreasing)",
        3: "converged (the parameters stopped moving)",
        4: "converged (the residual and the parameters stopped changing)",
    }.get(status, f"stopped (solver status {status})")


def fit(doc: dict[str, Any], free: Sequence[str], targets: Sequence[Target],
        jacobian: str = "implicit", max_nfev: int = 50, memo: Memo | None = None) -> FitResult:
    """``memo``: where the model evaluations are looked up and kept (``Memo``; default one in memory)."""
    from scipy.optimize import least_squares

    params = _parameters(doc, free, targets, jacobian)
    names = [t.name for t in targets]
    tv = np.array([t.value for t in targets])
    ts = np.array([t.sigma for t in targets])
    p0 = np.array([p.value for p in params])
    jac_fn = jacobian_implicit if jacobian == "implicit" else jacobian_fd
    memo = memo if memo is not None else Memo()
    every = list(range(len(params)))
    outputs = _Outputs(doc, params, p0, names, memo)

    # parameters the targets do not see at the start are held there (a zero gradient gives the trust
    # region no direction, only noise) and reported as not identifiable
    J0 = memo.get("jacobian", every, p0, lambda: jac_fn(doc, params, p0, names)) / ts[:, None]
    moving = np.linalg.norm(J0, axis=0) > RANK_ATOL
    idx = np.nonzero(moving)[0]

    def full(xm: np.ndarray) -> np.ndarray:
        x = np.ones(len(params))
        x[idx] = xm
        return x

    def res(xm: np.ndarray) -> np.ndarray:
        y = outputs(full(xm))
        return (np.array([y[n] for n in names]) - tv) / ts

    def jac(xm: np.ndarray) -> np.ndarray:
        # d r / d x_j = (d y / d ln p_j) / x_j / σ  (x = p / p0)
        x = full(xm)
        sub = [params[i] for i in idx]
        Jl = memo.get("jacobian", idx.tolist(), p0 * x,
                      lambda: jac_fn(with_parameters(doc, params, p0 * x), sub, (p0 * x)[idx], names))
        return Jl / ts[:, None] / xm[None, :]

    # each parameter stays within a factor BOUND of its start (positive ones keep their sign)
    if idx.size:
        sol = least_squares(res, np.ones(idx.size), jac=jac, bounds=(1.0 / BOUND, BOUND), method="trf",
                            x_scale=1.0, xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=max_nfev)
        x, success, message = full(sol.x), bool(sol.success), plain_status(int(sol.status))
    else:
        x, success, message = np.ones(len(params)), False, "no free parameter changes any target"
    p = p0 * x
    y = outputs(x)
    Jl = memo.get("jacobian", every, p, lambda: jac_fn(doc, params, p, names)) / ts[:, None]  # weighted, per ln p
    ident = identifiability(Jl, free)
    stderr = _standard_errors(Jl, ident, (np.array([y[n] for n in names]) - tv) / ts, p, free)
    residuals = {
        t.name: {"target": t.value, "sigma": t.sigma, "model": y[t.name], "residual": y[t.name] - t.value,
                 "normalised": (y[t.name] - t.value) / t.sigma}
        for t in targets
    }
    flags, at_bound, unreached = _fit_flags(ident, free, idx, x, p, p0, targets, residuals)
    if unreached:  # identifiability is local to a solution; a point that misses a target is none
        ident = {**ident, "all": False, "reached": False,
                 "parameters": {nm: False for nm in ident["parameters"]}}
        stderr = {nm: math.inf for nm in stderr}
    else:
        ident = {**ident, "reached": True}
    if at_bound:
        message += "; stopped at the edge of the search range"
    if unreached:
        message += f"; {len(unreached)} target(s) not reached"
    return FitResult(
        names=list(free), paths=[pp.path for pp in params], units=[pp.unit for pp in params],
        start={nm: float(v) for nm, v in zip(free, p0, strict=True)},
        fitted={nm: float(v) for nm, v in zip(free, p, strict=True)},
        stderr=stderr, residuals=residuals, identifiable=ident,
        jacobian=("implicit (eigenvalue / adjoint derivatives on the assembly; other outputs: central "
                  "differences)" if jacobian == "implicit" else "central finite differences"),
        converged=success, message=message, nfev=outputs.count, outputs=dict(y), flags=flags,
    )


class _Outputs:
    """The model's targeted outputs at x = p / p0, each point computed once (``count``: how many), looked up
    in and kept in ``memo``; a model that fails at a point says where."""

    def __init__(self, doc: dict[str, Any], params: list[Any], p0: np.ndarray, names: list[str], memo: Memo) -> None:
        self.doc, self.params, self.p0, self.names, self.memo = doc, params, p0, names, memo
        self.cache: dict[bytes, dict[str, float]] = {}
        self.count = 0

    def _evaluate(self, x: np.ndarray) -> np.ndarray:
        p = self.p0 * x
        try:
            y = evaluate(with_parameters(self.doc, self.params, p), self.names)
        except InputError as exc:
            at = ", ".join(f"{pp.name} = {v:.6g}" for pp, v in zip(self.params, p, strict=True))
            raise InputError(
                "--free", f"the model fails at {at} ({exc.message}); the targets may be inconsistent, "
                "or narrow the search with --set / fewer free parameters"
            ) from None
        return np.array([y[n] for n in self.names])

    def __call__(self, x: np.ndarray) -> dict[str, float]:
        key = np.asarray(x, dtype=float).tobytes()
        if key not in self.cache:
            self.count += 1
            y = self.memo.get("outputs", list(range(len(self.params))), self.p0 * x, lambda: self._evaluate(x))
            self.cache[key] = {n: float(v) for n, v in zip(self.names, y, strict=True)}
        return self.cache[key]


def _parameters(doc: dict[str, Any], free: Sequence[str], targets: Sequence[Target], jacobian: str) -> list[Any]:
    """The free parameters, each once and not starting at 0; the targets, each once; the Jacobian's name."""
    if not free:
        raise InputError("--free", "name at least one parameter")
    if not targets:
        raise InputError("--target", "give at least one target")
    if jacobian not in ("fd", "implicit"):
        raise InputError("--jacobian", f"{jacobian!r}; use fd or implicit")
    params = [parameter(doc, n) for n in free]
    if len({p.path for p in params}) != len(params):
        raise InputError("--free", "the same field is named twice")
    for p in params:
        if p.value == 0:
            raise InputError(f"--free {p.name}", "starts at 0; fitting is relative to the start value")
    names = [t.name for t in targets]
    if len(set(names)) != len(names):
        raise InputError("--target", "the same output is targeted twice")
    return params


def _standard_errors(Jl: np.ndarray, ident: dict[str, Any], rr: np.ndarray, p: np.ndarray,
                     free: Sequence[str]) -> dict[str, float]:
    """Each parameter's standard error from the covariance of ln p on the identifiable subspace of the weighted
    Jacobian ``Jl`` (per ln p), scaled by the residuals ``rr`` where there are more targets than parameters;
    a parameter touching the null space: inf."""
    _, s, Vt = np.linalg.svd(Jl, full_matrices=True)
    r = ident["rank"]
    cov = (Vt[:r].T / s[:r] ** 2) @ Vt[:r] if r else np.zeros((len(p), len(p)))
    m, n = len(rr), len(p)
    scale = max(1.0, float(rr @ rr) / (m - n)) if m > n else 1.0
    se_ln = np.sqrt(np.maximum(np.diag(cov), 0.0) * scale)
    return {nm: float(abs(p[j]) * se_ln[j]) if ident["parameters"][nm] else math.inf for j, nm in enumerate(free)}


def _fit_flags(ident: dict[str, Any], free: Sequence[str], idx: np.ndarray, x: np.ndarray, p: np.ndarray,
               p0: np.ndarray, targets: Sequence[Target],
               residuals: dict[str, dict[str, float]]) -> tuple[tuple[Flag, ...], bool, list[Target]]:
    """The fit's flags (not identifiable, a parameter at its box, a target unreached), whether a parameter
    ended at its box, and the targets not reached."""
    flags: tuple[Flag, ...] = ()
    if not ident["all"]:
        flags = (Flag("not_identifiable", float(ident["rank"]), float(len(free)),
                      f"the targets fix {ident['rank']} of {len(free)} parameter combinations: the free ones "
                      "(identifiable.free) have no finite standard error"),)
    at_bound = False
    for j, nm in enumerate(free):  # a fit stopped by its box is not an interior optimum
        for edge, side in ((1.0 / BOUND, "lower"), (BOUND, "upper")):
            if idx.size and j in idx and abs(math.log(x[j] / edge)) < 1e-3:
                at_bound = True
                flags += (Flag("fit_at_bound", float(p[j]), float(p0[j] * edge),
                               f"{nm} ended at the {side} end of its search range (a factor {BOUND:g} from its "
                               "start): the box, not the targets, stopped it; the fitted value and its standard "
                               "error are not those of an interior optimum"),)
    unreached = [t for t in targets if not abs(residuals[t.name]["normalised"]) <= 1.0]
    for t in unreached:  # a residual beyond the target's stated uncertainty: the fit did not reach it
        rr_ = residuals[t.name]
        flags += (Flag("target_unreached", float(rr_["model"]), float(t.value),
                       f"the fit misses {t.name} by {abs(rr_['normalised']):.3g} sigma (model {rr_['model']:.6g}, "
                       f"target {t.value:.6g} +- {t.sigma:.3g}): the free parameters cannot reach it within their "
                       "search range; nothing fitted here is identified by it"),)
    return flags, at_bound, unreached
