"""What ``softbot design chain`` and ``softbot design gripper`` are asked, read and checked without JAX.

A tip target is one string::

    "X,Y,Z UNIT [@ VOLTAGE] [load LOAD] [dir DX,DY,DZ]"

    "12,0,38mm @ 2kV"                  the tip at (12, 0, 38) mm at 2 kV, no tip load
    "12,0,38mm @ 2kV load 3g"          ... carrying 3 g (its weight) or a force along gravity ("0.03N")
    "12,0,38mm load 3g"                no voltage given: the voltage is free (chosen from --voltage, refined)
    "12,0,38mm @ 2kV dir 0.3,0,1"      and the tip's axis along (0.3, 0, 1) (normalised)

Coordinates are in the chain's base frame: the chain stands along +Z, φ = 0 bends toward +X. A refusal
names the option and the part of the target that is wrong (``--target 2: voltage ...``).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import TYPE_CHECKING

from softbot.errors import InputError
from softbot.robotfile.chain import tip_loads
from softbot.units import parse_quantity, parse_range

if TYPE_CHECKING:
    import numpy as np

TARGET_SYNTAX = '"X,Y,Z UNIT [@ VOLTAGE] [load LOAD] [dir DX,DY,DZ]", e.g. "12,0,38mm @ 2kV load 3g"'
MAX_VOLTAGE = 2.8e3  # V: the calibrated range (data/validity/blocks.toml); free voltages stay within it


@dataclass(frozen=True)
class TipTarget:
    """One tip target in SI: position (3,) m, voltage V (None: free), tip load N, unit direction or None."""

    position: np.ndarray
    voltage: float | None
    load: float
    direction: np.ndarray | None
    text: str


_KEYS = re.compile(r"\s+(?=(?:@|load\b|dir\b))")


def parse_target(text: str, field: str = "--target") -> TipTarget:
    import numpy as np

    s = str(text).strip()
    if not s:
        raise InputError(field, f"empty; expected {TARGET_SYNTAX}")
    s = s.replace("@", " @ ")
    parts = [p.strip() for p in _KEYS.split(" " + s) if p.strip()]
    pos_text, rest = parts[0], parts[1:]
    if pos_text.startswith(("@", "load", "dir")):
        raise InputError(field, f"starts with no tip position; expected {TARGET_SYNTAX}")
    pos = parse_range(pos_text, "length", f"{field} position")
    if pos.size != 3:
        raise InputError(f"{field} position", f"needs three coordinates X,Y,Z with a unit, got {pos_text!r}")
    voltage: float | None = None
    load = 0.0
    direction = None
    seen: set[str] = set()
    for p in rest:
        key, _, value = p.partition(" ")
        key = key.strip()
        value = value.strip()
        if key in seen:
            raise InputError(field, f"{key!r} given twice in {text!r}")
        seen.add(key)
        if not value:
            raise InputError(f"{field} {key}", f"has no value; expected {TARGET_SYNTAX}")
        if key == "@":
            voltage = parse_quantity(value.replace(" ", ""), "voltage", f"{field} voltage")
            if not 0 <= voltage <= MAX_VOLTAGE:
                raise InputError(f"{field} voltage",
                                 f"must be within 0 to 2.8 kV (the calibrated range), got {value!r}")
        elif key == "load":
            load = _load(value.replace(" ", ""), f"{field} load")
        elif key == "dir":
            d = parse_range(value.replace(" ", ""), "dimensionless", f"{field} dir")
            n = float(np.linalg.norm(d)) if d.size == 3 else 0.0
            if d.size != 3 or not np.isfinite(n) or n == 0:
                raise InputError(f"{field} dir", f"needs three numbers DX,DY,DZ, not all zero, got {value!r}")
            direction = d / n
    if not np.all(np.isfinite(pos)):
        raise InputError(f"{field} position", f"must be finite, got {pos_text!r}")
    return TipTarget(position=pos, voltage=voltage, load=load, direction=direction, text=s)


def _load(text: str, field: str) -> float:
    loads = tip_loads(text, field)
    if loads.size != 1:
        raise InputError(field, f"one load per target, got {text!r}")
    return float(loads[0])


def parse_targets(texts: list[str] | None) -> list[TipTarget]:
    if not texts:
        raise InputError("--target", f"give at least one tip target, {TARGET_SYNTAX}")
    if len(texts) == 1:
        return [parse_target(texts[0])]
    return [parse_target(t, f"--target {i + 1}") for i, t in enumerate(texts)]


def parse_phi_choices(text: str | None, m: int, field: str = "--phi") -> list[list[float]]:
    """Direction angles each block may take: "0,90,180,270deg" (any of these, every block), or
    "0deg;90deg;0deg" (one fixed angle per block, or a set per block separated by ';'). Default: 0."""
    if text is None:
        return [[0.0]] * m
    groups = [g.strip() for g in str(text).split(";")]
    if len(groups) == 1:
        vals = parse_range(groups[0], "angle", field).tolist()
        return [vals] * m
    if len(groups) != m:
        raise InputError(field, f"needs one group of angles or {m} groups separated by ';', got {len(groups)}")
    return [parse_range(g, "angle", f"{field} block {i + 1}").tolist() for i, g in enumerate(groups)]


def parse_id_set(text: str | None, field: str = "--from") -> list[int]:
    """Candidate design IDs: "1-84" (the default: all), "1-21,36,63", or a list."""
    from softbot.models.designs import N_DESIGNS, design

    if text is None:
        return list(range(1, N_DESIGNS + 1))
    out: list[int] = []
    for part in str(text).split(","):
        part = part.strip()
        try:
            if "-" in part:
                a, b = (int(x) for x in part.split("-", 1))
                rng = list(range(a, b + 1))
            else:
                rng = [int(part)]
        except ValueError:
            raise InputError(field, f"{part!r} is not a design ID or a range a-b of IDs") from None
        if not rng:
            raise InputError(field, f"{part!r} is an empty range")
        for i in rng:
            try:
                design(i)
            except InputError as exc:
                raise InputError(field, exc.message) from None
        out.extend(i for i in rng if i not in out)
    return out
