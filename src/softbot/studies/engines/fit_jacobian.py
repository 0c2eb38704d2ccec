"""The fit's derivatives and what they identify (softbot.studies.engines.fit): the Jacobian of the outputs by
central differences (``jacobian_fd``) or by the eigenvalue and adjoint derivatives of the assembled reduced
matrices (``jacobian_implicit``), and the identifiability report of the weighted Jacobian (``identifiability``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from softbot.errors import InputError
from softbot.studies.engines.fit_inputs import (
    _MODE,
    _STATIC,
    Parameter,
    _frame_robot,
    _implicit,
    _n_modes,
    evaluate,
    output_info,
    with_parameters,
)
from softbot.studies.kinds.frame_answers import static_parts

RANK_RTOL = 1e-5  # below this fraction of the largest: at the noise of the static solves (~1e-6)
RANK_ATOL = 1e-3  # ... or below this (weighted): a factor e along it moves the targets < 0.001 σ
FREE_TOL = 1e-3
FD_STEP = 1e-4


def jacobian_fd(doc: dict[str, Any], params: Sequence[Parameter], values: np.ndarray,
                names: Sequence[str], step: float = FD_STEP) -> np.ndarray:
    """d output / d ln p by central differences (rows: outputs, columns: parameters)."""
    J = np.zeros((len(names), len(params)))
    for j in range(len(params)):
        vp, vm = values.copy(), values.copy()
        h = step
        vp[j] *= 1 + h
        vm[j] *= 1 - h
        yp = evaluate(with_parameters(doc, params, vp), names)
        ym = evaluate(with_parameters(doc, params, vm), names)
        J[:, j] = [(yp[n] - ym[n]) / (2 * h) for n in names]
    return J


def _reduced_parts(doc: dict[str, Any], nm: int) -> dict[str, Any]:
    robot = _frame_robot(doc)
    parts: dict[str, Any] = {"K": robot.model.Kr, "M": robot.model.Mr, "n_free": robot.model.n_free}
    if robot.drive is not None:
        p, g, stroke = static_parts(robot)
        parts.update(p=p, g=g, stroke=stroke)
    return parts


def jacobian_implicit(doc: dict[str, Any], params: Sequence[Parameter], values: np.ndarray,
                      names: Sequence[str], step: float = FD_STEP) -> np.ndarray:
    """d output / d ln p: exact eigenvalue / adjoint derivatives for the modes and static outputs on the
    derivatives of the assembled matrices; central differences for the other outputs."""
    import scipy.linalg as sla

    from softbot.analyses.modes import modes

    implicit = [n for n in names if _implicit(n)]
    other = [n for n in names if n not in implicit]
    J = np.zeros((len(names), len(params)))
    if other:
        Jo = jacobian_fd(doc, params, values, other, step)
        for i, n in enumerate(other):
            J[names.index(n)] = Jo[i]
    if not implicit:
        return J
    d0 = with_parameters(doc, params, values)
    robot = _frame_robot(d0)
    nm = max(_n_modes(implicit), 1)
    ms = modes(robot.model, n=nm)
    lam, phi = ms.omega**2, ms.reduced  # (nm,), (nm, n_free), φᵀ M φ = 1
    need_static = any(output_info(n).name in _STATIC for n in implicit)
    if need_static:
        p, g, stroke = static_parts(robot)
        c = sla.cho_factor(robot.model.Kr)
        u, w = sla.cho_solve(c, p), sla.cho_solve(c, g)
        delta = float(g @ u)
    base = _reduced_parts(d0, nm)
    for j in range(len(params)):
        vp, vm = values.copy(), values.copy()
        vp[j] *= 1 + step
        vm[j] *= 1 - step
        a, b = _reduced_parts(with_parameters(doc, params, vp), nm), _reduced_parts(
            with_parameters(doc, params, vm), nm
        )
        if a["n_free"] != base["n_free"] or b["n_free"] != base["n_free"]:
            raise InputError(f"--free {params[j].name}", "changes the model's degrees of freedom")
        dK, dM = (a["K"] - b["K"]) / (2 * step), (a["M"] - b["M"]) / (2 * step)
        dlam = np.einsum("ki,ij,kj->k", phi, dK, phi) - lam * np.einsum("ki,ij,kj->k", phi, dM, phi)
        if need_static:
            dp, dg = (a["p"] - b["p"]) / (2 * step), (a["g"] - b["g"]) / (2 * step)
            dstroke = (a["stroke"] - b["stroke"]) / (2 * step)
            ddelta = float(dg @ u + w @ dp - w @ dK @ u)
            k = 1.0 / abs(delta)
            dk = -np.sign(delta) * ddelta / delta**2
        for n in implicit:
            i, canon = names.index(n), output_info(n).name
            if (mm := _MODE.match(canon)) is not None:
                r = int(mm.group(1)) - 1
                J[i, j] = dlam[r] / (2 * math.sqrt(lam[r])) / (2 * math.pi)
            elif canon == "drive_stiffness":
                J[i, j] = dk
            elif canon == "drive_force_n":
                J[i, j] = dk * stroke + k * dstroke
            elif canon == "modal_mass":
                J[i, j] = dk / lam[0] - k * dlam[0] / lam[0] ** 2
    return J


def identifiability(Jw: np.ndarray, names: Sequence[str]) -> dict[str, Any]:
    """SVD report of a weighted Jacobian in ln-parameters (rows: targets)."""
    n = Jw.shape[1]
    if Jw.size == 0:
        return {"rank": 0, "n_free": n, "condition": None, "fixed": [], "free": []}
    U, s, Vt = np.linalg.svd(Jw, full_matrices=True)
    smax = float(s[0]) if s.size else 0.0
    rank = int(np.sum((s > RANK_RTOL * smax) & (s > RANK_ATOL))) if smax > 0 else 0
    sv = np.zeros(n)
    sv[: s.size] = s

    def combo(v: np.ndarray) -> dict[str, float]:
        v = v / (np.max(np.abs(v)) or 1.0)
        return {nm: float(c) for nm, c in zip(names, v, strict=True) if abs(c) > 1e-6}

    fixed = [{"ln_combination": combo(Vt[i]), "singular_value": float(sv[i])} for i in range(rank)]
    free = [{"ln_combination": combo(Vt[i]), "singular_value": float(sv[i])} for i in range(rank, n)]
    null = Vt[rank:]
    per = {nm: bool(np.linalg.norm(null[:, j]) < FREE_TOL) if null.size else True for j, nm in enumerate(names)}
    cond = float(s[0] / s[rank - 1]) if rank else None
    return {
        "rank": rank,
        "n_free": n,
        "n_targets": int(Jw.shape[0]),
        "condition": cond,
        "condition_all": float(sv[0] / sv[-1]) if sv[-1] > 0 else None,
        "singular_values": sv.tolist(),
        "parameters": per,
        "fixed": fixed,
        "free": free,
        "all": bool(rank == n),
    }
