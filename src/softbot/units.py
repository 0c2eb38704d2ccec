"""The one pint registry, and parsing of quantities typed by people into SI floats.

Everything inside softbot is SI (m, kg, s, N, V, Pa, rad). Units exist only at the boundary.

The registry (``ureg``, ``Q_``) is made on first use, not on import: importing pint and reading
its definitions costs about 0.4 s, which a ``softbot --help`` should not pay.
"""

from __future__ import annotations

import math
import re
import sys
import threading
from functools import lru_cache
from typing import TYPE_CHECKING, Any

from softbot.errors import InputError

# Standard gravity (3rd CGPM, 1901), m/s²: the one definition; a load given as a mass weighs m·G.
G = 9.80665

if TYPE_CHECKING:
    import numpy as np
    import pint

    ureg: pint.UnitRegistry
    Q_ = pint.UnitRegistry.Quantity

_REGISTRY: list[pint.UnitRegistry] = []
_REGISTRY_LOCK = threading.Lock()
_PINT_LOCK = threading.Lock()


def _pint() -> Any:
    """pint, imported without its dask support: pint imports dask whenever dask is installed (softbot's
    Dask sweeps install it), which costs 0.1-0.4 s on every unit parse, a refusal included, and softbot
    never makes pint quantities of dask arrays. A ``None`` in ``sys.modules`` is how the import system
    says "not available" (``importlib.util.find_spec`` then answers None); it is taken back at once.

    Under ``_PINT_LOCK``: a thread that finds pint in ``sys.modules`` while another is still importing
    it would get a half-made module (no ``UnitRegistry`` yet: the explorer's first walk and first chain
    answer, in two threads of a fresh server, once failed so), so one thread imports and the others
    wait; the ``import`` of a module another thread is importing waits for it as well."""
    with _PINT_LOCK:
        if "pint" not in sys.modules:
            hide = "dask" not in sys.modules
            if hide:
                sys.modules["dask"] = None  # type: ignore[assignment]
            try:
                import pint
            finally:
                if hide and sys.modules.get("dask", 0) is None:
                    del sys.modules["dask"]
        import pint

        return pint


def registry() -> pint.UnitRegistry:
    """softbot's one pint registry, made on the first call."""
    if not _REGISTRY:
        with _REGISTRY_LOCK:
            if not _REGISTRY:
                _REGISTRY.append(_new_registry())
    return _REGISTRY[0]


_DEFINITIONS: list[str] = []  # the folder keep_definitions names (none: pint parses its definitions each time)


def keep_definitions(folder: str | None) -> None:
    """Keep pint's parsed unit definitions in ``folder`` (None: nowhere), for the registry made after this
    call. ``softbot.configure`` calls it with ``configuration.units_dir``. Why: parsing pint's
    definitions took 0.27 s of every command that reads a quantity (a refusal included), loading them
    parsed 0.06 s (pint 0.25, 2-core machine)."""
    _DEFINITIONS[:] = [] if folder is None else [folder]


def _new_registry() -> pint.UnitRegistry:
    pint = _pint()
    if _DEFINITIONS:
        try:
            return pint.UnitRegistry(cache_folder=_DEFINITIONS[0], autoconvert_offset_to_baseunit=True)
        except Exception:  # pint writes its cache files in place, not atomically: one half-written by a
            _forget_definitions(_DEFINITIONS[0])  # process beside this one fails to load (UnpicklingError)
    return pint.UnitRegistry(autoconvert_offset_to_baseunit=True)


def _forget_definitions(folder: str) -> None:
    """The files pint keeps in ``folder`` (named by a SHA-1 of what they hold) removed, so that the next
    registry writes them anew; nothing else there is touched."""
    from pathlib import Path

    for f in Path(folder).glob("*"):
        if re.fullmatch(r"[0-9a-f]{40}\.(pickle|json)", f.name):
            f.unlink(missing_ok=True)


def __getattr__(name: str) -> Any:
    # ``from softbot.units import ureg, Q_`` still works: the registry is made then.
    if name == "ureg":
        return registry()
    if name == "Q_":
        return registry().Quantity
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


# Dimension names people use for fields, mapped to the SI unit softbot stores.
SI_UNITS: dict[str, str] = {
    "length": "m",
    "mass": "kg",
    "force": "N",
    "voltage": "V",
    "frequency": "Hz",
    "time": "s",
    "angle": "rad",
    "pressure": "Pa",
    "dimensionless": "",
    "density": "kg/m**3",
    "stiffness": "N/m",
    "field": "V/m",
    "mass_per_length": "kg/m",
    "inertia": "kg*m**2",
}

_NUMBER = re.compile(r"^\s*[-+]?(\d+(\.\d*)?|\.\d+)([eE][-+]?\d+)?\s*")


@lru_cache(maxsize=4096)
def _parse(text: str) -> pint.Quantity:
    return registry().Quantity(text)


# Accepted texts by (text, dimension): each data-file quantity (a material's moduli, a validity limit) is read
# on every model build, and pint's conversion is the bulk of a warm `softbot serve` answer. Only successes are
# kept (a refusal's message names its field); a float is immutable, so a shared hit is safe across threads.
_ACCEPTED: dict[tuple[str, str], float] = {}


def parse_quantity(text: str | float | int, dimension: str, field: str) -> float:
    """Parse ``"0.31 mm"`` (or ``"0.31mm"``) into an SI float of the given dimension.

    A bare number is accepted only for dimensionless fields and angles are never bare
    (``"30deg"`` or ``"0.5rad"``), so a unit can never be silently assumed.
    """
    if isinstance(text, str):
        hit = _ACCEPTED.get((text, dimension))
        if hit is not None:
            return hit
    value = _parse_quantity(text, dimension, field)
    if isinstance(text, str) and len(_ACCEPTED) < 65536:
        _ACCEPTED[(text, dimension)] = value
    return value


def _parse_quantity(text: str | float | int, dimension: str, field: str) -> float:
    if dimension not in SI_UNITS:
        raise KeyError(dimension)
    if isinstance(text, bool):
        raise InputError(field, f"expected a {dimension} quantity, got a boolean")
    if isinstance(text, int | float):
        if dimension != "dimensionless":
            raise InputError(field, f"needs a unit (a {dimension}, e.g. {_example(dimension)}), got {text!r}")
        value = float(text)
    else:
        s = str(text).strip()
        if not s:
            raise InputError(field, f"empty; expected a {dimension} such as {_example(dimension)}")
        if not _NUMBER.match(s):
            raise InputError(field, f"{s!r} must be a number with a unit, such as {_example(dimension)}")
        pint = _pint()

        try:
            q = _parse(s)
        except Exception:
            raise InputError(field, f"cannot read {s!r} as a {dimension} such as {_example(dimension)}") from None
        if not isinstance(q, pint.Quantity):
            q = registry().Quantity(float(q), "")
        if dimension == "dimensionless":
            if not q.dimensionless:
                raise InputError(field, f"must be a plain number, got {s!r}")
            value = float(q.to("").magnitude)
        else:
            if q.dimensionless and dimension != "angle":
                raise InputError(field, f"needs a unit (a {dimension}, e.g. {_example(dimension)}), got {s!r}")
            if dimension == "angle" and q.unitless:
                raise InputError(field, f"needs an angle unit (deg or rad), got {s!r}")
            try:
                value = float(q.to(SI_UNITS[dimension]).magnitude)
            except pint.DimensionalityError:
                raise InputError(field, f"{s!r} is not a {dimension} (e.g. {_example(dimension)})") from None
    if not math.isfinite(value):
        raise InputError(field, f"must be finite, got {text!r}")
    return value


def to_si(value: float, unit: str) -> float:
    """Convert a number in ``unit`` into SI (used for CSV columns whose header carries the unit)."""
    return float(registry().Quantity(value, unit).to_base_units().magnitude)


def unit_factor(unit: str, dimension: str, field: str) -> float:
    """The factor that turns a number in ``unit`` into SI of ``dimension``; raises InputError."""
    if dimension == "dimensionless" and unit.strip() in ("", "1", "-"):
        return 1.0
    try:
        q = registry().Quantity(1.0, unit)
        return float(q.to(SI_UNITS[dimension]).magnitude)
    except Exception:
        raise InputError(field, f"unit {unit!r} is not a {dimension} unit (e.g. {_example(dimension)})") from None


def parse_range(text: str, dimension: str, field: str) -> np.ndarray:
    """Parse ``"0:2.8:0.1kV"`` (start:stop:step, stop included) or ``"1,3,6g"`` into SI values.

    A unit written once at the end applies to every number; each number may also carry its own.
    """
    import numpy as np

    s = str(text).strip()
    if not s:
        raise InputError(field, "empty; expected start:stop:step or a list a,b,c with a unit")
    if ":" in s:
        parts = s.split(":")
        if len(parts) != 3:
            raise InputError(field, f"range {s!r} must be start:stop:step, e.g. 0:2.8:0.1kV")
        unit = _trailing_unit(parts[-1])
        start, stop, step = (parse_quantity(_with_unit(p, unit), dimension, field) for p in parts)
        if step <= 0:
            raise InputError(field, f"step must be positive in {s!r}")
        if stop < start:
            raise InputError(field, f"empty range {s!r}: stop is below start")
        n = int(math.floor((stop - start) / step + 1e-9)) + 1
        if n > 1_000_000:
            raise InputError(field, f"range {s!r} has {n} points; at most 1,000,000 are allowed")
        return start + step * np.arange(n)
    parts = [p for p in s.split(",")]
    if any(not p.strip() for p in parts):
        raise InputError(field, f"list {s!r} has an empty entry")
    unit = _trailing_unit(parts[-1])
    return np.array([parse_quantity(_with_unit(p, unit), dimension, field) for p in parts])


def _trailing_unit(last: str) -> str:
    m = _NUMBER.match(last)
    return last[m.end():].strip() if m else ""


def _with_unit(part: str, unit: str) -> str:
    part = part.strip()
    m = _NUMBER.match(part)
    if m and m.end() == len(part) and unit:
        return f"{part} {unit}"
    return part


def _example(dimension: str) -> str:
    return {
        "length": "'0.31 mm'",
        "mass": "'3 g'",
        "force": "'0.1 N'",
        "voltage": "'2.8 kV'",
        "frequency": "'23 Hz'",
        "time": "'10 ms'",
        "angle": "'30 deg'",
        "pressure": "'50 GPa'",
        "dimensionless": "'1.5'",
        "density": "'1050 kg/m^3'",
        "stiffness": "'59.7 N/m'",
        "field": "'80 V/um'",
        "mass_per_length": "'0.03 kg/m'",
        "inertia": "'1e-6 kg*m^2'",
    }[dimension]


def _as_text(value: Any) -> str:
    """A robot file's value as the text a flag takes: "0.31 mm", 2.1 -> "2.1", a list -> "a, b, c"."""
    if isinstance(value, list):
        return ", ".join(_as_text(v) for v in value)
    return str(value)


def voltage_ramp(text: Any, field: str = "--voltage") -> np.ndarray:
    """Voltages (V) of a ramp, a value or a list (a flag's text or a robot file's value), all >= 0 and
    increasing."""
    import numpy as np

    v = parse_range(_as_text(text), "voltage", field)
    if np.any(v < 0):
        raise InputError(field, f"voltages must be >= 0, got {text!r}")
    if np.any(np.diff(v) <= 0):
        raise InputError(field, f"voltages must increase along the ramp, got {text!r}")
    return v


def tip_loads(text: Any, field: str = "--load") -> np.ndarray:
    """Tip loads as masses ("1,3,6g": their weights) or forces ("0.01,0.03N"), in newtons, each >= 0."""
    import numpy as np

    text = _as_text(text)
    try:
        vals = parse_range(text, "mass", field) * G
    except InputError:
        try:
            vals = parse_range(text, "force", field)
        except InputError:
            raise InputError(
                field, f"cannot read {text!r} as masses (e.g. '3g', '1,3,6g') or forces ('0.03N')"
            ) from None
    if np.any(vals < 0):
        raise InputError(field, f"loads must be >= 0, got {text!r}")
    return vals
