"""The one result protocol every analysis and every CLI command answers with.

A result says how it was computed (``method``), whether that worked (``converged``) and what a
reader must know before believing it (``flags``: each a named bound with its value, limit and
reason, e.g. a field past the coercive field). It serialises two ways only:

- ``to_dataset()`` → an ``xarray.Dataset``; every variable and coordinate carries ``attrs["units"]``
  (SI, "" for plain numbers), the dataset's attrs carry ``method``, ``converged`` and ``flags``
  (the flags as a JSON string, since NetCDF attributes cannot hold lists of records);
- ``to_json()`` → a JSON-ready ``dict`` (``json.dumps`` takes it with ``allow_nan=False``): numbers
  are plain floats, a non-finite number is ``None``, and ``method``, ``converged`` and ``flags``
  (a list of ``{name, value, limit, reason}``) are always present.

The protocol is structural (``typing.Protocol``): a result class need not import this module to be
one, and ``isinstance(r, Result)`` checks that it has the members.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

if TYPE_CHECKING:
    import xarray as xr


@dataclass(frozen=True)
class Flag:
    """A bound the answer is outside of (or close to), with why it matters and where it comes from."""

    name: str  # short identifier, e.g. "piezo_field"
    value: float  # SI
    limit: float  # SI
    reason: str  # one line a person reads: what the bound is, its source, what follows

    def as_dict(self) -> dict[str, Any]:
        return {"name": self.name, "value": finite_or_none(self.value), "limit": finite_or_none(self.limit),
                "reason": self.reason}


@runtime_checkable
class Result(Protocol):
    """What every analysis returns and every CLI command prints (see the module docstring)."""

    @property
    def method(self) -> str: ...

    @property
    def converged(self) -> Any: ...  # bool, or a bool array for a batch

    @property
    def flags(self) -> tuple[Flag, ...]: ...

    def to_dataset(self) -> xr.Dataset: ...

    def to_json(self) -> dict[str, Any]: ...


def finite_or_none(x: Any) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def json_ready(obj: Any) -> Any:
    """``obj`` with numpy scalars and arrays as Python numbers and lists, non-finite floats as None."""
    import numpy as np

    if isinstance(obj, Flag):
        return obj.as_dict()
    if isinstance(obj, Mapping):
        return {str(k): json_ready(v) for k, v in obj.items()}
    if isinstance(obj, str | bytes):
        return obj if isinstance(obj, str) else obj.decode()
    if isinstance(obj, bool | np.bool_):
        return bool(obj)
    if isinstance(obj, int | np.integer):
        return int(obj)
    if isinstance(obj, float | np.floating):
        return finite_or_none(obj)
    if isinstance(obj, np.ndarray):
        return json_ready(obj.tolist())
    if hasattr(obj, "__array__") and hasattr(obj, "shape"):  # a JAX array
        return json_ready(np.asarray(obj).tolist())
    if isinstance(obj, Sequence):
        return [json_ready(v) for v in obj]
    if obj is None:
        return None
    raise TypeError(f"not JSON-ready: {type(obj).__name__}")


def header(result: Any) -> dict[str, Any]:
    """The three members every ``to_json()`` starts with."""
    import numpy as np

    conv = np.asarray(result.converged)
    return {
        "method": result.method,
        "converged": bool(conv) if conv.ndim == 0 else conv.tolist(),
        "flags": [f.as_dict() for f in result.flags],
    }


def dataset_attrs(result: Any) -> dict[str, Any]:
    """The dataset attrs every ``to_dataset()`` carries (NetCDF-safe: strings and ints)."""
    import numpy as np

    conv = np.asarray(result.converged)
    return {
        "method": result.method,
        "converged": int(bool(np.all(conv))),
        "flags": json.dumps([f.as_dict() for f in result.flags]),
    }


def dumps(result_or_dict: Any) -> str:
    """The JSON text of a result (or of a dict made from results): valid JSON, never NaN."""
    d = result_or_dict.to_json() if isinstance(result_or_dict, Result) else result_or_dict
    return json.dumps(json_ready(d), allow_nan=False)
