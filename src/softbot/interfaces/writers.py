"""Every labelled file softbot writes from a result: one CSV writer (unit-labelled headers), one
NetCDF writer (and its Zarr twin for ``sweep --out F.zarr``), the sweep plot and the report's
payload/speed files. All go through ``interfaces/files.py``, so no half-written file is ever left
behind (a Zarr store is many files: ``interfaces/zarr_store.py`` says how it is kept whole). Studies
return results; this module is the only one that turns them into files.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from softbot.errors import InputError
from softbot.interfaces.files import atomic_savefig, atomic_write, atomic_write_text
from softbot.units import G

if TYPE_CHECKING:
    from softbot.studies.engines.sweep import SweepResult
    from softbot.studies.engines.table import Table


def label(name: str, unit: str) -> str:
    """A column or axis label: ``name [unit]``, the bare name for a plain number."""
    return f"{name} [{unit}]" if unit else name


def _cell(x: Any) -> str:
    text = str(x)
    if len(text) > 1 and text[0] == text[-1] == '"':
        return text  # quoted by the caller already
    return f'"{text.replace(chr(34), chr(39))}"' if any(c in text for c in ',"\n') else text


def csv_text(head: Sequence[str], rows: Iterable[Sequence[Any]]) -> str:
    """The one CSV layout: a header row, then one line per row (cells with a comma or quote quoted)."""
    return "".join(",".join(_cell(c) for c in r) + "\n" for r in [list(head), *rows])


def write_csv(path: str | os.PathLike[str], head: Sequence[str], rows: Iterable[Sequence[Any]]) -> None:
    atomic_write_text(path, csv_text(head, rows))


def write_netcdf(result: Any, path: str | os.PathLike[str]) -> None:
    """Any result's ``to_dataset()`` as NetCDF (scipy engine: no HDF5 needed)."""
    data = result.to_dataset().to_netcdf(engine="scipy")
    atomic_write(path, lambda f: f.write(bytes(data)))


def zarr_dataset(result: Any) -> Any:
    """A result's ``to_dataset()`` as a Zarr store keeps it: the same variables, coordinates and
    attributes, strings as variable-length strings (NumPy's fixed-width ones have no Zarr v3 data type
    in the spec; xarray reads them back as ``StringDType``, equal in value)."""
    ds = result.to_dataset()
    coords = {k: ds[k].variable.astype(object) for k in ds.coords if ds[k].dtype.kind in "US"}
    data = {k: ds[k].variable.astype(object) for k in ds.data_vars if ds[k].dtype.kind in "US"}
    return ds.assign_coords(coords).assign(data)


def grid_chunks(shape: Sequence[int], points: int) -> tuple[int, ...]:
    """Zarr chunks of about ``points`` grid points: whole trailing axes, then part of the next one (rows
    of the grid), 1 along the axes before."""
    out = [1] * len(shape)
    size = 1
    for i in range(len(shape) - 1, -1, -1):
        if size * shape[i] <= points:
            out[i] = shape[i]
            size *= shape[i]
        else:
            out[i] = max(1, points // size)
            break
    return tuple(out)


def write_zarr(result: Any, path: str | os.PathLike[str], points: int = 4096) -> None:
    """Any result's ``to_dataset()`` into the root group of the Zarr store ``path`` (made if missing,
    variables there replaced), chunked by about ``points`` grid points (``grid_chunks``; a curve's own
    axis whole). Not atomic: ``interfaces.zarr_store`` writes it only when the store's markers say every
    point is in, and keeps them until it is written, so a killed write is redone."""
    import warnings

    ds = zarr_dataset(result)
    dims = [a.name for a in result.axes]
    rows = dict(zip(dims, grid_chunks([ds.sizes[d] for d in dims], points), strict=True))
    enc = {k: {"chunks": tuple(rows.get(d, ds.sizes[d]) for d in ds[k].dims)} for k in ds.data_vars}
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*Zarr format 3 specification.*")
        ds.to_zarr(str(path), mode="a", encoding=enc, consolidated=False)


def write_result_json(result: Any, path: str | os.PathLike[str]) -> None:
    """Any result's ``to_json()`` as a JSON file (valid JSON: non-finite numbers as null)."""
    from softbot.results import dumps

    atomic_write_text(path, dumps(result) + "\n")


def write_result(result: Any, path: str | os.PathLike[str]) -> None:
    """A result to ``path``: NetCDF for ``.nc``, JSON for ``.json``."""
    if str(path).lower().endswith(".nc"):
        write_netcdf(result, path)
    else:
        write_result_json(result, path)


def sweep_csv_rows(result: SweepResult) -> tuple[list[str], list[list[str]]]:
    """A 1-D sweep as CSV: the axis, each output (unit-labelled), failed and why."""
    if len(result.axes) != 1:
        raise InputError("--out", "a CSV file holds one axis; use FILE.nc for an N-D sweep")
    a = result.axes[0]
    cols = [k for k in result.outputs if result.outputs[k].ndim == 1]
    head = [label(a.name, a.unit)] + [label(k, result.unit(k)) for k in cols] + ["failed", "reason"]
    rows = []
    for i in range(len(a.values)):
        row = [repr(a.label(i)) if not isinstance(a.label(i), str) else a.label(i)]
        for k in cols:
            x = result.outputs[k][i]
            if math.isnan(x):
                row.append("")
            elif k in result.bool_outputs:
                row.append("true" if x > 0.5 else "false")
            else:
                row.append(repr(float(x)))
        reason = str(result.reasons[i]).replace('"', "'")
        row += ["true" if result.failed[i] else "false", f'"{reason}"' if reason else ""]
        rows.append(row)
    return head, rows


def write_sweep_csv(result: SweepResult, path: str | os.PathLike[str]) -> None:
    write_csv(path, *sweep_csv_rows(result))


def table_csv(t: Table) -> str:
    """The look-up table, one row per design x voltage x load."""
    head = ["id", "D [mm]", "L [mm]", "lambda1", "voltage [kV]", "load [N]", "load [g]", "theta [deg]", "valid",
            "above_breakdown", "slack"]
    rows = (
        [int(id_), f"{t.D[i] * 1e3:g}", f"{t.L[i] * 1e3:g}", f"{t.lambda1[i]:g}", f"{v / 1e3:g}", f"{load:g}",
         f"{load / G * 1e3:.6g}",
         "" if np.isnan(t.theta[i, k, j]) else f"{np.degrees(t.theta[i, k, j]):.6f}", bool(t.valid[i, k, j]),
         bool(t.above_breakdown[i, k, j]), bool(t.slack[i, k, j])]
        for i, id_ in enumerate(t.ids) for k, v in enumerate(t.voltage) for j, load in enumerate(t.load)
    )
    return csv_text(head, rows)


def write_table_csv(t: Table, path: str | os.PathLike[str]) -> None:
    atomic_write_text(path, table_csv(t))


def plot_sweep(result: SweepResult, path: str, output: str | None = None) -> None:
    """Lines of the first axis, one per value of the second; further axes at their first value."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    candidates = [k for k in result.outputs if k not in result.bool_outputs]
    names = [output] if output else candidates[:2] or list(result.outputs)[:1]
    fig, axs = plt.subplots(1, max(len(names), 1), figsize=(6 * max(len(names), 1), 4.2), squeeze=False)
    a0 = result.axes[0]
    for ax, name in zip(axs[0], names, strict=False):
        data = result.outputs[name]
        nd = len(result.axes)
        sel = (slice(None),) + ((slice(None),) if nd > 1 else ()) + (0,) * max(nd - 2, 0)
        d = data[sel]
        if len(result.axes) == 1:
            ax.plot(a0.values, d, "o-")
        else:
            a1 = result.axes[1]
            for j, v in enumerate(a1.values):
                ax.plot(a0.values, d[:, j], "o-", label=f"{a1.name} = {v:g} {a1.unit}")
            ax.legend(fontsize=8)
        fails = result.failed[sel]
        if np.any(fails):
            xs = a0.values[np.nonzero(fails)[0]]
            ax.plot(xs, np.zeros_like(xs), "rx", label="failed")
        ax.set_xlabel(label(a0.name, a0.unit))
        ax.set_ylabel(label(name, result.unit(name)))
        ax.grid(alpha=0.3)
    if len(result.axes) > 2:
        fixed = ", ".join(f"{a.name} = {a.values[0]:g} {a.unit}" for a in result.axes[2:])
        fig.suptitle(f"{result.robot} ({fixed})", fontsize=10)
    else:
        fig.suptitle(result.robot, fontsize=10)
    fig.tight_layout()
    atomic_savefig(fig, path)
    plt.close(fig)


def write_payload_sweep(res: SweepResult, out: Path, measured: dict[float, float] | None = None) -> list[Path]:
    """Fundamental frequency against payload (the paper's Fig. 18): CSV and plot."""
    from softbot.interfaces.plots_frame import plot_lines

    m_g = res.axes[0].values
    cols = {"f_fem_hz": res.outputs["f1_hz"]}
    if "f_rayleigh_hz" in res.outputs:
        cols["f_rayleigh_hz"] = res.outputs["f_rayleigh_hz"]
    csv = out / "bristle_payload_sweep.csv"
    # the names say the units (payload_g, *_hz): the file's header as the report has always written it
    write_csv(csv, ["payload_g", *cols], ([f"{m:.4g}"] + [f"{cols[k][i]:.6g}" for k in cols]
                                          for i, m in enumerate(m_g)))
    png = out / "bristle_fig18_frequency_vs_payload.png"
    ys = {"FEM (frame), mode 1": cols["f_fem_hz"]}
    if "f_rayleigh_hz" in cols:
        reading = res.attrs.get("rayleigh_transverse", "normal")
        name = "Eq. 6 as printed" if reading in ("printed", "paper") else "normal component"
        ys[f"Rayleigh (six sub-systems, {name})"] = cols["f_rayleigh_hz"]
    pts: dict[str, tuple[Sequence[float], Sequence[float]]] | None = (
        {"measured speed peak (paper)": (list(measured), list(measured.values()))} if measured else None
    )
    plot_lines(str(png), m_g, ys, "payload m (g)", "fundamental frequency f_n (Hz)",
               "fundamental frequency versus payload (cf. paper Fig. 18)", points=pts)
    return [csv, png]


def write_speed_sweep(res: SweepResult, out: Path, measured: tuple[float, float] | None = None) -> list[Path]:
    """Speed against drive frequency per payload and waveform (the paper's Fig. 16): NetCDF and plot."""
    from softbot.interfaces.plots_frame import plot_lines

    nc = out / "bristle_speed_sweep.nc"
    write_netcdf(res, nc)
    png = out / "bristle_fig16_speed.png"
    assert res.inner is not None
    pay, wave = res.axes
    ys = {f"m = {m:.3g} g, {w}": res.outputs["speed_m_s"][i, j] * 1e3
          for i, m in enumerate(pay.values) for j, w in enumerate(wave.values)}
    pts: dict[str, tuple[Sequence[float], Sequence[float]]] | None = (
        {"measured peak, m = 0 (paper)": ([measured[0]], [measured[1] * 1e3])} if measured else None
    )
    plot_lines(str(png), res.inner.values, ys, "drive frequency f (Hz)", "speed v (mm/s)",
               "locomotion speed v = δx f (cf. paper Fig. 16)", points=pts)
    return [nc, png]
