"""A sweep's results read for the sweep page: its axes and every numeric output, as lists the page slices
(one output against one axis, the other axes held at a chosen value). Either a NetCDF a page uploads (what
``softbot sweep --out FILE.nc`` writes), or a result the server was started on (``softbot serve FOLDER``:
each ``*.nc`` and each finished ``*.zarr`` store in it, what ``softbot sweep``/``softbot design --out``
write), named by the page, never by a path."""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

from softbot.errors import InputError

MAX_VALUES = 2_000_000  # numbers sent to a page at once; a larger landscape is for xarray, not a browser


def read_sweep(data: bytes, name: str = "file") -> dict[str, Any]:
    """An uploaded NetCDF."""
    import xarray as xr

    if not data:
        raise InputError(name, "is empty; give a NetCDF file that softbot sweep wrote")
    try:
        ds = xr.open_dataset(io.BytesIO(data), engine="scipy").load()
    except Exception as exc:
        raise InputError(name, f"not a NetCDF file softbot can read ({type(exc).__name__}: {exc})"[:300]) from None
    return _answer(ds, name)


def result_files(paths: list[Path]) -> dict[str, Path]:
    """The sweep and design results the page may open, by name (``legs.nc``, ``landscape.zarr``): the
    ``*.nc`` files and ``*.zarr`` stores given or in the folders given."""
    out: dict[str, Path] = {}
    for p in paths:
        found = sorted([*p.glob("*.nc"), *p.glob("*.zarr")]) if p.is_dir() and p.suffix != ".zarr" else [p]
        for f in found:
            if f.suffix in (".nc", ".zarr") and f.exists():
                out.setdefault(f.name, f)
    return out


def read_result(path: Path) -> dict[str, Any]:
    """A served ``.nc`` file or ``.zarr`` store. A store whose sweep has not finished holds its points in
    its ``points`` group, not yet the grid: refused, saying so (``softbot sweep --resume`` finishes it)."""
    import xarray as xr

    name = path.name
    if path.suffix == ".zarr":
        import warnings

        if (path / "points").is_dir():
            raise InputError(name, "this sweep has not finished (its points are still in the store's points group); "
                                   "finish it with --resume, or read the points with "
                                   "xarray.open_zarr(..., group='points')")
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                ds = xr.open_zarr(str(path)).load()
        except Exception as exc:
            raise InputError(name, f"not a Zarr store softbot can read ({type(exc).__name__}: {exc})"[:300]) from None
        return _answer(ds, name)
    try:
        return read_sweep(path.read_bytes(), name)
    except OSError as exc:
        raise InputError(name, f"cannot read it: {exc.strerror or exc}") from None


def _answer(ds: Any, name: str) -> dict[str, Any]:
    import json

    import numpy as np

    from softbot.results import dumps

    dims = list(ds.dims)
    outputs = {k: v for k, v in ds.data_vars.items() if np.issubdtype(v.dtype, np.number) and v.ndim >= 1}
    if not dims or not outputs:
        raise InputError(name, "has no axes or no numeric outputs: not a sweep")
    if sum(int(v.size) for v in outputs.values()) > MAX_VALUES:
        raise InputError(name, f"more than {MAX_VALUES} numbers; open it with xarray")
    axes = {d: {"values": _axis_values(ds, d), "units": str(ds[d].attrs.get("units", "")) if d in ds.coords else ""}
            for d in dims}
    out = {k: {"dims": list(v.dims), "units": str(v.attrs.get("units", "")),
               "values": np.asarray(v.values, dtype=float)} for k, v in outputs.items()}
    answer = {"axes": axes, "outputs": out, "attrs": {k: str(v) for k, v in ds.attrs.items()}}
    return {"answer": json.loads(dumps(answer)), "view": {}}


def _axis_values(ds: Any, d: str) -> Any:
    """An axis's values as numbers; a word axis (a material, a choice) by its position, as its words are
    not plotted against."""
    import numpy as np

    if d not in ds.coords or not np.issubdtype(ds[d].dtype, np.number):
        return np.arange(ds.sizes[d])
    return np.asarray(ds[d].values, dtype=float)
