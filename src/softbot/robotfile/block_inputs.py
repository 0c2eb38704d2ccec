"""Validation of block parameters typed by people (CLI options, ``--set``, CSV columns).

Names and dimensions come from ``components.dea_block.BLOCK_PARAMETERS``; ranges are checked by a
pydantic model so that every violation is reported as one line naming the field.
"""

from __future__ import annotations

from typing import Any

from pydantic import Field, ValidationError

from softbot import validity
from softbot.components.block_defaults import BLOCK_PARAMETERS, PAPER_DEFAULTS
from softbot.components.block_defaults import envelope_inputs as envelope_inputs  # where its callers knew it
from softbot.errors import InputError
from softbot.robotfile.base import Strict, input_error
from softbot.units import parse_quantity


class _BlockValues(Strict):
    D: float = Field(gt=0)
    L: float = Field(gt=0)
    lambda1: float = Field(gt=1)
    lambda2: float | None = Field(default=None, gt=1)
    stretch_product: float = Field(gt=1)
    E_NiTi: float = Field(gt=0)
    A_lambda1: float = Field(gt=0)
    A_lambda2: float = Field(gt=0)
    t0: float = Field(gt=0)
    w0: float | None = Field(default=None, gt=0)
    h_c: float = Field(gt=0)
    h: float = Field(ge=0)
    L_rigid: float = Field(ge=0)
    d_cap: float = Field(gt=0)
    block_mass: float = Field(ge=0)
    eps_r: float = Field(gt=0)
    E_breakdown: float = Field(gt=0)


def check_values(values: dict[str, float], where: str = "") -> dict[str, float]:
    """Validate named SI values (defaults filled in); return only what was given plus derived checks."""
    merged: dict[str, Any] = {**PAPER_DEFAULTS, **values}
    try:
        v = _BlockValues(**merged)
    except ValidationError as exc:
        raise input_error(exc, where) from None
    lam2 = v.lambda2 if v.lambda2 is not None else v.stretch_product / v.lambda1
    if lam2 <= 1:
        raise InputError(
            f"{where}lambda2", f"stretch_product/lambda1 = {lam2:.4g} must be > 1 (lambda1 < stretch_product)"
        )
    if v.w0 is None and abs(v.h_c - v.h) >= v.d_cap / 2:
        raise InputError(
            f"{where}h_c",
            f"{v.h_c * 1e3:.4g} mm puts the film's centroid outside the cap (|h_c - h| must be < d_cap/2 = "
            f"{v.d_cap * 500:.4g} mm) when w0 is derived from it; give w0 explicitly to use it",
        )
    for name, pre in (("lambda1", v.A_lambda1 * v.lambda1), ("lambda2", v.A_lambda2 * lam2)):
        if pre <= 1:
            raise InputError(
                f"{where}{name}", f"effective pre-stretch A*{name} = {pre:.4g} must be > 1 (a film in compression)"
            )
    validity.BLOCKS.check(envelope_inputs(merged), {q: f"{where}{name}" for q, name in ENVELOPE_FIELDS.items()})
    return values


# The block parameter each envelope quantity comes from (a refusal names it).
ENVELOPE_FIELDS = {"rod_diameter": "D", "free_length": "L", "film_thickness": "t0", "block_mass": "block_mass",
                   "lambda1": "lambda1", "lambda2": "lambda2", "slenderness": "L", "cap_fraction": "L_rigid"}


def parse_overrides(sets: dict[str, str], allowed: dict[str, tuple[str, str]] | None = None,
                    prefix: str = "--set ") -> dict[str, float]:
    """``{"t0": "50um"}`` -> ``{"t0": 5e-5}``, refusing names that are not block parameters; a refusal
    names ``prefix`` + the name (``--set t0``, or ``block.t0`` for a robot file's ``[block]`` table)."""
    allowed = BLOCK_PARAMETERS if allowed is None else allowed
    out: dict[str, float] = {}
    for name, text in sets.items():
        if name not in allowed:
            raise InputError(f"{prefix}{name}", f"unknown parameter; allowed: {', '.join(sorted(allowed))}")
        dim = allowed[name][0]
        out[name] = parse_quantity(text, dim, f"{prefix}{name}")
    return out
