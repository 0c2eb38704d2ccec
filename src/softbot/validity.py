"""The validity envelope of every model, read from ``softbot/data/validity/*.toml``.

Each file is one model family (``blocks``, ``piezo``, ``frame``): the quantities its bounds name (with
their dimension) and the bounds, each with its reason and source. Two kinds of bound:

- ``impossible``: the input cannot describe a real device (a rod wider than its cap, a negative
  length). ``check`` raises ``InputError`` naming the field: the CLI prints one line and exits 2.
- ``validity``: the device exists but the model no longer describes it (past the superelastic
  strain, past the coercive field, beyond the calibrated range). ``check`` returns a ``Flag`` for it;
  the answer is given with the flag, never silently.

Values are SI floats of the named quantities; a quantity absent from ``values`` is not checked, nor a
bound whose ``limit_of`` quantity is absent, nor a NaN (a NaN answer is the caller's to explain). A
value may also be a sequence or array (a sweep): an impossible bound refuses if any element crosses
it, a validity bound gives one flag with the worst element.

This module is base layer: it imports only ``softbot.units``, ``softbot.errors``, ``softbot.results``
and the standard library (no JAX, no numpy), so a refusal costs no import of either. The helpers at
the end compute the checked quantities from model numbers (plain floats; numpy arrays work too).
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from typing import Any

from softbot.errors import InputError
from softbot.results import Flag
from softbot.units import SI_UNITS, parse_quantity

KINDS = ("impossible", "validity")
SIDES = ("max", "min")


@dataclass(frozen=True)
class Quantity:
    name: str
    dimension: str  # a key of softbot.units.SI_UNITS
    description: str

    @property
    def unit(self) -> str:
        """The SI unit values of this quantity are given in ("" for plain numbers)."""
        return SI_UNITS[self.dimension]


@dataclass(frozen=True)
class Bound:
    """One bound of a family's envelope (see the module docstring and data/validity/blocks.toml)."""

    family: str
    name: str
    quantity: Quantity
    kind: str  # "impossible" or "validity"
    side: str  # "max": value <= limit; "min": value >= limit
    limit_text: str | None  # the limit as written, with its unit ("9 mm"), or None with limit_of
    limit_of: Quantity | None  # the quantity whose value is the limit (e.g. a material's breakdown field)
    open: bool  # True: the limit itself is outside (value < limit, or value > limit)
    reason: str
    source: str

    @property
    def limit(self) -> float | None:
        """The fixed limit in SI (None where the limit is another quantity's value)."""
        if self.limit_text is None:
            return None
        return parse_quantity(self.limit_text, self.quantity.dimension, f"{self.family}.{self.name}.limit")

    def limit_for(self, values: Mapping[str, Any]) -> float | None:
        """The limit that applies to ``values`` (None if it is another quantity's and that is absent)."""
        if self.limit_of is None:
            return self.limit
        ref = values.get(self.limit_of.name)
        return None if ref is None else float(ref)

    def crossed(self, value: float, limit: float) -> bool:
        """Whether ``value`` lies outside this bound (False for NaN: not checkable)."""
        if self.side == "max":
            return value >= limit if self.open else value > limit
        return value <= limit if self.open else value < limit

    def requirement(self, limit: float, display: bool = False) -> str:
        """'<= 0.009 m', '> 0 m', '<= breakdown_field = 8e+07 V/m': what a value must be (``display``: in
        the unit the flag lines show, ``shown``: '<= breakdown_field = 80 V/um')."""
        op = {("max", False): "<=", ("max", True): "<", ("min", False): ">=", ("min", True): ">"}[
            (self.side, self.open)]
        lim = self.shown(limit) if display else _show(limit, self.quantity.unit)
        return f"{op} {self.limit_of.name} = {lim}" if self.limit_of is not None else f"{op} {lim}"

    def shown(self, x: float) -> str:
        """An SI number of this bound as a person reads it: in ``display_unit``'s unit ('107.8 V/um', '3.5 kV',
        '12%'), the one a flag's line, its reason and the explorer's badge all use."""
        unit, k = _display(self)
        return f"{x * k:.4g} {unit}" if unit and unit != "%" else f"{x * k:.4g}{unit}"


def families() -> tuple[str, ...]:
    """The families that have an envelope file, sorted."""
    return tuple(sorted(_load()))


def bounds(family: str) -> tuple[Bound, ...]:
    """Every bound of one family, in file order."""
    data = _load()
    if family not in data:
        raise KeyError(f"no validity envelope for {family!r}; known: {', '.join(sorted(data))}")
    return data[family][1]


def quantities(family: str) -> dict[str, Quantity]:
    """The quantities a family's bounds name."""
    bounds(family)  # the KeyError for an unknown family
    return dict(_load()[family][0])


def check(family: str, values: Mapping[str, Any], fields: Mapping[str, str] | None = None) -> tuple[Flag, ...]:
    """Check SI ``values`` of named quantities against a family's envelope.

    Raises ``InputError(field, "... must be ... (reason)")`` for the first impossible bound crossed,
    the field being ``fields[quantity]`` (e.g. ``{"rod_diameter": "--D"}``) or the quantity's name.
    Returns one ``Flag`` (name, value, limit, reason) per validity bound crossed, in file order.
    A name in ``values`` that the family does not know is an error of the caller (KeyError), so a
    misspelt quantity cannot go unchecked.
    """
    known = quantities(family)
    unknown = sorted(set(values) - set(known))
    if unknown:
        raise KeyError(f"{family}: unknown quantities {unknown}; known: {', '.join(sorted(known))}")
    fields = fields or {}
    flags: list[Flag] = []
    for b in bounds(family):
        if b.quantity.name not in values:
            continue
        limit = b.limit_for(values)
        if limit is None or math.isnan(limit):
            continue
        worst = _worst(b, _floats(values[b.quantity.name]), limit)
        if worst is None:
            continue
        shown = _show(worst, b.quantity.unit)
        if b.kind == "impossible":
            field = fields.get(b.quantity.name, b.quantity.name)
            raise InputError(field, f"{shown} must be {b.requirement(limit)} ({b.reason})")
        # the flag's value and limit stay SI (the JSON's); its reason reads as its line does, in display units
        flags.append(Flag(
            name=b.name, value=worst, limit=limit,
            reason=f"{b.quantity.name} = {b.shown(worst)}, must be {b.requirement(limit, display=True)}: "
                   f"{b.reason} (source: {b.source})",
        ))
    return tuple(flags)


def _worst(b: Bound, xs: list[float], limit: float) -> float | None:
    """The element of ``xs`` furthest outside the bound, or None if none crosses it."""
    out = [x for x in xs if not math.isnan(x) and b.crossed(x, limit)]
    if not out:
        return None
    return max(out) if b.side == "max" else min(out)


def _floats(v: Any) -> list[float]:
    if hasattr(v, "ravel") and hasattr(v, "tolist"):  # numpy (or JAX) array, without importing numpy
        v = v.ravel().tolist()
    if isinstance(v, Iterable) and not isinstance(v, str | bytes):
        return [float(x) for x in v]
    return [float(v)]


def _show(x: float, unit: str) -> str:
    return f"{x:.4g} {unit}" if unit else f"{x:.4g}"


@lru_cache(maxsize=1)
def _load() -> dict[str, tuple[dict[str, Quantity], tuple[Bound, ...]]]:
    out: dict[str, tuple[dict[str, Quantity], tuple[Bound, ...]]] = {}
    folder = resources.files("softbot") / "data" / "validity"
    for item in sorted(folder.iterdir(), key=lambda p: p.name):
        if item.name.endswith(".toml"):
            family, qs, bs = _read(item.name, tomllib.loads(item.read_text(encoding="utf-8")))
            if family in out:
                raise RuntimeError(f"validity family {family!r} is defined twice (in {item.name})")
            out[family] = (qs, bs)
    return out


def _read(file: str, data: dict[str, Any]) -> tuple[str, dict[str, Quantity], tuple[Bound, ...]]:
    """One envelope file, checked as it is read: a malformed entry is a RuntimeError naming it."""
    family = str(data.get("family", file.removesuffix(".toml")))
    qs: dict[str, Quantity] = {}
    for qname, q in data.get("quantities", {}).items():
        if q.get("dimension") not in SI_UNITS:
            raise RuntimeError(f"{file}: quantity {qname!r} has no known dimension ({q.get('dimension')!r})")
        qs[qname] = Quantity(qname, q["dimension"], str(q.get("description", "")))
    bs: list[Bound] = []
    for i, e in enumerate(data.get("bound", [])):
        where = f"{file}: bound {e.get('name', i)!r}"
        for key in ("name", "quantity", "kind", "side", "reason", "source"):
            if not str(e.get(key, "")).strip():
                raise RuntimeError(f"{where} has no {key}")
        if e["kind"] not in KINDS or e["side"] not in SIDES:
            raise RuntimeError(f"{where}: kind must be one of {KINDS} and side one of {SIDES}")
        if e["quantity"] not in qs:
            raise RuntimeError(f"{where} bounds an undeclared quantity {e['quantity']!r}")
        if ("limit" in e) == ("limit_of" in e):
            raise RuntimeError(f"{where} needs exactly one of limit and limit_of")
        ref = None
        if "limit_of" in e:
            ref = qs.get(e["limit_of"])
            if ref is None or ref.dimension != qs[e["quantity"]].dimension:
                raise RuntimeError(f"{where}: limit_of must name a declared quantity of the same dimension")
        b = Bound(
            family=family, name=e["name"], quantity=qs[e["quantity"]], kind=e["kind"], side=e["side"],
            limit_text=str(e["limit"]) if "limit" in e else None, limit_of=ref, open=bool(e.get("open", False)),
            reason=str(e["reason"]).strip(), source=str(e["source"]).strip(),
        )
        if any(o.name == b.name for o in bs):
            raise RuntimeError(f"{where} is defined twice")
        bs.append(b)
    return family, qs, tuple(bs)


# --- the checked quantities from model numbers (plain floats or numpy arrays; no JAX) ---------------


def niti_bending_strain(D: Any, theta: Any, L: Any) -> Any:
    """Largest bending strain in a rod bent uniformly through ``theta`` over ``L``: (D/2) κ, κ = θ/L
    (the rods bend as one arc, Eq. 22's E I θ²/2L)."""
    return 0.5 * D * abs(theta) / L


def cap_bore(d_cap: float, h: float) -> float:
    """The widest rod the cap can seat: its axis is ``h`` from the cap axis, so D ≤ d_cap − 2h."""
    return d_cap - 2.0 * h


def cap_fraction(L: Any, L_rigid: float) -> Any:
    """The caps' share of a block's centreline length, L_rigid / (L + 2 L_rigid) (paper: about 17 %)."""
    return L_rigid / (L + 2.0 * L_rigid)


def slenderness(L: Any, D: Any) -> Any:
    return L / D


def piezo_field(voltage: Any, thickness: float) -> Any:
    """Field amplitude across a patch: |U0| / h (a sine reverses it every half-cycle)."""
    return abs(voltage) / thickness


def deflection_ratio(deflection: Any, thickness: float) -> Any:
    return abs(deflection) / thickness


def step_ratio(omega: Any, frequency: float, steps_per_cycle: int) -> Any:
    """ω h with the time step h = 1 / (f · steps_per_cycle) (ω in rad/s)."""
    return omega / (frequency * steps_per_cycle)


# --- one short line per flag, for tables (the full reason and source stay in --json) ----------------

_DISPLAY: dict[str, tuple[str, float]] = {  # dimension -> (unit shown, factor from SI) where no limit text says
    "length": ("mm", 1e3), "mass": ("g", 1e3), "force": ("N", 1.0), "voltage": ("V", 1.0),
    "frequency": ("Hz", 1.0), "time": ("s", 1.0), "angle": ("deg", 180.0 / math.pi), "pressure": ("kPa", 1e-3),
    "field": ("V/um", 1e-6), "dimensionless": ("", 1.0),
}
_UNIT_WORDS = {"gram_force": "g", "percent": "%", "um": "um", "micrometer": "um"}


def bound_named(name: str) -> Bound | None:
    """The validity bound a flag of this name comes from (None for flags no envelope file defines)."""
    for fam in families():
        for b in bounds(fam):
            if b.name == name:
                return b
    return None


def _display(b: Bound) -> tuple[str, float]:
    """The unit a bound's numbers are shown in: the one its limit is written with, else the dimension's."""
    if b.limit_text is not None:
        parts = b.limit_text.split(None, 1)
        try:
            number = float(parts[0])
        except ValueError:
            number = 0.0
        si = b.limit
        if len(parts) == 2 and number != 0.0 and si:
            return _UNIT_WORDS.get(parts[1].strip(), parts[1].strip()), number / si
    return _DISPLAY.get(b.quantity.dimension, ("", 1.0))


def display_unit(name: str) -> tuple[str, float] | None:
    """``(unit, factor from SI)`` a flag of this name is shown in (``short_line``'s, the unit its bound's
    limit is written with, else its dimension's), or None for a flag no envelope file defines."""
    b = bound_named(name)
    return None if b is None else _display(b)


def short_line(flag: Flag, width: int = 120) -> str:
    """``flag NAME: VALUE against limit LIMIT — what it means``, at most ``width`` characters."""
    b = bound_named(flag.name)
    if b is not None:
        op = {("max", False): "<=", ("max", True): "<", ("min", False): ">=", ("min", True): ">"}[(b.side, b.open)]
        head = f"flag {flag.name}: {b.quantity.name} = {b.shown(flag.value)}, must be {op} {b.shown(flag.limit)}"
        # a caller's context before the envelope's own words ("under its own weight and payload: ...")
        what = b.reason if flag.reason.startswith(b.quantity.name) or not flag.reason else flag.reason
    else:
        shown = [f"{x:.4g}" for x in (flag.value, flag.limit)]
        finite = [math.isfinite(x) for x in (flag.value, flag.limit)]
        head = f"flag {flag.name}" + (f": {shown[0]} against limit {shown[1]}" if all(finite) else
                                      f": {shown[0]}" if finite[0] else "")
        what = flag.reason
    line = f"{head} ({_first_clause(what)})"
    if len(line) > width:
        room = width - len(head) - 4
        cut = _first_clause(what)[:max(room, 0)].rsplit(" ", 1)[0].rstrip(" ,")
        line = f"{head} ({cut} …)" if room > 12 else head
    return line[:width]


def _first_clause(text: str) -> str:
    for sep in (": ", "; "):
        if sep in text:
            text = text.split(sep, 1)[0]
    return text.strip().rstrip(".")


@dataclass(frozen=True)
class Envelope:
    """A validity family as a value (a robot kind names its own: ``softbot.studies.kinds.registry``):
    ``FRAME.check(values, fields)`` is ``check("frame", values, fields)``."""

    family: str

    def check(self, values: Mapping[str, Any], fields: Mapping[str, str] | None = None) -> tuple[Flag, ...]:
        return check(self.family, values, fields)

    def bounds(self) -> tuple[Bound, ...]:
        return bounds(self.family)


FRAME = Envelope("frame")  # frames and the walking robots on them (data/validity/frame.toml)
BLOCKS = Envelope("blocks")  # DEA/NiTi blocks, chains and grippers (data/validity/blocks.toml)
PIEZO = Envelope("piezo")  # piezo patches (data/validity/piezo.toml)
