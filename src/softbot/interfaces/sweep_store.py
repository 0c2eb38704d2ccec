"""A sweep's points kept on disk as they are computed, so an interrupted run loses nothing.

The store is a folder ``OUT.parts/`` beside the sweep's output: ``manifest.json`` (what the sweep
is: the robot document, the axes, the outputs; a resumed run must be the same sweep) and one small
NetCDF file per finished chunk of points (``chunk-<first>-<count>.nc``, dimension ``point``: the
flat index into the sweep's grid). Each chunk file is written beside and renamed into place
(``interfaces.files.atomic_write``), so a chunk is on disk whole or not at all, whatever kills the
process (Ctrl-C, SIGKILL, a full disk). ``--resume`` reads the finished chunks, computes only the
points no chunk holds, and the final file is assembled from the chunks in point order: it equals an
uninterrupted run's, with no point computed twice. A chunk of points that failed to compute (the
model raised) is a finished chunk too: its reasons are kept, as in an uninterrupted run.

``KeptRun`` is what every resumable store shares: the manifest and its spec digest (a different run is
refused, a kept run is never overwritten without ``--resume``), the flock claim of a live run, and
(module functions) the sweep's records to and from a ``Chunk``, and the ``resuming``/``interrupted``
lines. ``SweepStore`` is one (``table``, ``calibrate`` and ``fit`` keep their runs in it too);
``interfaces.zarr_store.ZarrStore`` (``sweep --out F.zarr``: the output is the store) is the other.
"""

from __future__ import annotations

import hashlib
import json
import shutil
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from softbot.errors import InputError
from softbot.interfaces.files import atomic_write, atomic_write_text


def spec_digest(spec: dict[str, Any]) -> str:
    return hashlib.sha256(json.dumps(spec, sort_keys=True, default=str).encode()).hexdigest()


@dataclass
class Chunk:
    points: np.ndarray  # flat indices into the sweep's grid
    outputs: dict[str, np.ndarray]  # (n, ...) floats per point (NaN where failed); a curve output has more axes
    failed: np.ndarray  # bool per point
    reasons: np.ndarray  # str per point ("" where fine)
    bools: frozenset[str] = frozenset()  # outputs that are booleans (kept as 0/1)


class KeptRun:
    """What every resumable store of a run shares (``SweepStore`` here, ``interfaces.zarr_store.ZarrStore``):
    a folder with ``manifest.json`` (the run's spec and its digest: a resumed run must be the same run),
    the rules of ``open`` (a kept run is never overwritten without ``--resume``, a different run is
    refused) and ``claim`` (an advisory lock on ``lock`` in the folder while a run lives). A kind of
    store says where its folder is (``folder_for``), what its user is told to look at (``where``), what
    starting afresh does (``_start``) and what a run that meets a live one does (``_busy``)."""

    def __init__(self, folder: Path, spec: dict[str, Any]):
        self.folder = Path(folder)
        self.spec = spec
        self.digest = spec_digest(spec)
        self._lock: Any = None  # held while a run writes here (``claim``)

    @staticmethod
    def folder_for(output: str | Path) -> Path:
        return Path(str(output) + ".parts")

    @property
    def where(self) -> Path:
        """What the user's messages name: the folder (the output itself where the store is the output)."""
        return self.folder

    @classmethod
    def _check(cls, output: str | Path) -> None:
        """Refuse an ``output`` this kind of store cannot be kept at (before anything is written)."""

    def _start(self) -> None:
        """Make a fresh store (the folder exists; no manifest yet)."""

    @classmethod
    def _busy(cls, output: str | Path) -> None:
        """A live run holds the store of ``output``; this run (not resuming) goes on without one."""
        import sys

        sys.stderr.write(f"softbot: another run is writing {str(output)!r} now; this one keeps nothing as it "
                         "goes (its output is still written whole)\n")

    @classmethod
    def open(cls, output: str | Path, spec: dict[str, Any], resume: bool) -> Any:
        """The store for the run written to ``output``: new, or (``resume``) the one an earlier run of the
        same run left. A store left by an interrupted run is never overwritten without ``--resume``."""
        cls._check(output)
        folder = cls.folder_for(output)
        store = cls(folder, spec)
        where = str(store.where)
        manifest = folder / "manifest.json"
        if folder.exists() and manifest.exists():
            old = json.loads(manifest.read_text())
            if not resume:
                raise InputError("--out", f"{where!r} holds an interrupted run of a sweep: add --resume to "
                                          "continue it, or remove the folder to start again")
            if old.get("digest") != store.digest:
                raise InputError("--resume", f"{where!r} holds a different sweep (other robot, axes or outputs"
                                             "): remove it, or run the sweep it was started with")
            return store
        if resume and not folder.exists():
            raise InputError("--resume", f"no interrupted run to resume: {where!r} does not exist")
        try:
            folder.mkdir(parents=True, exist_ok=True)
            store._start()
            atomic_write_text(manifest, json.dumps({"digest": store.digest, "spec": spec}, default=str, indent=1))
        except OSError as exc:
            raise InputError("--out", f"cannot write to {where!r}: {exc.strerror or exc}") from None
        return store

    @classmethod
    def claim(cls, output: str | Path, spec: dict[str, Any], resume: bool) -> Any:
        """``open`` for a run that may meet another live run to the same ``output``: the store is held
        (an advisory lock on ``lock`` in the store's folder, let go by the system however the process
        ends) while the run lives. If a live run holds it, ``_busy`` decides (``SweepStore``: this run
        keeps nothing (None) and its output is still written whole, ``atomic_write``: the last to finish
        wins); resuming a store a live run holds is refused. A store no live run holds is an interrupted
        run's, refused without ``--resume`` as ``open`` refuses it."""
        import fcntl

        cls._check(output)
        folder = cls.folder_for(output)
        where = str(cls(folder, spec).where)
        if resume and not (folder / "manifest.json").exists():
            return cls.open(output, spec, resume)  # nothing to resume: open says so
        try:
            folder.mkdir(parents=True, exist_ok=True)
            lock = open(folder / "lock", "a")  # noqa: SIM115 (held for the run's life, closed at exit)
        except OSError as exc:
            raise InputError("--out", f"cannot write to {where!r}: {exc.strerror or exc}") from None
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            lock.close()
            if resume:
                raise InputError("--resume", f"{where!r} is in use by a run that is still going") from None
            cls._busy(output)
            return None
        try:
            store = cls.open(output, spec, resume)
        except BaseException:
            lock.close()
            raise
        store._lock = lock
        return store

    def release(self) -> None:
        """Let go of the claim (the process's end does the same)."""
        if self._lock is not None:
            self._lock.close()
            self._lock = None

    def discard_if_empty(self) -> None:
        """Remove a store that holds no finished point (a run refused after it was made): left behind, it
        would be taken for an interrupted run."""
        if not self.finished():  # type: ignore[attr-defined]
            self.release()
            shutil.rmtree(self.where, ignore_errors=True)  # (a Zarr store: the output itself)


class SweepStore(KeptRun):
    """The finished chunks of one sweep (see the module docstring)."""

    @classmethod
    def open(cls, output: str | Path, spec: dict[str, Any], resume: bool) -> SweepStore:
        store: SweepStore = super().open(output, spec, resume)
        return store

    @classmethod
    def claim(cls, output: str | Path, spec: dict[str, Any], resume: bool) -> SweepStore | None:
        store: SweepStore | None = super().claim(output, spec, resume)
        return store

    def _files(self) -> list[Path]:
        return sorted(self.folder.glob("chunk-*.nc"))

    def chunks(self) -> Iterable[Chunk]:
        import xarray as xr

        for path in self._files():
            with xr.open_dataset(path, engine="scipy") as ds:
                ds = ds.load()
            names = json.loads(ds.attrs["outputs"])  # NetCDF keeps no order of its variables
            outputs = {k: np.asarray(ds[k].values, dtype=float) for k in names}
            bools = frozenset(k for k in names if ds[k].attrs.get("kind") == "bool")
            yield Chunk(np.asarray(ds["point"].values, dtype=np.int64), outputs,
                        np.asarray(ds["failed"].values, dtype=bool), np.asarray(ds["reason"].values, dtype=str),
                        bools)

    def finished(self) -> set[int]:
        """Flat indices of the points a finished chunk holds."""
        return {int(p) for c in self.chunks() for p in c.points}

    # --- the sweep's side (softbot.studies.engines.sweep.PointStore) ---

    def done(self) -> dict[int, tuple[dict[str, Any] | None, str]]:
        """Every kept point as the sweep recorded it: (outputs, "") or (None, why it failed)."""
        out: dict[int, tuple[dict[str, Any] | None, str]] = {}
        for c in self.chunks():
            out.update(chunk_records(c))
        return out

    def keep(self, records: dict[int, tuple[dict[str, Any] | None, str]]) -> None:
        """Keep one finished chunk of the sweep's records (whole or not at all)."""
        if records:
            self.write(records_chunk(records))

    def write(self, chunk: Chunk) -> None:
        """Keep one finished chunk (atomically: whole or not at all)."""
        import xarray as xr

        pts = np.asarray(chunk.points, dtype=np.int64)
        data: dict[str, Any] = {}
        for k, v in chunk.outputs.items():
            a = np.asarray(v, dtype=float)
            dims = ("point", *(f"{k}_axis{j}" for j in range(1, a.ndim)))
            data[k] = (dims, a, {"kind": "bool"} if k in chunk.bools else {})
        data["failed"] = ("point", np.asarray(chunk.failed, dtype=np.int8))
        data["reason"] = ("point", np.asarray(chunk.reasons, dtype=str))
        ds = xr.Dataset(data, coords={"point": pts}, attrs={"outputs": json.dumps(list(chunk.outputs))})
        name = f"chunk-{int(pts[0]) if pts.size else 0:09d}-{pts.size}.nc"
        try:
            atomic_write(self.folder / name, lambda f: f.write(ds.to_netcdf(engine="scipy")))
        except OSError as exc:
            raise InputError("--out", f"cannot keep finished points in {str(self.folder)!r}: "
                                      f"{exc.strerror or exc}") from None

    def gather(self, n_points: int) -> Chunk:
        """Every kept point in point order (outputs in the order first met); raises if a point is missing
        or kept twice."""
        outputs: dict[str, np.ndarray] = {}
        bools: set[str] = set()
        failed = np.zeros(n_points, dtype=bool)
        reasons = np.full(n_points, "", dtype=object)
        seen = np.zeros(n_points, dtype=np.int64)
        for c in sorted(self.chunks(), key=lambda c: int(c.points[0]) if c.points.size else -1):
            seen[c.points] += 1
            for k, v in c.outputs.items():
                if k not in outputs:
                    outputs[k] = np.full((n_points, *v.shape[1:]), np.nan)
                outputs[k][c.points] = v
            bools |= c.bools
            failed[c.points] = c.failed
            reasons[c.points] = c.reasons
        if np.any(seen != 1):
            bad = np.nonzero(seen != 1)[0]
            raise RuntimeError(f"sweep store {self.folder}: {bad.size} points missing or kept twice "
                               f"(first {int(bad[0])})")
        return Chunk(np.arange(n_points), outputs, failed, reasons, frozenset(bools))

    def remove(self) -> None:
        shutil.rmtree(self.folder, ignore_errors=True)


def chunk_records(c: Chunk) -> dict[int, tuple[dict[str, Any] | None, str]]:
    """A chunk's points as the sweep recorded them (``PointStore.done``): (outputs, "") or (None, why it
    failed); a scalar output that is NaN is one this point did not have (a sweep's scalars are finite)."""
    out: dict[int, tuple[dict[str, Any] | None, str]] = {}
    for j, k in enumerate(c.points):
        if c.failed[j]:
            out[int(k)] = (None, str(c.reasons[j]))
            continue
        rec: dict[str, Any] = {}
        for name, arr in c.outputs.items():
            v = arr[j]
            if np.ndim(v) == 0:
                if np.isnan(v):
                    continue
                rec[name] = bool(v > 0.5) if name in c.bools else float(v)
            else:
                rec[name] = np.asarray(v)
        out[int(k)] = (rec, "")
    return out


def records_chunk(records: dict[int, tuple[dict[str, Any] | None, str]]) -> Chunk:
    """The sweep's records of some points as one ``Chunk`` (points sorted, outputs in the order first
    met, NaN where a point has no such output or failed; booleans as 0/1)."""
    ks = sorted(records)
    names: list[str] = []
    shapes: dict[str, tuple[int, ...]] = {}
    bools: set[str] = set()
    for k in ks:
        for name, v in (records[k][0] or {}).items():
            if name not in names:
                names.append(name)
                shapes[name] = np.shape(v)
            if isinstance(v, bool | np.bool_):
                bools.add(name)
    outputs = {name: np.full((len(ks), *shapes[name]), np.nan) for name in names}
    for j, k in enumerate(ks):
        for name, v in (records[k][0] or {}).items():
            outputs[name][j] = np.asarray(v, dtype=float)
    return Chunk(np.asarray(ks, dtype=np.int64), outputs, np.array([records[k][0] is None for k in ks], dtype=bool),
                 np.array([records[k][1] for k in ks], dtype=object), frozenset(bools))


def resuming(command: str, kept: int, total: int, what: str) -> None:
    """``--resume``'s one line on stderr: how much an earlier run kept and how much is left to compute."""
    import sys

    sys.stderr.write(f"softbot {command}: resuming: {kept} of {total} {what} kept, {total - kept} to compute\n")


def interrupted(command: str, kept: int, what: str, store: KeptRun | None) -> int:
    """Ctrl-C's one line on stderr (how much ``store`` keeps and how to go on), and the exit status."""
    import sys

    where = f" in {store.where}; run the same command with --resume to continue" if store is not None else \
        f" (give --out to keep finished {what})"
    sys.stderr.write(f"softbot {command}: interrupted: {kept} {what} kept{where}\n")
    return 130
