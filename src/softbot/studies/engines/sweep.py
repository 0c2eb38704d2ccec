"""The one N-D sweep: any robot document, any fields, one evaluator of the outputs.

Written against the robot-file contract only (``softbot.robotfile.document``: ``with_values`` sets
fields by dotted or unique name, values keeping their units as strings, and ``resolve_name``) and
the registry of kinds (``softbot.studies.kinds.registry``). An axis is
``name=start:stop:step`` or ``name=a,b,c`` with a unit where the field has one
(``leg_length=40:70:10mm``, ``leg_angle=30,45,60,75deg``, ``cycles=10,20``), a list of words for a
word field (``word_axis``: ``drive.waveform = sine, square``) or SI values (``si_axis``).

What a point records comes from an evaluator (``Outputs``): by default the robot kind's default
outputs (``KindOutputs``, with ``--peak-over``'s inner search batched where the kind has an inner
evaluator: a walking robot's ``batched_points``). Each output's unit is the one its evaluator
declares (``units(names)``; a kind's outputs declare theirs), never read from its name. An evaluator
may also provide

* ``batch(doc, axes, points)`` -> ``{point index: outputs or the exception it raised}`` for the
  points it can evaluate together (e.g. one vmap); the others are run point by point;
* ``grid(doc, axes)`` -> ``Grid``: the whole grid at once (the look-up table's batched solver).

So the payload sweep (an axis over ``payload`` with the frame's modes), the speed sweep (payload x
waveform, the drive frequency as the inner axis of the frame's response) and the look-up table (design
ID x voltage x load of the block model) are axis specifications of this sweep. A point whose model
raises records why (``failed``, ``reason``) and the rest runs. The result is a ``SweepResult``
(``softbot.results.Result``); writing it to files is ``softbot.interfaces.writers``' job.
"""

from __future__ import annotations

import itertools
import math
import re
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol, TypeVar

import numpy as np

from softbot.errors import InputError
from softbot.results import Flag, dataset_attrs, header
from softbot.robotfile.document import resolve_name, with_values
from softbot.studies.kinds.registry import Kind, kind_of
from softbot.units import Q_, SI_UNITS, parse_range, ureg

_NUM = re.compile(r"^\s*[-+]?(\d+(\.\d*)?|\.\d+)([eE][-+]?\d+)?\s*$")


@dataclass(frozen=True)
class Axis:
    name: str  # as the user wrote it (a unique or dotted field name)
    path: str  # dotted path in the robot document
    values: np.ndarray  # in ``unit``
    unit: str  # "" for plain numbers
    texts: tuple[Any, ...]  # what is written into the document for each value

    def label(self, i: int) -> Any:
        """Value ``i`` as JSON and the CLI show it: a float, or the word of a word axis."""
        v = self.values[i]
        return str(v) if isinstance(v, str) else float(v)


def si_axis(doc: dict[str, Any], name: str, si_values: Any, unit: str) -> Axis:
    """An axis over field ``name`` from SI values, shown in ``unit`` (a program's way to build one)."""
    path = resolve_name(doc, name)
    si = np.asarray(si_values, dtype=float)
    dim = _dimension_of(unit, name)
    factor = float(Q_(1.0, unit).to(SI_UNITS[dim]).magnitude)
    values = si.copy() if factor == 1.0 else np.array([float(f"{v:.12g}") for v in si / factor])
    texts = tuple(f"{v!r} {SI_UNITS[dim]}" for v in si.tolist())
    return Axis(name=name, path=path, values=values, unit=f"{ureg.Unit(unit):~}", texts=texts)


def word_axis(doc: dict[str, Any], name: str, words: Any) -> Axis:
    """An axis over a word field (``drive.waveform``: sine, square), named by its last part."""
    path = resolve_name(doc, name)
    if not isinstance(_get(doc, path), str):
        raise InputError(name, f"field {path} is not a word")
    ws = tuple(str(w) for w in words)
    return Axis(name=name.rsplit(".", 1)[-1], path=path, values=np.array(ws, dtype=object), unit="", texts=ws)


def _dimension_of(unit: str, field: str) -> str:
    try:
        q = Q_(1.0, unit)
    except Exception:
        raise InputError(field, f"unknown unit {unit!r}") from None
    for dim, si in SI_UNITS.items():
        if dim in ("dimensionless",):
            continue
        try:
            q.to(si)
            if not (dim != "angle" and q.dimensionless):
                return str(dim)
        except Exception:
            continue
    raise InputError(field, f"unit {unit!r} is not one softbot knows ({', '.join(SI_UNITS.values())})")


def _trailing_unit(text: str) -> str:
    last = text.split(":")[-1] if ":" in text else text.split(",")[-1]
    m = re.match(r"^\s*[-+]?(\d+(\.\d*)?|\.\d+)([eE][-+]?\d+)?", last)
    return last[m.end():].strip() if m else last.strip()


def parse_axis(doc: dict[str, Any], item: str) -> Axis:
    """``"leg_length=40:70:10mm"`` -> an Axis over that robot field."""
    field = f"--over {item.split('=', 1)[0].strip() or item}"
    if "=" not in item:
        raise InputError("--over", f"{item!r} must be NAME=start:stop:step or NAME=a,b,c (with a unit)")
    name, spec = (s.strip() for s in item.split("=", 1))
    if not name or not spec:
        raise InputError("--over", f"{item!r} must be NAME=start:stop:step or NAME=a,b,c (with a unit)")
    try:
        path = resolve_name(doc, name)
    except InputError as exc:
        raise InputError(f"--over {name}", exc.message) from None
    current = _get(doc, path)
    unit = _trailing_unit(spec)
    if not unit:
        # a plain-number axis: only for fields that are plain numbers in the robot file
        if isinstance(current, str) and not _NUM.match(current):
            raise InputError(field, f"field {path} carries a unit (now {current!r}); give the axis one too")
        values = parse_range(spec, "dimensionless", field)
        is_int = isinstance(current, int) and not isinstance(current, bool)
        if is_int and not np.all(values == np.round(values)):
            raise InputError(field, f"field {path} is a whole number; got {spec!r}")
        texts: tuple[Any, ...] = tuple(int(round(v)) if is_int else float(v) for v in values)
        return Axis(name=name, path=path, values=values, unit="", texts=texts)
    dim = _dimension_of(unit, field)
    if isinstance(current, str):
        now: Any
        try:
            now = Q_(current)
        except Exception:
            now = None  # a word such as "peak": nothing to compare the unit with
        if isinstance(now, type(Q_(1.0, "m"))) and now.dimensionality != Q_(1.0, unit).dimensionality:
            raise InputError(field, f"unit {unit!r} does not fit field {path} (now {current!r})")
    if isinstance(current, int | float) and not isinstance(current, bool):
        raise InputError(field, f"field {path} is a plain number (now {current!r}); give the axis no unit")
    si = parse_range(spec, dim, field)
    factor = float(Q_(1.0, unit).to(SI_UNITS[dim]).magnitude)
    values = np.array([float(f"{v:.12g}") for v in si / factor])
    si_unit = SI_UNITS[dim]
    unit_texts = tuple(f"{v!r} {si_unit}" for v in si.tolist())
    return Axis(name=name, path=path, values=values, unit=f"{ureg.Unit(unit):~}", texts=unit_texts)


def _get(doc: dict[str, Any], path: str) -> Any:
    node: Any = doc
    for key in path.split("."):
        node = node[key]
    return node



@dataclass
class SweepResult:
    """Outputs on the grid of ``axes`` (trailing ``inner`` dimension for an evaluator's curves)."""

    axes: list[Axis]
    outputs: dict[str, np.ndarray]  # float arrays (NaN where failed); bools as 0/1
    bool_outputs: set[str]
    failed: np.ndarray  # bool
    reasons: np.ndarray  # object array of str ("" where fine)
    robot: str
    units: dict[str, str] = field(default_factory=dict)  # each output's unit, as its evaluator declares it
    peak: Axis | None = None  # the inner axis searched for the peak, if any
    inner: Axis | None = None  # the inner axis an output curve runs along, if any
    method: str = "each point evaluated by the robot kind's outputs"
    flags: tuple[Flag, ...] = ()
    attrs: dict[str, Any] = field(default_factory=dict)  # what the evaluator adds (NetCDF-safe values)

    @property
    def converged(self) -> np.ndarray:
        """Per point: evaluated, and its numbers converged (a gait whose mean speed moves by more than 10 % with
        the averaging length or the time step is not: the ``not_converged`` output, softbot.analyses.gait_stats)."""
        nc = not_converged(self.outputs)
        if nc is None or nc.shape != self.failed.shape:
            return ~self.failed
        return ~self.failed & ~nc

    def unit(self, name: str) -> str:
        return self.units.get(name, "")

    def dims(self, name: str) -> list[str]:
        dims = [a.name for a in self.axes]
        extra = self.outputs[name].ndim - len(dims)
        return dims + ([self.inner.name] if extra and self.inner is not None else [])

    def to_dataset(self) -> Any:
        import xarray as xr

        dims = [a.name for a in self.axes]
        axes = self.axes + ([self.inner] if self.inner is not None else [])
        coords = {a.name: (a.name, a.values.astype(str) if a.values.dtype == object else a.values,
                           {"units": a.unit, "field": a.path}) for a in axes}
        data: dict[str, Any] = {}
        for k, v in self.outputs.items():
            attrs = {"units": self.unit(k)}
            if k in self.bool_outputs:
                attrs["kind"] = "boolean stored as 0/1, NaN where the point failed"
            data[k] = (self.dims(k), v, attrs)
        data["failed"] = (dims, self.failed.astype(np.int8), {"kind": "1 where the model raised; see reason"})
        data["reason"] = (dims, self.reasons.astype(str))
        attrs = {"robot": self.robot, "softbot": "sweep", **dataset_attrs(self), **self.attrs}
        if self.peak is not None:
            pk = self.peak
            attrs["peak_over"] = f"{pk.path} = {pk.values[0]:g}..{pk.values[-1]:g} {pk.unit}"
        return xr.Dataset(data, coords=coords, attrs=attrs)

    def to_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            **header(self),
            "robot": self.robot,
            "axes": {a.name: [a.label(i) for i in range(len(a.values))] for a in self.axes},
            "units": {a.name: a.unit for a in self.axes},
        }
        if self.inner is not None:
            out["inner"] = {self.inner.name: self.inner.values.tolist(), "unit": self.inner.unit}
        for k, v in self.outputs.items():
            isbool = k in self.bool_outputs
            out[k] = np.array(
                [None if math.isnan(x) else (bool(x > 0.5) if isbool else float(x)) for x in v.ravel()],
                dtype=object,
            ).reshape(v.shape).tolist()
        out["failed"] = self.failed.tolist()
        out["reason"] = self.reasons.tolist()
        out["failures"] = [
            {"point": {a.name: a.label(i) for a, i in zip(self.axes, idx, strict=True)},
             "reason": str(self.reasons[idx])}
            for idx in zip(*np.nonzero(self.failed), strict=True)
        ]
        return {**out, **self.attrs}


def si_values(a: Axis) -> np.ndarray:
    """The SI values an axis writes into the document."""
    return np.array([float(str(t).split()[0]) if isinstance(t, str) else float(t) for t in a.texts])


class Outputs(Protocol):
    """What a point records: ``point(doc)`` -> outputs (scalars, or arrays along the inner axis).
    Optional members ``units(names)`` -> {name: pint unit}, ``batch`` and ``grid`` (see the module
    docstring) are found by ``hasattr``."""

    method: str

    def point(self, doc: dict[str, Any]) -> dict[str, Any]: ...


@dataclass(frozen=True)
class Grid:
    """An evaluator's whole-grid answer: every output with the grid's shape."""

    outputs: dict[str, np.ndarray]
    bool_outputs: set[str]
    units: dict[str, str]
    attrs: dict[str, Any]
    flags: tuple[Flag, ...] = ()


def peak_point(kind: Kind, doc: dict[str, Any], peak: Axis, peak_of: str,
               outs: list[dict[str, Any]] | None = None, check: bool = True) -> dict[str, Any]:
    """Outputs at the inner-axis value where ``peak_of`` is largest, plus ``peak_<axis>`` (in the
    axis' unit) and ``peak_at_edge`` (the peak sits at an end of the searched range). ``check=False``
    leaves out the kind's check of the peak (``checked_peaks`` does it for a batch's peaks at once)."""
    inner = kind.inner() if kind.inner is not None else None
    if outs is None and inner is not None:
        outs = inner.batched_outputs(doc, peak.path, si_values(peak))
    elif outs is None:
        outs = [kind.evaluate(with_values(doc, {peak.path: t})) for t in peak.texts]
    vals = np.array([float(o.get(peak_of, np.nan)) for o in outs])
    if not np.any(np.isfinite(vals)):
        have = ", ".join(outs[0]) if outs else ""
        raise InputError("--peak-of", f"output {peak_of!r} is not available; outputs: {have}")
    k = int(np.nanargmax(vals))
    out = dict(outs[k])
    out[f"peak_{peak.name}"] = float(peak.values[k])
    out["peak_at_edge"] = k in (0, len(vals) - 1)
    if inner is not None and check:  # the kind's check of the one point it reports (a walk's time step)
        (out,) = checked_peaks(kind, [doc], peak, [out])
    return out


def checked_peaks(kind: Kind, docs: list[dict[str, Any]], peak: Axis,
                  outs: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The kind's check of each design's peak (``peak_point``'s outputs), all of them in one call."""
    si = dict(zip(peak.values, si_values(peak), strict=True))
    values = [float(si[o[f"peak_{peak.name}"]]) for o in outs]
    return list(kind.inner().peaks_outputs(docs, peak.path, values, outs))


def not_converged(outputs: dict[str, np.ndarray]) -> np.ndarray | None:
    """Where a point's gait numbers are not converged (its ``not_converged`` output set; NaN, a failed
    point, is not counted here), or None if the outputs have no such output."""
    nc = outputs.get("not_converged")
    return None if nc is None else np.asarray(nc, dtype=float) > 0.5


def grid_flags(outputs: dict[str, np.ndarray], peak: Axis | None) -> tuple[Flag, ...]:
    """The sweep's flags from its outputs: ``peak_at_edge`` where a point's peak search ended on an
    end of its window, ``not_converged`` where a point's gait number is not converged
    (softbot.analyses.gait_stats)."""
    out: list[Flag] = []
    edge = outputs.get("peak_at_edge")
    if peak is not None and edge is not None and np.nansum(edge > 0.5):
        n = int(np.nansum(edge > 0.5))
        out.append(Flag("peak_at_edge", float(n), 0.0,
                        f"at {n} of {edge.size} points the largest value over {peak.name} = "
                        f"{peak.values[0]:g}..{peak.values[-1]:g} {peak.unit} sits at an end of the window: "
                        "no peak inside it (peak_at_edge per point); widen the window"))
    nc = not_converged(outputs)
    if nc is not None and nc.any():
        n = int(nc.sum())
        out.append(Flag("not_converged", float(n), 0.0,
                        f"at {n} of {nc.size} points the gait's mean speed moves by more than 10 % with the "
                        "averaging length or the time step (not_converged per point; softbot.analyses.gait_stats)"))
    return tuple(out)


BATCH_DESIGNS = 8  # at most this many designs evaluated together (x the inner axis) in one batch
BATCH_POINTS = 256  # ... and at most this many inner evaluations per batch (gait.BATCH: no padded half batch)


@dataclass(frozen=True)
class KindOutputs:
    """The robot kind's default outputs; with ``peak``, each point's outputs at its own peak of
    ``peak_of`` (an output's name or alias) over the inner axis, batched over designs x inner values
    where the kind can (one vmap)."""

    kind: Kind
    peak: Axis | None = None
    peak_of: str = "speed_mm_s"
    method: str = "each point evaluated by the robot kind's outputs"

    def __post_init__(self) -> None:
        try:  # the name the kind's outputs go by (``--peak-of walk.speed_mm_s`` is ``speed_mm_s``)
            object.__setattr__(self, "peak_of", self.kind.output(self.peak_of).canonical(self.peak_of))
        except (InputError, KeyError):
            pass  # not an output of the kind: peak_point names the ones there are

    def units(self, names: Sequence[str]) -> dict[str, str]:
        return self.kind.units(names)

    def point(self, doc: dict[str, Any]) -> dict[str, Any]:
        if self.peak is None:
            return dict(self.kind.evaluate(doc))
        return peak_point(self.kind, doc, self.peak, self.peak_of)

    def batch(self, doc: dict[str, Any], axes: list[Axis],
              points: list[tuple[int, ...]]) -> dict[tuple[int, ...], Any]:
        """A batch that fails is left to the point-by-point path."""
        pk = self.peak
        if pk is None or self.kind.inner is None:
            return {}
        inner = self.kind.inner()
        out: dict[tuple[int, ...], Any] = {}
        per = max(1, min(BATCH_DESIGNS, BATCH_POINTS // max(len(pk.values), 1)))

        def one(chunk: list[tuple[int, ...]]) -> dict[tuple[int, ...], Any]:
            got: dict[tuple[int, ...], Any] = {}
            docs = [with_values(doc, {a.path: a.texts[i] for a, i in zip(axes, idx, strict=True)}) for idx in chunk]
            try:
                res = inner.batched_points(docs, pk.path, si_values(pk))
            except Exception:
                return got  # each point is then run (and its failure recorded) on its own
            peaks: dict[tuple[int, ...], tuple[dict[str, Any], dict[str, Any]]] = {}
            for idx, d, outs in zip(chunk, docs, res, strict=True):
                if isinstance(outs, Exception):
                    got[idx] = outs
                    continue
                try:
                    peaks[idx] = (d, peak_point(self.kind, d, pk, self.peak_of, outs, check=False))
                except Exception as exc:
                    got[idx] = exc
            if peaks:  # the batch's peaks checked together (one batch, not one single-gait run each)
                try:
                    checked = checked_peaks(self.kind, [d for d, _ in peaks.values()], pk,
                                            [o for _, o in peaks.values()])
                    got.update(zip(peaks, checked, strict=True))
                except Exception:
                    for idx, (d, o) in peaks.items():  # one by one: each failure recorded at its point
                        try:
                            got[idx] = checked_peaks(self.kind, [d], pk, [o])[0]
                        except Exception as exc:
                            got[idx] = exc
            return got

        chunks = [points[start:start + per] for start in range(0, len(points), per)]
        # the batches side by side, one per core: XLA runs one batch on one core (each batch's
        # designs and values as before, so every point's numbers are those of the batch alone)
        from softbot.analyses.gait import cores

        workers = min(cores(), len(chunks))
        if workers > 1:
            from concurrent.futures import ThreadPoolExecutor

            with ThreadPoolExecutor(max_workers=workers) as pool:
                for got in pool.map(one, chunks):
                    out.update(got)
        else:
            for chunk in chunks:
                out.update(one(chunk))
        return out


MAX_POINTS = 100_000  # point by point; an evaluator's whole-grid path has its own cost
CHUNK = 256  # points evaluated (and kept by a store) together


class PointStore(Protocol):
    """Where a sweep keeps its finished points as it goes, so an interrupted run loses nothing
    (``softbot.interfaces.sweep_store``, or ``interfaces.zarr_store`` for a Zarr output): each record
    is (outputs, "") or (None, why it failed), by the point's flat index into the grid."""

    def done(self) -> dict[int, tuple[dict[str, Any] | None, str]]: ...

    def keep(self, records: dict[int, tuple[dict[str, Any] | None, str]]) -> None: ...


def _evaluate(ev: Any, doc: dict[str, Any], axes: list[Axis], idx: tuple[int, ...],
              batched: Any) -> tuple[dict[str, Any] | None, str]:
    """One point's outputs, or None and why it failed: one failing point must not stop the sweep."""
    try:
        if isinstance(batched, Exception):
            raise batched
        out = batched if batched is not None else ev.point(
            with_values(doc, {a.path: a.texts[i] for a, i in zip(axes, idx, strict=True)}))
        bad = [k for k, v in out.items() if isinstance(v, float) and not math.isfinite(v)]
        if bad:
            raise RuntimeError(f"non-finite output {', '.join(bad)}")
        return out, ""
    except Exception as exc:
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        return None, (f"{type(exc).__name__}: {msg}" if not isinstance(exc, InputError) else msg)


def evaluate_chunk(doc: dict[str, Any], axes: list[Axis], ev: Any, flats: list[int],
                   on_point: Callable[[int], None] | None = None) -> dict[int, tuple[dict[str, Any] | None, str]]:
    """The records of the points ``flats`` (flat indices into the grid of ``axes``), the evaluator's
    batch first: what one executor task computes (module level, so a Dask worker can run it)."""
    shape = tuple(len(a.values) for a in axes)
    points = {flat: tuple(int(i) for i in np.unravel_index(flat, shape)) for flat in flats}
    batched = ev.batch(doc, axes, [points[flat] for flat in flats]) if hasattr(ev, "batch") else {}
    records: dict[int, tuple[dict[str, Any] | None, str]] = {}
    for flat in flats:
        records[flat] = _evaluate(ev, doc, axes, points[flat], batched.get(points[flat]))
        if on_point is not None:
            on_point(flat)
    return records


ChunkFn = Callable[..., dict[int, tuple[dict[str, Any] | None, str]]]
R = TypeVar("R")


class ChunkExecutor(Protocol):
    """Where a study's chunks are computed: ``map_chunks`` calls ``fn(*args, part)`` for every part
    and yields each result as it finishes (in any order). ``fn`` is a module-level function (an
    executor that runs elsewhere sends it by reference), ``args`` are the same for every part."""

    def map_chunks(self, fn: Callable[..., R], args: tuple[Any, ...], parts: Sequence[Any]) -> Iterator[R]: ...


class Executor(ChunkExecutor, Protocol):
    """Where a sweep's chunks are computed: ``map`` calls ``fn(doc, axes, ev, part, on_point)`` for
    every part and yields each part's records as it finishes (in any order). ``on_point`` is for an
    in-process executor's per-point progress; one that runs elsewhere passes None. (``map_chunks``
    is the same for any other study's chunks: the look-up table's.)"""

    def map(self, fn: ChunkFn, doc: dict[str, Any], axes: list[Axis], ev: Any, parts: list[list[int]],
            on_point: Callable[[int], None] | None) -> Iterator[dict[int, tuple[dict[str, Any] | None, str]]]: ...


class InProcess:
    """The default executor: the chunks one after the other, in this process."""

    def map(self, fn: ChunkFn, doc: dict[str, Any], axes: list[Axis], ev: Any, parts: list[list[int]],
            on_point: Callable[[int], None] | None) -> Iterator[dict[int, tuple[dict[str, Any] | None, str]]]:
        for part in parts:
            yield fn(doc, axes, ev, part, on_point)

    def map_chunks(self, fn: Callable[..., R], args: tuple[Any, ...], parts: Sequence[Any]) -> Iterator[R]:
        for part in parts:
            yield fn(*args, part)


def _gridded(results: dict[tuple[int, ...], dict[str, Any]],
             shape: tuple[int, ...]) -> tuple[dict[str, np.ndarray], set[str]]:
    """The points' records as one array per output over the grid (NaN where a point failed), the outputs in
    the order the points first name them; and the names of the boolean outputs."""
    names: list[str] = []
    for out in results.values():
        names.extend(k for k in out if k not in names)
    bools = {k for out in results.values() for k, v in out.items() if isinstance(v, bool | np.bool_)}
    grid: dict[str, np.ndarray] = {}
    for idx, out in results.items():
        for k, v in out.items():
            if k not in grid:
                grid[k] = np.full(shape + np.shape(v), np.nan)
            grid[k][idx] = np.asarray(v, dtype=float)
    return {k: grid[k] for k in names}, bools


def run_sweep(
    doc: dict[str, Any],
    axes: list[Axis],
    progress: Callable[[int, int], None] | None = None,
    peak: Axis | None = None,
    peak_of: str = "speed_mm_s",
    outputs: Outputs | None = None,
    inner: Axis | None = None,
    store: PointStore | None = None,
    chunk: int = CHUNK,
    executor: Executor | None = None,
) -> SweepResult:
    """Every point of the grid of ``axes`` through ``outputs`` (default: the robot kind's). With a
    ``store``, the points it holds are not computed again, and each finished chunk of ``chunk`` points
    is kept in it as it arrives (``--resume``); the result is the same either way. ``executor``
    computes the chunks (default ``InProcess``; ``softbot.interfaces.dask_sweep`` on a Dask cluster):
    the chunks, and so the batches and the values, are the same whichever computes them."""
    shape = tuple(len(a.values) for a in axes)
    n = int(math.prod(shape))
    if n == 0:
        raise InputError("--over", "the sweep has no points")
    paths = [a.path for a in axes] + [x.path for x in (peak, inner) if x is not None]
    if len(set(paths)) != len(paths):
        raise InputError("--over", "the same field appears on two axes")
    ev: Any = outputs if outputs is not None else KindOutputs(kind_of(doc), peak, peak_of)
    robot = str(doc.get("name", doc.get("__file__", "robot")))
    units = {f"peak_{peak.name}": peak.unit} if peak is not None else {}
    if hasattr(ev, "grid"):
        g = ev.grid(doc, axes)
        return SweepResult(axes=axes, outputs=g.outputs, bool_outputs=g.bool_outputs,
                           failed=np.zeros(shape, bool), reasons=np.full(shape, "", dtype=object), robot=robot,
                           units={**units, **g.units}, peak=peak, inner=inner, method=ev.method, flags=g.flags,
                           attrs=g.attrs)
    if n > MAX_POINTS:
        raise InputError("--over", f"{n} points; at most {MAX_POINTS} are allowed")
    failed = np.zeros(shape, bool)
    reasons = np.full(shape, "", dtype=object)
    points = list(itertools.product(*(range(s) for s in shape)))
    kept = store.done() if store is not None else {}
    for flat, (out, why) in kept.items():
        if out is None:
            failed[points[flat]], reasons[points[flat]] = True, why
    todo = [flat for flat in range(n) if flat not in kept]
    count = n - len(todo)
    ticked: set[int] = set()

    def tick(flat: int) -> None:
        nonlocal count
        ticked.add(flat)
        count += 1
        if progress is not None:
            progress(count, n)

    parts = [todo[start:start + chunk] for start in range(0, len(todo), chunk)]
    fresh: dict[int, tuple[dict[str, Any] | None, str]] = {}
    for records in (executor or InProcess()).map(evaluate_chunk, doc, axes, ev, parts, tick):
        for flat, (out, why) in records.items():
            if out is None:
                failed[points[flat]], reasons[points[flat]] = True, why
            if flat not in ticked:  # computed elsewhere: counted as its chunk arrives
                tick(flat)
        if store is not None:
            store.keep(records)  # kept as it arrives: an interruption loses only the chunks in flight
        fresh.update(records)
    results: dict[tuple[int, ...], dict[str, Any]] = {}
    for flat in range(n):  # in point order, as an uninterrupted run meets them
        rec = (kept.get(flat) or fresh[flat])[0]
        if rec is not None:
            results[points[flat]] = rec
    outs, bools = _gridded(results, shape)
    declared = ev.units(list(outs)) if hasattr(ev, "units") else {}
    return SweepResult(
        axes=axes, outputs=outs, bool_outputs=bools, failed=failed, reasons=reasons,
        robot=robot, units={**declared, **units}, peak=peak, inner=inner, method=ev.method,
        flags=grid_flags(outs, peak),
    )
