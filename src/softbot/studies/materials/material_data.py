"""Reading uniaxial elastomer tests (loading–unloading, relaxation, creep): stretch and nominal stress
against time, in two formats.

``*.csv``  softbot's CSV with units in the header: ``time [s], stretch, stress [kPa]`` (any pint units;
    ``stretch`` is λ1, dimensionless; the stress is nominal, force per undeformed area).
whitespace (any other name)  six columns ``time dt λ1 λ2 λ3 stress`` as the iCANN archive ships them
    (e.g. ``data/elastomer_tests/vhb4910_hossain2012``). Such files carry no units: they come from a
    ``units.toml`` beside the file (``stress = "kPa"``, ``time = "min"``, ``source = "..."``) or from
    ``stress_unit`` / ``time_unit`` (the CLI's ``--stress-unit`` / ``--time-unit``), which win. Without
    either the file is refused: a unit is never assumed. dt must be the time's increments and
    λ2 = λ3 = λ1^(−1/2) (incompressible uniaxial tension), or the row is named.

Every refusal is one ``InputError`` naming the file, row and column.
"""

from __future__ import annotations

import csv
import io
import math
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from softbot.errors import InputError
from softbot.studies.materials.measurements import read_text_file, scaled_columns
from softbot.units import unit_factor

_HEADER = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*(?:\[\s*([^\]]*?)\s*\])?\s*$")
CSV_COLUMNS = {"time": "time", "stretch": "dimensionless", "stress": "pressure"}
LATERAL_TOL = 1e-5  # relative: the archive's λ2, λ3 agree with λ1^(-1/2) to ~3e-8


@dataclass(frozen=True)
class Curve:
    """One test in SI (t in s, stress in Pa, nominal); the file's own units kept to answer in them."""

    name: str
    t: np.ndarray
    lam: np.ndarray
    stress: np.ndarray
    stress_unit: str
    time_unit: str
    units_from: str  # where the units came from (header, units.toml and its source, options)
    path: str

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @property
    def stress_factor(self) -> float:
        """Pa per unit of the file's stress."""
        return unit_factor(self.stress_unit, "pressure", f"{self.name}: stress unit")


def read_curve(path: str | Path, stress_unit: str | None = None, time_unit: str | None = None) -> Curve:
    p, text = read_text_file(path, "FILE")
    if p.suffix.lower() == ".csv":
        return _parse_csv(text, p)
    su, tu, where = _units_for(p, stress_unit, time_unit)
    return _parse_whitespace(text, p, su, tu, where)


def _units_for(p: Path, stress_unit: str | None, time_unit: str | None) -> tuple[str, str, str]:
    side = p.parent / "units.toml"
    found: dict[str, str] = {}
    if side.is_file():
        try:
            found = {k: str(v) for k, v in tomllib.loads(side.read_text(encoding="utf-8")).items()}
        except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
            raise InputError(str(side), f"not a valid TOML file ({exc})") from None
    su = stress_unit or found.get("stress")
    tu = time_unit or found.get("time")
    if su is None or tu is None:
        missing = " and ".join(n for n, u in (("--stress-unit", su), ("--time-unit", tu)) if u is None)
        raise InputError(p.name, f"a whitespace file carries no units: give {missing} (e.g. kPa, s), or a "
                                 "units.toml beside it (stress = \"kPa\", time = \"s\", source = \"...\")")
    unit_factor(su, "pressure", f"{p.name}: stress unit")
    unit_factor(tu, "time", f"{p.name}: time unit")
    given = [n for n, u in (("stress", stress_unit), ("time", time_unit)) if u]
    where = "options" if len(given) == 2 else (
        f"{side.name} ({found.get('source', 'no source given')})" + (f"; {', '.join(given)} from options" if given
                                                                       else ""))
    return su, tu, where


def _parse_whitespace(text: str, p: Path, su: str, tu: str, where: str) -> Curve:
    rows = []
    for i, line in enumerate(text.splitlines(), start=1):
        s = line.strip()
        if not s or s.startswith("#"):
            continue
        parts = s.split()
        if len(parts) != 6:
            raise InputError(f"{p.name}: line {i}", f"has {len(parts)} columns; expected 6: time dt λ1 λ2 λ3 stress")
        try:
            vals = [float(x) for x in parts]
        except ValueError:
            raise InputError(f"{p.name}: line {i}", f"{s[:40]!r} holds something that is not a number") from None
        if not all(math.isfinite(v) for v in vals):
            raise InputError(f"{p.name}: line {i}", "holds a number that is not finite")
        rows.append((i, vals))
    if len(rows) < 3:
        raise InputError(p.name, f"has {len(rows)} data rows; a test needs at least 3")
    lines = [i for i, _ in rows]
    a = np.array([v for _, v in rows])
    t, dt, l1, l2, l3, stress = a.T
    for k in range(1, len(t)):
        if abs((t[k] - t[k - 1]) - dt[k]) > 1e-6 * max(1.0, abs(t[k])):
            raise InputError(f"{p.name}: line {lines[k]}, column dt", f"{dt[k]:g} is not time's increment "
                                                                     f"{t[k] - t[k - 1]:g}")
    for col, lat in (("λ2", l2), ("λ3", l3)):
        bad = np.flatnonzero(np.abs(lat * np.sqrt(l1) - 1.0) > LATERAL_TOL)
        if bad.size:
            k = int(bad[0])
            raise InputError(f"{p.name}: line {lines[k]}, column {col}",
                             f"{lat[k]:g} is not λ1^(-1/2) = {l1[k] ** -0.5:g}: only incompressible uniaxial "
                             "tension is read")
    return _curve(p, lines, t * unit_factor(tu, "time", "time"), l1,
                  stress * unit_factor(su, "pressure", "stress"), su, tu, where)


def _parse_csv(text: str, p: Path) -> Curve:
    rows = [r for r in csv.reader(io.StringIO(text)) if any(c.strip() for c in r)]
    if not rows:
        raise InputError(p.name, "empty file; expected a header such as 'time [s],stretch,stress [kPa]'")
    header = rows[0]
    cols: dict[str, tuple[int, float, str]] = {}
    for j, h in enumerate(header):
        m = _HEADER.match(h)
        if not m:
            raise InputError(f"{p.name}: header column {j + 1}", f"{h!r} must be NAME or NAME [unit]")
        col, unit = m.group(1), (m.group(2) or "")
        if col not in CSV_COLUMNS:
            raise InputError(f"{p.name}: header {col!r}", f"unknown column; allowed: {', '.join(CSV_COLUMNS)}")
        if col in cols:
            raise InputError(f"{p.name}: header", f"column {col!r} appears twice")
        dim = CSV_COLUMNS[col]
        if dim != "dimensionless" and not unit:
            eg = "s" if dim == "time" else "kPa"
            raise InputError(f"{p.name}: header {col!r}", f"needs a unit in brackets, e.g. '{col} [{eg}]'")
        cols[col] = (j, unit_factor(unit, dim, f"{p.name}: {col}"), unit)
    missing = [c for c in CSV_COLUMNS if c not in cols]
    if missing:
        raise InputError(f"{p.name}: header", f"missing column(s) {', '.join(missing)}")
    data = scaled_columns(p.name, rows[1:], len(header), {c: (j, f) for c, (j, f, _) in cols.items()})
    lines = list(range(2, len(rows) + 1))
    if len(lines) < 3:
        raise InputError(p.name, f"has {len(lines)} data rows; a test needs at least 3")
    return _curve(p, lines, np.array(data["time"]), np.array(data["stretch"]), np.array(data["stress"]),
                  cols["stress"][2], cols["time"][2], "the CSV header")


def _curve(p: Path, lines: list[int], t: np.ndarray, lam: np.ndarray, stress: np.ndarray, su: str, tu: str,
           where: str) -> Curve:
    back = np.flatnonzero(np.diff(t) < 0)
    if back.size:
        raise InputError(f"{p.name}: line {lines[int(back[0]) + 1]}, column time", "time runs backwards")
    low = np.flatnonzero(lam <= 0.2)
    if low.size:
        raise InputError(f"{p.name}: line {lines[int(low[0])]}, stretch", f"{lam[low[0]]:g} must be > 0.2")
    return Curve(p.stem, t - t[0], lam, stress, su, tu, where, str(p))


def curve_csv_text(curve: Curve, stress: np.ndarray | None = None) -> str:
    """A curve as softbot's CSV with units (in the curve's own units): the converter for whitespace files."""
    s = curve.stress if stress is None else stress
    tf = unit_factor(curve.time_unit, "time", "time")
    out = io.StringIO()
    out.write(f"time [{curve.time_unit}],stretch,stress [{curve.stress_unit}]\n")
    for a, b, c in zip(curve.t / tf, curve.lam, s / curve.stress_factor, strict=True):
        out.write(f"{float(a)!r},{float(b)!r},{float(c)!r}\n")
    return out.getvalue()
