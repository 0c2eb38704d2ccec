"""``softbot sweep ... --out F.zarr``: the output is a chunked Zarr store, and the store is itself the
sweep's resumable store (``softbot.studies.engines.sweep.PointStore``).

Layout. A sweep's grid may be N-D, and ``run_sweep`` hands its points out in chunks of ``--chunk``
consecutive *flat* indices, which are not rectangular regions of the grid. So while the sweep runs its
points live in a group ``F.zarr/points`` along one flat dimension ``point`` (the flat index into the
grid, C order), Zarr-chunked by ``--chunk``: one finished chunk of points is one region
``point[c*chunk:(c+1)*chunk]``, one Zarr chunk of each variable, and never shares a Zarr chunk with
another. Each axis of the grid is a coordinate along ``point`` (its value at every point, with its
``units`` and ``field``), beside every output (a curve output has its own extra axes ``NAME_axisJ``; a
boolean output is 0/1 with ``kind = bool``, as in ``SweepStore``), ``failed``, ``reason`` and
``finished`` (1 where the point's chunk has been written). A reader may open it while the sweep runs,
``xr.open_zarr("F.zarr", group="points")``, and see the finished points. When the last chunk is in,
the grid-shaped result (``SweepResult.to_dataset()``, the same dataset the ``.nc`` output holds, via
``writers.write_zarr``) is written into the root group, then the ``points`` group and the markers are
removed and the metadata consolidated: the finished store, ``xr.open_zarr("F.zarr")``, is the labelled
grid of the ``.nc`` (values, coordinates, attributes with units, ``failed``, ``reason``). What differs
is the storage only: strings (``reason``, a word axis) are Zarr variable-length strings, which xarray
reads back as NumPy's ``StringDType`` (the ``.nc`` gives ``object``); their values are equal.
The alternative, chunks that are rows of the grid, would tie ``--chunk`` to the grid's last axis.

Atomicity. A chunk of points is many files (one per variable, plus metadata). zarr-python 3.1 writes
each file beside and renames it, but a SIGKILL between two of them leaves a chunk half written, and
other zarr versions and stores promise nothing. So which chunks are finished is recorded by separate
marker files, ``F.zarr/.sweep/chunk-<c>.json`` (the flat points written there), each written
atomically (``interfaces.files.atomic_write_text``) *after* the chunk's data; a chunk without a marker
is not finished, whatever its data say, and ``--resume`` computes its points again. A chunk is always
written whole (every variable, every point of its region, NaN or "" where unfinished), so Zarr never
reads a possibly torn chunk to merge into it; if a chunk has to be rewritten with more points (parts not
aligned with the store's chunks), its marker is removed first and written again after. Leftover
``*.partial`` files of a killed zarr write are removed on resume.

``.sweep`` also holds what every kept run has (``sweep_store.KeptRun``, shared with ``SweepStore``):
``manifest.json`` (the sweep's spec: a different sweep to the same store is refused, a kept run is
never overwritten without ``--resume``) and ``lock`` (the flock claim of a live run). ``.sweep`` carries
a ``zarr.json`` of an empty group so that Zarr takes it for a node and lists no unknown objects. One
thing differs from ``SweepStore``: the store is the output, so a second run to an ``F.zarr`` a live run
holds is refused (``SweepStore`` lets it go on keeping nothing, its output written whole at the end).
A resumed run uses the store's chunk size, whatever ``--chunk`` says.

Chunks computed on Dask workers (``--workers``) come back to this process as they finish and are
written here, one writer; the store holds the same values either way. Zarr is imported only here, and
this module only for ``--out F.zarr``.
"""

from __future__ import annotations

import contextlib
import json
import shutil
import warnings
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from softbot.errors import InputError
from softbot.interfaces.files import atomic_write_text
from softbot.interfaces.sweep_store import Chunk, KeptRun, chunk_records, records_chunk

MARKS = ".sweep"  # markers, manifest and lock, inside the store
POINTS = "points"  # the flat group of the running sweep
_FIXED = ("failed", "reason", "finished")  # the points group's variables besides the outputs
_GROUP = json.dumps({"zarr_format": 3, "node_type": "group", "attributes": {}})


@contextlib.contextmanager
def _quiet() -> Iterator[None]:
    """Without zarr's notes that consolidated metadata and some data types are not yet in the v3 spec, and
    that the files in ``.sweep`` are no Zarr nodes (met when zarr walks the store to consolidate it)."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*not recognized as a component of a Zarr hierarchy.*")
        warnings.filterwarnings("ignore", message=".*Zarr format 3 specification.*")
        warnings.filterwarnings("ignore", message=".*does not have a Zarr V3 specification.*")
        yield


class ZarrStore(KeptRun):
    """The sweep's points in ``F.zarr`` as they finish (see the module docstring)."""

    def __init__(self, folder: Path, spec: dict[str, Any]):
        super().__init__(folder, spec)
        self.path = self.folder.parent
        self.chunk = 0  # points per Zarr chunk (``prepare``)
        self.n = 0
        self._names: list[str] = []  # the outputs in the points group, in the order first met
        self._shapes: dict[str, tuple[int, ...]] = {}
        self._bools: set[str] = set()

    @staticmethod
    def folder_for(output: str | Path) -> Path:
        return Path(output) / MARKS

    @property
    def where(self) -> Path:
        return self.path

    @classmethod
    def _check(cls, output: str | Path) -> None:
        path = Path(output)
        if path.exists() and not path.is_dir():
            raise InputError("--out", f"{str(path)!r} exists and is not a Zarr store (a folder)")
        if path.is_dir() and any(path.iterdir()) and not (path / "zarr.json").exists() \
                and not (path / MARKS).exists():
            raise InputError("--out", f"{str(path)!r} is a folder that is not a Zarr store: not overwritten")

    def _start(self) -> None:
        """A fresh store: an earlier finished store at this path (or the leftovers of one) goes."""
        for p in self.path.iterdir():
            if p.name != MARKS:
                shutil.rmtree(p) if p.is_dir() else p.unlink()
        for p in self.folder.iterdir():
            if p.name != "lock":
                p.unlink()
        atomic_write_text(self.folder / "zarr.json", _GROUP)

    @classmethod
    def claim(cls, output: str | Path, spec: dict[str, Any], resume: bool) -> ZarrStore:
        store: ZarrStore | None = super().claim(output, spec, resume)
        assert store is not None  # _busy refuses a store a live run holds
        return store

    @classmethod
    def open(cls, output: str | Path, spec: dict[str, Any], resume: bool) -> ZarrStore:
        store: ZarrStore = super().open(output, spec, resume)
        return store

    @classmethod
    def _busy(cls, output: str | Path) -> None:
        raise InputError("--out", f"{str(output)!r} is being written by a run that is still going: wait for it "
                                  "to finish, or write to another --out")

    # --- the points group ---

    def _ready(self) -> Path:
        return self.folder / "points.json"

    def prepare(self, axes: list[Any], chunk: int) -> None:
        """The points group for the grid of ``axes``, chunked by ``chunk`` points: made on a fresh start,
        or the kept one (and its chunk size) on resume."""
        import math

        n = int(math.prod(len(a.values) for a in axes))
        if self._ready().exists():
            info = json.loads(self._ready().read_text())
            if int(info["n"]) != n:
                raise RuntimeError(f"sweep store {self.path}: {info['n']} points kept, the sweep has {n}")
            self.n, self.chunk = n, int(info["chunk"])
            self._clean_partials()
            import xarray as xr

            with xr.open_zarr(self.path, group=POINTS, consolidated=False, chunks=None) as ds:
                listed = [k for k in json.loads(ds.attrs.get("outputs", "[]")) if k in ds]
                # an output made by a run killed before it listed it is kept too (never made twice)
                self._names = listed + [k for k in ds.data_vars if k not in listed and k not in _FIXED]
                self._shapes = {k: tuple(ds[k].shape[1:]) for k in self._names}
                self._bools = {k for k in self._names if ds[k].attrs.get("kind") == "bool"}
            return
        import xarray as xr

        self.n, self.chunk = n, int(min(chunk, n))
        shape = tuple(len(a.values) for a in axes)
        flat = np.unravel_index(np.arange(n), shape)
        coords: dict[str, Any] = {"point": ("point", np.arange(n, dtype=np.int64))}
        for a, idx in zip(axes, flat, strict=True):
            vals = a.values[idx]
            coords[a.name] = ("point", vals.astype(object) if vals.dtype.kind in "OUS" else vals,
                              {"units": a.unit, "field": a.path})
        data = {"failed": ("point", np.zeros(n, np.int8), {"kind": "1 where the model raised; see reason"}),
                "reason": ("point", np.full(n, "", dtype=object)),
                "finished": ("point", np.zeros(n, np.int8), {"kind": "1 where the point's chunk is written"})}
        ds = xr.Dataset(data, coords=coords, attrs={
            "softbot": "sweep points (running; the grid replaces them when the sweep ends)",
            "grid": json.dumps({a.name: len(a.values) for a in axes}), "chunk": self.chunk, "outputs": "[]"})
        enc = {k: {"chunks": (self.chunk,)} for k in ds.variables}
        try:
            with _quiet():
                ds.to_zarr(self.path, group=POINTS, mode="w", encoding=enc, consolidated=True)
            atomic_write_text(self._ready(), json.dumps({"n": n, "chunk": self.chunk}))
        except OSError as exc:
            raise InputError("--out", f"cannot write to {str(self.path)!r}: {exc.strerror or exc}") from None

    def _clean_partials(self) -> None:
        for p in self.path.rglob("*.partial"):  # a zarr file write killed before its rename
            p.unlink(missing_ok=True)

    def _add_outputs(self, c: Chunk) -> None:
        import xarray as xr

        new = [k for k in c.outputs if k not in self._names]
        if not new:
            return
        data: dict[str, Any] = {}
        enc: dict[str, Any] = {}
        for k in new:
            shape = tuple(c.outputs[k].shape[1:])
            dims = ("point", *(f"{k}_axis{j}" for j in range(1, len(shape) + 1)))
            data[k] = (dims, np.full((self.n, *shape), np.nan), {"kind": "bool"} if k in c.bools else {})
            enc[k] = {"chunks": (self.chunk, *shape)}
            self._shapes[k] = shape
            if k in c.bools:
                self._bools.add(k)
        self._names += new
        ds = xr.Dataset(data, attrs={"outputs": json.dumps(self._names)})
        with _quiet():
            ds.to_zarr(self.path, group=POINTS, mode="a", encoding=enc, consolidated=True)

    def _marker(self, c: int) -> Path:
        return self.folder / f"chunk-{c:09d}.json"

    def _marked(self) -> dict[int, list[int]]:
        out: dict[int, list[int]] = {}
        for p in sorted(self.folder.glob("chunk-*.json")):
            out[int(p.stem.split("-")[1])] = json.loads(p.read_text())
        return out

    def _read(self, c: int, points: list[int], ds: Any | None = None) -> Chunk:
        """The kept points ``points`` of Zarr chunk ``c``."""
        import xarray as xr

        lo, hi = c * self.chunk, min((c + 1) * self.chunk, self.n)
        if ds is None:
            with xr.open_zarr(self.path, group=POINTS, consolidated=False, chunks=None) as z:
                return self._read(c, points, z)
        region = ds.isel(point=slice(lo, hi)).load()
        j = np.asarray(points, dtype=np.int64) - lo
        return Chunk(np.asarray(points, dtype=np.int64),
                     {k: np.asarray(region[k].values[j], dtype=float) for k in self._names},
                     np.asarray(region["failed"].values[j], dtype=bool),
                     np.array([str(r) for r in region["reason"].values[j]], dtype=object),
                     frozenset(self._bools))

    # --- the sweep's side (softbot.studies.engines.sweep.PointStore) ---

    def finished(self) -> set[int]:
        """Flat indices of the points a marked chunk holds."""
        return {p for pts in self._marked().values() for p in pts}

    def done(self) -> dict[int, tuple[dict[str, Any] | None, str]]:
        import xarray as xr

        marked = self._marked()
        out: dict[int, tuple[dict[str, Any] | None, str]] = {}
        if not marked:
            return out
        with xr.open_zarr(self.path, group=POINTS, consolidated=False, chunks=None) as ds:
            for c, pts in marked.items():
                out.update(chunk_records(self._read(c, pts, ds)))
        return out

    def keep(self, records: dict[int, tuple[dict[str, Any] | None, str]]) -> None:
        """Write finished points into their chunks' regions, then mark each chunk finished."""
        if not records:
            return
        new = records_chunk(records)
        try:
            self._add_outputs(new)
            for c in np.unique(new.points // self.chunk):
                self._write(int(c), new)
        except OSError as exc:
            raise InputError("--out", f"cannot keep finished points in {str(self.path)!r}: "
                                      f"{exc.strerror or exc}") from None

    def _write(self, c: int, new: Chunk) -> None:
        import xarray as xr

        lo, hi = c * self.chunk, min((c + 1) * self.chunk, self.n)
        size = hi - lo
        outputs = {k: np.full((size, *self._shapes[k]), np.nan) for k in self._names}
        failed = np.zeros(size, np.int8)
        reason = np.full(size, "", dtype=object)
        finished = np.zeros(size, np.int8)
        parts = [new]
        marker = self._marker(c)
        if marker.exists():  # more points into a marked chunk: unmarked while it is rewritten
            old = json.loads(marker.read_text())
            parts.insert(0, self._read(c, old))
            marker.unlink()
        for part in parts:
            sel = (part.points >= lo) & (part.points < hi)
            j = part.points[sel] - lo
            for k, v in part.outputs.items():
                outputs[k][j] = v[sel]
            failed[j] = part.failed[sel]
            reason[j] = part.reasons[sel]
            finished[j] = 1
        data: dict[str, Any] = {k: (("point", *(f"{k}_axis{i}" for i in range(1, v.ndim))), v)
                                for k, v in outputs.items()}
        data.update(failed=("point", failed), reason=("point", reason), finished=("point", finished))
        with _quiet():
            xr.Dataset(data).to_zarr(self.path, group=POINTS, region={"point": slice(lo, hi)}, consolidated=False)
        atomic_write_text(marker, json.dumps(sorted(int(p) for p in np.nonzero(finished)[0] + lo)))

    # --- the end ---

    def finish(self, result: Any) -> None:
        """The sweep's result into the root group (the labelled grid); then the running parts go."""
        from softbot.interfaces import writers

        try:
            for p in self.path.iterdir():  # what a killed finish wrote goes: the grid is written afresh
                if p.is_dir() and p.name not in (MARKS, POINTS):
                    shutil.rmtree(p)
            writers.write_zarr(result, self.path, max(self.chunk, 1))
            (self.folder / "manifest.json").unlink()  # from here on the store is a finished output
            shutil.rmtree(self.path / POINTS, ignore_errors=True)
            shutil.rmtree(self.folder, ignore_errors=True)
            import zarr

            with _quiet():
                zarr.consolidate_metadata(str(self.path))
        except OSError as exc:
            raise InputError("--out", f"cannot write {str(self.path)!r}: {exc.strerror or exc}") from None
        self.release()
