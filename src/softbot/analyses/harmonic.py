"""Static and steady-state harmonic response of an assembled frame, and locomotion speed v = δx·f.

Harmonic forcing ``F(t) = Re(F̂ e^{iωt})`` gives ``Z(ω) û = F̂`` with the dynamic stiffness

    Z(ω) = K + i K_loss + i ω Σ_j c_j(f) P_j − ω² M

where K_loss = Σ η_e K_e holds each member's structural loss factor and P_j, c_j(f) are the
Kelvin–Voigt dashpots (softbot.laws.damping). Two solvers, passed by name:

* ``"modal"`` (default): a Ritz basis of the lowest undamped modes plus the static responses to the
  load and to each dashpot pattern, made M-orthonormal; the small complex system is solved for all
  frequencies at once with JAX (jit + vmap). Exact at ω = 0 (the static vectors are in the basis) and
  couples the non-proportional damping fully inside the basis.
* ``"direct"``: a sparse LU (SciPy) of the full Z(ω) at every frequency — the reference.

``static(model, f)`` solves K u = f. ``square_wave(...)`` builds the steady response to an on/off
(0 → F → 0) square wave from its odd harmonics, ``F(t) = F/2 + (2F/π) Σ_k odd sin(kωt)/k``, and returns
the peak-to-peak displacement over one period. ``locomotion(...)`` turns a response into the paper's
speed v = δx·f (Eq. 17), with the drive amplitude set so that the static δx equals a given stroke.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import TYPE_CHECKING, Any

import jax
import jax.numpy as jnp
import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from softbot.analyses.modes import MechanismError, modes
from softbot.errors import InputError
from softbot.models.frame import FrameModel
from softbot.results import Flag, dataset_attrs, header, json_ready

if TYPE_CHECKING:
    import xarray as xr


# Displacement DOFs are (x, y, rotation) per node: their SI units, for the datasets.
DOF_UNITS = "m, m, rad per node"


@dataclass(frozen=True)
class Static:
    """K u = f (a ``softbot.results.Result``)."""

    u: np.ndarray  # all DOFs
    method: str
    residual: float
    flags: tuple[Flag, ...] = ()

    @property
    def converged(self) -> bool:
        return bool(self.residual <= 1e-6)  # ``static`` refuses a worse solve

    def to_json(self) -> dict[str, Any]:
        return {**header(self), "u": json_ready(self.u), "residual": self.residual}

    def to_dataset(self) -> xr.Dataset:
        import xarray as xr

        return xr.Dataset({"u": ("dof", np.asarray(self.u), {"units": DOF_UNITS}),
                           "residual": ((), self.residual, {"units": ""})}, attrs=dataset_attrs(self))


@dataclass(frozen=True)
class FrequencyResponse:
    """Complex steady amplitudes at each frequency (a ``softbot.results.Result``)."""

    freq_hz: np.ndarray  # (n_f,)
    u: np.ndarray  # (n_f, n_dof) complex amplitudes over all DOFs
    method: str
    n_basis: int | None = None
    flags: tuple[Flag, ...] = ()
    converged: bool = True  # a linear solve per frequency (no iteration)

    def to_json(self) -> dict[str, Any]:
        u = np.asarray(self.u)
        return {**header(self), "freq_hz": json_ready(self.freq_hz), "u_real": json_ready(u.real),
                "u_imag": json_ready(u.imag), "n_basis": self.n_basis}

    def to_dataset(self) -> xr.Dataset:
        import xarray as xr

        u = np.asarray(self.u)
        return xr.Dataset(
            {"u_real": (("frequency", "dof"), u.real, {"units": DOF_UNITS}),
             "u_imag": (("frequency", "dof"), u.imag, {"units": DOF_UNITS})},
            coords={"frequency": ("frequency", np.asarray(self.freq_hz), {"units": "Hz"})},
            attrs=dataset_attrs(self),
        )


def static(model: FrameModel, f: np.ndarray) -> Static:
    """K u = f on the independent DOFs (sparse Cholesky-free LU; mechanism -> MechanismError)."""
    fr = model.reduce_load(np.asarray(f, dtype=float))
    try:
        c = sla.cho_factor(model.Kr)
    except np.linalg.LinAlgError:
        raise MechanismError(
            "supports", "the frame is a mechanism (K is singular); add supports or springs"
        ) from None
    q = sla.cho_solve(c, fr)
    res = float(np.linalg.norm(model.Kr @ q - fr)) / max(float(np.linalg.norm(fr)), 1e-300)
    if not np.isfinite(res) or res > 1e-6:
        raise MechanismError(
            "supports", f"the static solve is ill-posed (residual {res:.2g}); check supports"
        )
    return Static(u=model.expand(q), method="dense Cholesky (scipy.linalg.cho_factor)", residual=res)


def _dashpot_coefficients(model: FrameModel, f_hz: np.ndarray) -> np.ndarray:
    if not model.dashpots:
        return np.zeros((len(f_hz), 0))
    return np.stack([dp.coefficient(f_hz) for dp in model.dashpots], axis=1)


def frequency_response(
    model: FrameModel, freq_hz: np.ndarray, f: np.ndarray, method: str = "modal", n_modes: int = 20
) -> FrequencyResponse:
    """Complex displacement amplitudes at every frequency for force amplitudes ``f`` (all DOFs)."""
    freq = np.asarray(freq_hz, dtype=float).ravel()
    if freq.size == 0:
        raise InputError("--freq", "the frequency range is empty")
    if np.any(freq < 0) or not np.all(np.isfinite(freq)):
        raise InputError("--freq", "frequencies must be finite and not negative")
    fr = model.reduce_load(np.asarray(f, dtype=float))
    with np.errstate(divide="ignore", invalid="ignore"):
        cf = _dashpot_coefficients(model, freq)
    if not np.all(np.isfinite(cf)):
        bad = float(freq[np.where(~np.isfinite(cf))[0][0]])
        raise InputError(
            "--freq", f"{bad:g} Hz: a dashpot's coefficient is not finite there (τ = A f^-B at 0 Hz)"
        )
    if method == "modal":
        basis = ritz_basis(model, fr, n_modes)
        q = _sweep_reduced(basis, model, fr, freq, cf)
        return FrequencyResponse(
            freq, model.expand(q), f"modal: Ritz basis of {basis.shape[1]} vectors (JAX)", basis.shape[1]
        )
    if method == "direct":
        K = sp.csc_matrix(model.Kr)
        KL = sp.csc_matrix(model.Klr)
        M = sp.csc_matrix(model.Mr)
        P = [sp.csc_matrix(p) for p in model.Pr]
        out = np.empty((freq.size, model.n_free), dtype=complex)
        for i, fi in enumerate(freq):
            w = 2 * np.pi * fi
            Z = K + 1j * KL - w**2 * M
            for j, p in enumerate(P):
                Z = Z + 1j * w * cf[i, j] * p
            out[i] = spla.splu(sp.csc_matrix(Z)).solve(fr.astype(complex))
        return FrequencyResponse(freq, model.expand(out), "direct: sparse LU per frequency (SciPy)")
    raise InputError("method", f"{method!r}; use modal or direct")


def ritz_basis(model: FrameModel, fr: np.ndarray, n_modes: int) -> np.ndarray:
    """M-orthonormal basis: lowest modes + static vectors of the load and of each dashpot pattern."""
    nf = model.n_free
    m = min(n_modes, max(nf - 2, 1))
    ms = modes(model, n=m, method="auto")
    # dashpots act along their spring's pattern: the static response to that pattern joins the basis
    extra = [fr] + [p[:, int(np.argmax(np.abs(np.diag(p))))] for p in model.Pr]
    c = sla.cho_factor(model.Kr)
    stat = np.column_stack([sla.cho_solve(c, e) for e in extra if np.linalg.norm(e) > 0])
    V = np.column_stack([ms.reduced.T, stat])
    V, _ = np.linalg.qr(V)
    # Rayleigh–Ritz on the subspace: M-orthonormal, K-diagonal vectors
    k_, m_ = V.T @ model.Kr @ V, V.T @ model.Mr @ V
    w, mm = np.linalg.eigh(0.5 * (m_ + m_.T))
    keep = w > 1e-12 * w.max()
    V = V @ mm[:, keep]
    k_, m_ = V.T @ model.Kr @ V, V.T @ model.Mr @ V
    lam, z = sla.eigh(0.5 * (k_ + k_.T), 0.5 * (m_ + m_.T))
    return V @ z


@lru_cache(maxsize=1)
def _sweep_fn():  # type: ignore[no-untyped-def]
    def one(
        w: jax.Array, c: jax.Array, K: jax.Array, KL: jax.Array, M: jax.Array, P: jax.Array, F: jax.Array
    ):
        Z = K + 1j * KL - w**2 * M + 1j * w * jnp.einsum("j,jab->ab", c, P)
        return jnp.linalg.solve(Z, F)

    return jax.jit(jax.vmap(one, in_axes=(0, 0, None, None, None, None, None)))


def _sweep_reduced(
    V: np.ndarray, model: FrameModel, fr: np.ndarray, freq: np.ndarray, cf: np.ndarray
) -> np.ndarray:
    K = V.T @ model.Kr @ V
    KL = V.T @ model.Klr @ V
    M = V.T @ model.Mr @ V
    P = np.stack([V.T @ p @ V for p in model.Pr]) if model.Pr else np.zeros((0,) + K.shape)
    c = cf if cf.shape[1] else np.zeros((len(freq), 0))
    q = _sweep_fn()(
        jnp.asarray(2 * np.pi * freq),
        jnp.asarray(c),
        jnp.asarray(K, dtype=complex),
        jnp.asarray(KL, dtype=complex),
        jnp.asarray(M, dtype=complex),
        jnp.asarray(P, dtype=complex),
        jnp.asarray(V.T @ fr, dtype=complex),
    )
    return np.asarray(q) @ V.T


def observe(u: np.ndarray, what: int | np.ndarray) -> np.ndarray:
    """A DOF of (a stack of) full-DOF vectors, or a linear combination g·u (e.g. an elongation)."""
    if isinstance(what, int | np.integer):
        return np.asarray(u)[..., int(what)]
    return np.asarray(u) @ np.asarray(what)


# --------------------------------------------------------------------------------------- square wave
def square_wave_peak_to_peak(
    model: FrameModel,
    f_drive_hz: np.ndarray,
    f: np.ndarray,
    dof: int | np.ndarray,
    n_harmonics: int = 25,
    method: str = "modal",
    n_modes: int = 20,
    n_time: int = 256,
) -> np.ndarray:
    """Peak-to-peak steady displacement of one DOF under a 0 → F on/off square wave at each drive
    frequency, summed over the first ``n_harmonics`` odd harmonics (k = 1, 3, 5, ...)."""
    fd = np.asarray(f_drive_hz, dtype=float).ravel()
    ks = 2 * np.arange(n_harmonics) + 1
    allf = (fd[:, None] * ks[None, :]).ravel()
    resp = frequency_response(model, allf, f, method=method, n_modes=n_modes)
    H = observe(resp.u, dof).reshape(fd.size, n_harmonics)  # response to unit-amplitude harmonic of F
    t = np.linspace(0.0, 1.0, n_time, endpoint=False)  # in periods
    # F(t) = F/2 + Σ (2F/(πk)) sin(2π k t) ; sin = Im(e^{iθ}) -> u_k(t) = (2/(πk)) Im(H_k e^{iθ})
    phase = np.exp(2j * np.pi * ks[:, None] * t[None, :])  # (k, t)
    u_t = np.einsum("fk,kt->ft", H * (2.0 / (np.pi * ks))[None, :], phase).imag
    return u_t.max(axis=1) - u_t.min(axis=1)


# ---------------------------------------------------------------------------------------- locomotion
@dataclass(frozen=True)
class Locomotion:
    """Speed v = δx·f over a frequency sweep (a ``softbot.results.Result``)."""

    freq_hz: np.ndarray
    displacement_m: np.ndarray  # δx per cycle (peak-to-peak of the measured DOF)
    speed_m_s: np.ndarray  # v = δx f
    peak_freq_hz: float
    peak_speed_m_s: float
    force_n: float  # drive amplitude that gives the static stroke
    drive: str
    method: str
    peak_at_edge: bool  # the maximum sits at an end of the swept range: not a true peak
    converged: bool = True  # linear solves (no iteration)
    envelope: tuple[Flag, ...] = ()  # the model's validity envelope crossed (e.g. a stroke past small deflection)

    @property
    def flags(self) -> tuple[Flag, ...]:
        if not self.peak_at_edge:
            return self.envelope
        edge = float(self.freq_hz[0] if self.peak_freq_hz == self.freq_hz[0] else self.freq_hz[-1])
        return (Flag("peak_at_edge", self.peak_freq_hz, edge,
                     "the fastest speed sits at an end of the swept range: no peak inside it; widen --freq"),
                *self.envelope)

    def to_json(self) -> dict[str, Any]:
        return {
            **header(self),
            "freq_hz": json_ready(self.freq_hz),
            "displacement_m": json_ready(self.displacement_m),
            "speed_m_s": json_ready(self.speed_m_s),
            "peak": {"freq_hz": self.peak_freq_hz, "speed_m_s": self.peak_speed_m_s, "at_edge": self.peak_at_edge},
            "drive": self.drive,
            "drive_force_n": self.force_n,
        }

    def to_dataset(self) -> xr.Dataset:
        import xarray as xr

        attrs = {**dataset_attrs(self), "drive": self.drive, "drive_force_n": self.force_n,
                 "peak_freq_hz": self.peak_freq_hz, "peak_speed_m_s": self.peak_speed_m_s}
        return xr.Dataset(
            {"displacement": ("frequency", np.asarray(self.displacement_m), {"units": "m"}),
             "speed": ("frequency", np.asarray(self.speed_m_s), {"units": "m/s"})},
            coords={"frequency": ("frequency", np.asarray(self.freq_hz), {"units": "Hz"})},
            attrs=attrs,
        )


def locomotion(
    model: FrameModel,
    freq_hz: np.ndarray,
    pattern: np.ndarray,
    dof: int | np.ndarray,
    static_stroke: float,
    drive: str = "sine",
    method: str = "modal",
    n_modes: int = 20,
    n_harmonics: int = 25,
) -> Locomotion:
    """v = δx·f (paper Eq. 17). ``pattern`` is the load for a unit drive; its amplitude F is chosen so
    the static displacement of ``dof`` equals ``static_stroke`` (the paper: F = 0.25 N for δx = 1 mm).
    ``drive = "sine"`` (0 → F → 0 sinusoid: δx = F |H(f)|, the paper's frequency-domain study) or
    ``"square"`` (the on/off voltage as odd harmonics)."""
    u0 = float(observe(static(model, pattern).u, dof))
    if abs(u0) <= 0:
        raise InputError("drive", "the drive does not move the measured DOF statically; check node/direction")
    F = static_stroke / abs(u0)
    freq = np.asarray(freq_hz, dtype=float)
    if drive == "sine":
        r = frequency_response(model, freq, F * pattern, method=method, n_modes=n_modes)
        dx = np.abs(observe(r.u, dof))
        label = r.method
    elif drive == "square":
        dx = square_wave_peak_to_peak(
            model, freq, F * pattern, dof, n_harmonics=n_harmonics, method=method, n_modes=n_modes
        )
        label = f"{method}: {n_harmonics} odd harmonics of the square wave"
    else:
        raise InputError("--drive", f"{drive!r}; use sine or square")
    v = dx * freq
    i = int(np.argmax(v))
    return Locomotion(
        freq,
        dx,
        v,
        float(freq[i]),
        float(v[i]),
        float(F),
        drive,
        label,
        peak_at_edge=bool(i == 0 or i == len(freq) - 1),
    )
