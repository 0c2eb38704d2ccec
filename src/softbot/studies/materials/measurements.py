"""Reading measurement CSVs whose headers carry units: ``D [mm]``, ``voltage [kV]``, ``theta [deg]``.

Any pint unit may stand in the brackets; a column without brackets is dimensionless. The loader
refuses, with one line naming the place, anything it cannot read exactly.
"""

from __future__ import annotations

import csv
import io
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from softbot.components.block_defaults import BLOCK_PARAMETERS, G
from softbot.errors import InputError
from softbot.units import unit_factor

_HEADER = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*(?:\[\s*([^\]]*?)\s*\])?\s*$")

# required columns -> dimension; "load" may be a mass (its weight) or a force
REQUIRED = {"D": "length", "L": "length", "lambda1": "dimensionless", "voltage": "voltage", "load": "mass|force",
            "theta": "angle"}


@dataclass(frozen=True)
class Measurements:
    """Columns in SI (load in N, theta in rad); ``extra`` holds optional per-row block parameters.
    ``source`` names the data in refusals and flags (the CSV file's name); rows are numbered as the
    reader numbers them, the header being row 1 (so data row k is row k + 1)."""

    D: np.ndarray
    L: np.ndarray
    lambda1: np.ndarray
    voltage: np.ndarray
    load: np.ndarray
    theta: np.ndarray
    extra: dict[str, np.ndarray]
    source: str = "DATA"

    def __len__(self) -> int:
        return int(self.theta.shape[0])

    def row_blocks(self, params: dict[str, float]) -> tuple[list[dict[str, float]], np.ndarray, np.ndarray]:
        """The distinct blocks the rows describe: each row's D, L, lambda1 and extra columns over
        ``params`` (other block parameters, SI). Returns the blocks, the index of each block's first
        row, and for each row the index of its block (so a check costs one call per design, not per row)."""
        cols = {"D": self.D, "L": self.L, "lambda1": self.lambda1, **self.extra}
        keys = list(cols)
        table = np.column_stack([np.asarray(cols[k], dtype=float) for k in keys])
        _, first, inverse = np.unique(table, axis=0, return_index=True, return_inverse=True)
        blocks = [{**params, **{k: float(table[i, j]) for j, k in enumerate(keys)}} for i in first]
        return blocks, np.asarray(first), np.asarray(inverse).ravel()


def read_text_file(path: str | Path, field: str, kind: str = "text") -> tuple[Path, str]:
    """A data file's path and text (a byte-order mark dropped); a missing or non-UTF-8 file is one line."""
    p = Path(path)
    if not p.is_file():
        raise InputError(field, f"no such file {str(p)!r}")
    try:
        return p, p.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError:
        raise InputError(p.name, f"not a UTF-8 {kind} file") from None


def read_measurements(path: str | Path) -> Measurements:
    p, text = read_text_file(path, "DATA", "text (CSV)")
    return parse_measurements(text, p.name)


def parse_measurements(text: str, name: str = "DATA") -> Measurements:
    rows = list(csv.reader(io.StringIO(text)))
    rows = [r for r in rows if any(c.strip() for c in r)]
    if not rows:
        raise InputError(
            name, "empty file; expected a header row such as 'D [mm],L [mm],lambda1,voltage [kV],load [g],theta [deg]'"
        )
    header = rows[0]
    cols: dict[str, tuple[int, float]] = {}
    for j, h in enumerate(header):
        m = _HEADER.match(h)
        if not m:
            raise InputError(f"{name}: header column {j + 1}", f"{h!r} must be NAME or NAME [unit]")
        col, unit = m.group(1), (m.group(2) or "")
        if col in cols:
            raise InputError(f"{name}: header", f"column {col!r} appears twice")
        dim = REQUIRED.get(col) or (BLOCK_PARAMETERS[col][0] if col in BLOCK_PARAMETERS else None)
        if dim is None:
            allowed = sorted(set(REQUIRED) | set(BLOCK_PARAMETERS))
            raise InputError(f"{name}: header {col!r}", f"unknown column; allowed: {', '.join(allowed)}")
        if dim == "mass|force":
            try:
                factor = unit_factor(unit, "mass", f"{name}: {col}") * G
            except InputError:
                factor = unit_factor(unit, "force", f"{name}: {col} [{unit}] must be a mass or force unit")
        else:
            if dim != "dimensionless" and not unit:
                raise InputError(f"{name}: header {col!r}", f"needs a unit in brackets, e.g. '{col} [{_eg(dim)}]'")
            factor = unit_factor(unit, dim, f"{name}: {col}")
        cols[col] = (j, factor)
    missing = [c for c in REQUIRED if c not in cols]
    if missing:
        raise InputError(f"{name}: header", f"missing column(s) {', '.join(missing)}")
    body = rows[1:]
    if not body:
        raise InputError(name, "has a header but no data rows")
    data = scaled_columns(name, body, len(header), cols)
    arr = {c: np.asarray(v, dtype=float) for c, v in data.items()}
    for col in ("D", "L"):
        if np.any(arr[col] <= 0):
            i = int(np.flatnonzero(arr[col] <= 0)[0]) + 2
            raise InputError(f"{name}: row {i}, column {col!r}", "must be > 0")
    if np.any(arr["lambda1"] <= 1):
        i = int(np.flatnonzero(arr["lambda1"] <= 1)[0]) + 2
        raise InputError(f"{name}: row {i}, column 'lambda1'", "must be > 1")
    if np.any(arr["voltage"] < 0) or np.any(arr["load"] < 0):
        raise InputError(name, "voltage and load must be >= 0")
    extra = {c: arr[c] for c in arr if c not in REQUIRED}
    return Measurements(D=arr["D"], L=arr["L"], lambda1=arr["lambda1"], voltage=arr["voltage"], load=arr["load"],
                        theta=arr["theta"], extra=extra, source=name)


def _eg(dim: str) -> str:
    return {"length": "mm", "voltage": "kV", "angle": "deg", "mass": "g", "pressure": "GPa", "field": "V/um"}.get(
        dim, "unit"
    )


def scaled_columns(name: str, body: list[list[str]], width: int,
                   cols: dict[str, tuple[int, float]]) -> dict[str, list[float]]:
    """The data rows of a CSV with units (file row 2 on), each named column ``(index, SI factor)`` read
    as finite numbers and scaled to SI; a ragged row or a bad cell is one line naming row and column."""
    data: dict[str, list[float]] = {c: [] for c in cols}
    for i, r in enumerate(body, start=2):
        if len(r) != width:
            raise InputError(f"{name}: row {i}", f"has {len(r)} fields, the header has {width}")
        for col, (j, factor) in cols.items():
            cell = r[j].strip()
            try:
                v = float(cell)
            except ValueError:
                raise InputError(f"{name}: row {i}, column {col!r}", f"{cell!r} is not a number") from None
            if not math.isfinite(v):
                raise InputError(f"{name}: row {i}, column {col!r}", f"{cell!r} is not finite")
            data[col].append(v * factor)
    return data
