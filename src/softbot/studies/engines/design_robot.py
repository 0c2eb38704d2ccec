"""Inverse design over any robot file: the values of chosen fields that make one output largest (or
smallest), e.g. the crawler's leg length and angle (free in ranges) and spike angle (one of a list)
that make it fastest.

Two stages, both through the one sweep (``softbot.studies.engines.sweep``):

1. **exploration**: a grid of ``samples`` values over each free range x every choice, evaluated by
   ``run_sweep`` with the kind's outputs (its batched path where it has one; any executor, e.g. a Dask
   cluster). The grid is the design landscape the plot shows.
2. **refinement**: from the ``starts`` best grid points (each with its choices fixed), a bounded
   derivative-free search over the free fields (SciPy Nelder-Mead in the unit box of the ranges, the
   first simplex one grid step wide): the outputs need not be differentiable (a walk's speed is a
   time-stepped contact simulation), each start one task of the exploration's executor (side by side on
   a Dask cluster). The best refined point is then **verified**: evaluated afresh by
   the kind's point evaluation (a walk, for a walking robot), and its outputs reported.

The answer is honest about itself: ``converged`` is the winning search's own convergence, and flags say
when the optimum sits on the edge of a free range (``optimum_at_bound``: the range, not the physics,
stopped it) or when the verification did not reproduce the search's value.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from softbot.errors import InputError
from softbot.results import Flag, dataset_attrs, header, json_ready
from softbot.robotfile.document import with_values
from softbot.studies.engines.sweep import (
    Axis,
    Executor,
    InProcess,
    KindOutputs,
    PointStore,
    SweepResult,
    parse_axis,
    run_sweep,
    si_axis,
    si_values,
)
from softbot.studies.kinds.registry import kind_module
from softbot.units import Q_

SAMPLES = 9  # grid values per free range in the exploration
STARTS = 3  # refinements started from the best grid points
MAX_EVALS = 80  # point evaluations per refinement
XATOL = 1e-4  # refinement stops when the simplex is this small (fraction of each range) ...
FRTOL = 1e-9  # ... and its values agree to this fraction
EDGE = 1e-3  # an optimum this close to a range's end (fraction of the range) is at the bound
_ITEM = re.compile(r",(?=\s*[A-Za-z_][\w.]*\s*=)")  # a comma that starts the next NAME=...


@dataclass(frozen=True)
class Free:
    """A free field: its range in SI and how a value is written into the document."""

    name: str
    path: str
    lo: float  # SI
    hi: float  # SI
    unit: str  # the unit the user wrote ("" for a plain number)
    si_unit: str  # the SI unit of the document's text ("" for a plain number)
    factor: float  # one ``unit`` in SI

    def text(self, x: float) -> Any:
        return float(x) if not self.si_unit else f"{float(x)!r} {self.si_unit}"

    def shown(self, x: float) -> float:
        return float(f"{x / self.factor:.12g}")


def split_items(text: str) -> list[str]:
    """``"a=40:70mm,b=30,40deg"`` -> ``["a=40:70mm", "b=30,40deg"]`` (a comma before NAME= splits)."""
    return [t.strip() for t in _ITEM.split(text) if t.strip()]


def parse_free(doc: dict[str, Any], item: str) -> Free:
    """``"leg_length=40:70mm"`` -> the free field and its range (checked as a sweep axis is)."""
    name, _, spec = item.partition("=")
    name, spec = name.strip(), spec.strip()
    parts = spec.split(":")
    if not name or len(parts) != 2 or not parts[0].strip() or not parts[1].strip():
        raise InputError("--free", f"{item!r} must be NAME=LOW:HIGH with a unit where the field has one "
                                   "(e.g. leg_length=40:70mm)")
    try:
        ax = parse_axis(doc, f"{name}={parts[0]},{parts[1]}")
    except InputError as exc:
        raise InputError(exc.field.replace("--over", "--free"), exc.message) from None
    if any(isinstance(t, int) for t in ax.texts):
        raise InputError(f"--free {name}", f"field {ax.path} is a whole number: give it with --choose")
    lo, hi = (float(v) for v in si_values(ax))
    if not lo < hi:
        raise InputError(f"--free {name}", f"the range must be LOW:HIGH with LOW < HIGH, got {spec!r}")
    si_unit = str(ax.texts[0]).split(" ", 1)[1] if isinstance(ax.texts[0], str) else ""
    factor = float(Q_(1.0, ax.unit).to(si_unit).magnitude) if si_unit else 1.0
    return Free(name, ax.path, lo, hi, ax.unit, si_unit, factor)


def parse_choice(doc: dict[str, Any], item: str) -> Axis:
    """``"spike_angle=30,40,50,60deg"`` -> an axis of the values to choose from."""
    try:
        return parse_axis(doc, item)
    except InputError as exc:
        raise InputError(exc.field.replace("--over", "--choose"), exc.message) from None


@dataclass(frozen=True)
class Refinement:
    """One local search: where it started and ended (SI), its value, its cost, whether it converged."""

    choice: tuple[int, ...]  # index of each choice's value
    start: tuple[float, ...]
    end: tuple[float, ...]
    value: float  # the objective (the output itself, not its sign-flipped form)
    evaluations: int  # the search's calls (a revisited point is not evaluated again)
    converged: bool
    message: str


@dataclass
class DesignResult:
    """The best design found, how it was found, and the landscape explored."""

    robot: str
    objective: str
    sense: str  # "maximize" or "minimize"
    free: list[Free]
    choices: list[Axis]
    optimum: dict[str, float]  # free field -> SI value
    chosen: dict[str, int]  # choice -> index of its value
    value: float  # the objective at the optimum (verified)
    outputs: dict[str, Any]  # every output at the optimum, from the verifying evaluation
    landscape: SweepResult
    refinements: list[Refinement]
    evaluations: int  # model evaluations in all: the grid, the refinements, the probe and the verification
    converged: bool
    flags: tuple[Flag, ...] = ()
    method: str = ""

    def optimum_shown(self) -> dict[str, tuple[Any, str]]:
        """The optimum's values in the units the user wrote: {name: (value, unit)}."""
        out: dict[str, tuple[Any, str]] = {f.name: (f.shown(self.optimum[f.name]), f.unit) for f in self.free}
        for c in self.choices:
            out[c.name] = (c.label(self.chosen[c.name]), c.unit)
        return out

    def to_dataset(self) -> Any:
        ds = self.landscape.to_dataset()
        ds.attrs.update(dataset_attrs(self))
        ds.attrs.update(softbot="design", objective=self.objective, sense=self.sense,
                        optimum_value=float(self.value), evaluations=int(self.evaluations))
        for name, (v, unit) in self.optimum_shown().items():
            ds.attrs[f"optimum_{name}"] = f"{v} {unit}".strip()
        return ds

    def to_json(self) -> dict[str, Any]:
        land = self.landscape
        return json_ready({
            **header(self),
            "robot": self.robot,
            "objective": self.objective,
            "sense": self.sense,
            "optimum": {k: {"value": v, "unit": u} for k, (v, u) in self.optimum_shown().items()},
            "value": self.value,
            "unit": land.unit(self.objective),
            "outputs": {k: (bool(v) if isinstance(v, bool | np.bool_) else np.asarray(v, float).tolist())
                        for k, v in self.outputs.items()},
            "free": {f.name: {"field": f.path, "range": [f.shown(f.lo), f.shown(f.hi)], "unit": f.unit}
                     for f in self.free},
            "choose": {c.name: {"field": c.path, "values": [c.label(i) for i in range(len(c.values))],
                                "unit": c.unit} for c in self.choices},
            "evaluations": self.evaluations,
            "refinements": [{"choice": {c.name: c.label(i) for c, i in zip(self.choices, r.choice, strict=True)},
                             "start": {f.name: f.shown(x) for f, x in zip(self.free, r.start, strict=True)},
                             "end": {f.name: f.shown(x) for f, x in zip(self.free, r.end, strict=True)},
                             "value": r.value, "evaluations": r.evaluations, "converged": r.converged,
                             "message": r.message} for r in self.refinements],
            "landscape": {"axes": {a.name: [a.label(i) for i in range(len(a.values))] for a in land.axes},
                          "units": {a.name: a.unit for a in land.axes},
                          self.objective: json_ready(land.outputs[self.objective]),  # NaN (failed) as None
                          "failed": land.failed.tolist()},
        })


def exploration_axes(doc: dict[str, Any], free: list[Free], choices: list[Axis], samples: int = SAMPLES) -> list[Axis]:
    """The axes of the exploration grid: ``samples`` values across each free range, then the choices."""
    if samples < 2:
        raise InputError("--samples", f"must be at least 2, got {samples}")
    axes = [si_axis(doc, f.path, np.linspace(f.lo, f.hi, samples), f.unit or "dimensionless")
            if f.si_unit else _plain_axis(f, samples) for f in free]
    return [Axis(f.name, a.path, a.values, a.unit, a.texts) for f, a in zip(free, axes, strict=True)] + list(choices)


def design(doc: dict[str, Any], objective: str, free: list[Free], choices: list[Axis], maximize: bool = True,
           samples: int = SAMPLES, starts: int = STARTS, max_evals: int = MAX_EVALS,
           executor: Executor | None = None, chunk: int = 256,
           progress: Callable[[int, int], None] | None = None, peak: Axis | None = None,
           peak_of: str = "speed_mm_s", store: PointStore | None = None) -> DesignResult:
    """The design of ``doc`` whose ``objective`` output is largest (``maximize``) or smallest over the
    ``free`` ranges and the ``choices`` (see the module docstring). With ``peak`` (an inner axis, e.g.
    the drive frequency of a walking robot), each design is evaluated at its own peak of ``peak_of``
    over it, batched as the sweep's ``--peak-over`` is. ``store``: the exploration's points kept as they
    finish (``exploration_axes`` are its axes), so an interrupted design resumes its exploration."""
    if not free and not choices:
        raise InputError("--free", "give at least one free range or one choice")
    paths = [f.path for f in free] + [c.path for c in choices] + ([peak.path] if peak is not None else [])
    if len(set(paths)) != len(paths):
        raise InputError("--free", "the same field is free or chosen twice")
    if starts < 1:
        raise InputError("--starts", f"must be at least 1, got {starts}")
    sign = -1.0 if maximize else 1.0
    ev = KindOutputs(kind_module(doc), peak, peak_of)
    grid_axes = exploration_axes(doc, free, [], samples)
    goal = "--maximize" if maximize else "--minimize"
    _check_objective(ev, doc, objective, goal)  # before the exploration, not after it
    land = run_sweep(doc, grid_axes + choices, outputs=ev, executor=executor, chunk=chunk, progress=progress,
                     store=store)
    vals = _landscape_values(land, objective, goal)
    finite = np.isfinite(vals)
    order = np.argsort(np.where(finite, sign * vals, np.inf), axis=None, kind="stable")
    nf = len(free)
    starts_at: list[tuple[int, tuple[float, ...], tuple[int, ...], float]] = []
    for k, flat in enumerate(order[: min(starts, int(finite.sum()))]):
        idx = np.unravel_index(int(flat), vals.shape)
        x0 = tuple(float(si_values(a)[i]) for a, i in zip(grid_axes, idx[:nf], strict=True))
        starts_at.append((k, x0, tuple(int(i) for i in idx[nf:]), float(vals[idx])))
    # each start one task of the exploration's executor (side by side on --workers), in start order after
    done = sorted((executor or InProcess()).map_chunks(
        refine_start, (doc, free, choices, ev, objective, sign, samples, max_evals), starts_at),
        key=lambda d: d[0])
    refinements = [r for _, r, _ in done]
    computed = sum(n for _, _, n in done)
    best = min(refinements, key=lambda r: sign * r.value)
    x_best = np.array(best.end)
    outputs = ev.point(_document(doc, free, choices, x_best, best.choice))  # the verification, afresh
    value = float(outputs.get(objective, np.nan))
    flags = _optimum_flags(objective, value, best.value, free, x_best, outputs, peak, peak_of)
    if peak is not None:
        land.method = f"each design at its own peak of {peak_of} over {peak.path} ({land.method})"
    method = (f"exploration: {samples}-value grid per free range x every choice through the one sweep "
              f"({land.method}); refinement: bounded Nelder-Mead (SciPy) in the unit box of the free ranges "
              f"from the best {len(refinements)} grid points; verified by the kind's point evaluation")
    if not free:
        method = (f"every choice evaluated through the one sweep ({land.method}); verified by the kind's point "
                  "evaluation")
    return DesignResult(
        robot=land.robot, objective=objective, sense="maximize" if maximize else "minimize", free=free,
        choices=choices, optimum={f.name: float(x) for f, x in zip(free, x_best, strict=True)},
        chosen={c.name: i for c, i in zip(choices, best.choice, strict=True)}, value=value, outputs=outputs,
        landscape=land, refinements=refinements, evaluations=int(vals.size + computed + 2),  # + probe, check
        converged=bool(best.converged and math.isfinite(value)), flags=tuple(flags), method=method,
    )


def refine_start(doc: dict[str, Any], free: list[Free], choices: list[Axis], ev: KindOutputs, objective: str,
                 sign: float, samples: int, max_evals: int,
                 start: tuple[int, tuple[float, ...], tuple[int, ...], float]) -> tuple[int, Refinement, int]:
    """One refinement (``_refine``) from ``start`` = (its number, the grid point in SI, the choices'
    indices, the objective there): what one executor task computes (module level, so a Dask worker can
    run it). Returns the number, the refinement and how many designs it evaluated. Each start keeps its
    own memory of the points it evaluated (a bounded simplex revisits points on the box's faces), so
    its answer does not depend on which starts ran beside it or in what order; in another process (a
    Dask worker) it agrees to that process's round-off."""
    k, x0, choice, v0 = start
    cache: dict[tuple[float, ...], float] = {x0: v0}

    def signed_objective(x_si: np.ndarray) -> float:  # the start's choices held
        key = tuple(float(v) for v in x_si)
        if key not in cache:
            cache[key] = _value(ev, _document(doc, free, choices, x_si, choice), objective)
        return sign * cache[key]

    r = _refine(free, np.array(x0), choice, signed_objective, sign, samples, max_evals)
    return k, r, len(cache) - 1


def _landscape_values(land: Any, objective: str, goal: str) -> np.ndarray:
    """The objective over the exploration's grid: a number the robot gives, finite at one point at least."""
    if objective not in land.outputs:
        have = ", ".join(land.outputs) or "none (every point failed)"
        raise InputError(goal, f"no output {objective!r} for this robot; outputs: {have}")
    if objective in land.bool_outputs:
        raise InputError(goal, f"output {objective!r} is a yes/no answer")
    vals = np.asarray(land.outputs[objective], float)
    if vals.ndim != len(land.axes):
        raise InputError(goal, f"output {objective!r} is not a number")
    if not np.isfinite(vals).any():
        reason = next((str(r) for r in land.reasons.ravel() if r), "")
        raise InputError("--free", f"no point of the exploration could be evaluated ({reason})")
    return vals


def _optimum_flags(objective: str, value: float, searched: float, free: list[Free], x_best: np.ndarray,
                   outputs: dict[str, Any], peak: Axis | None, peak_of: str) -> list[Flag]:
    """What the verifying evaluation at the optimum says of it: a value other than the search's, a free
    parameter at an end of its range, a peak at an end of the inner axis, a walk not steady."""
    flags: list[Flag] = []
    if not math.isclose(value, searched, rel_tol=1e-9, abs_tol=1e-12):
        flags.append(Flag("verification_differs", value, searched,
                          f"the verifying evaluation gave {objective} = {value:.9g}, the search {searched:.9g}"))
    for f, x in zip(free, x_best, strict=True):
        u = (x - f.lo) / (f.hi - f.lo)
        if u < EDGE or u > 1 - EDGE:
            edge = f.lo if u < EDGE else f.hi
            flags.append(Flag("optimum_at_bound", float(x), float(edge),
                              f"{f.name} sits at the {'low' if u < EDGE else 'high'} end of its range "
                              f"({f.shown(edge):g} {f.unit}): a wider range may do better".replace(" )", ")")))
    if peak is not None and outputs.get("peak_at_edge"):
        pk = float(outputs.get(f"peak_{peak.name}", np.nan))
        flags.append(Flag("peak_at_edge", pk, float(peak.values[-1]),
                          f"at the optimum the peak of {peak_of} over {peak.name} sits at an end of "
                          f"{peak.values[0]:g}..{peak.values[-1]:g} {peak.unit}: a wider range may do better"))
    if outputs.get("steady") is False:
        flags.append(Flag("not_steady", 0.0, 1.0,
                          "the verifying walk at the optimum did not reach a steady gait (the mean steps of the "
                          "two halves of its measured cycles differ by more than 5 %)"))
    return flags


def _check_objective(ev: KindOutputs, doc: dict[str, Any], objective: str, goal: str) -> None:
    """Refuse an output the robot does not have, from one evaluation of the file as it is (where that
    fails, the exploration's outputs decide)."""
    try:
        out = ev.point(doc)
    except Exception:
        return
    if objective not in out:
        raise InputError(goal, f"no output {objective!r} for this robot; outputs: {', '.join(out)}")
    if isinstance(out[objective], bool | np.bool_):
        raise InputError(goal, f"output {objective!r} is a yes/no answer")


def _plain_axis(f: Free, samples: int) -> Axis:
    v = np.linspace(f.lo, f.hi, samples)
    return Axis(name=f.name, path=f.path, values=v, unit="", texts=tuple(float(x) for x in v))


def _document(doc: dict[str, Any], free: list[Free], choices: list[Axis], x_si: np.ndarray,
              choice: tuple[int, ...]) -> dict[str, Any]:
    values: dict[str, Any] = {f.path: f.text(x) for f, x in zip(free, x_si, strict=True)}
    values.update({c.path: c.texts[i] for c, i in zip(choices, choice, strict=True)})
    return with_values(doc, values)


def _value(ev: KindOutputs, doc: dict[str, Any], objective: str) -> float:
    """The objective at one design; NaN where the model raised or has no such output (the search
    steps away from it)."""
    try:
        v = float(ev.point(doc).get(objective, np.nan))
    except Exception:
        return float("nan")
    return v if math.isfinite(v) else float("nan")


def _refine(free: list[Free], x0: np.ndarray, choice: tuple[int, ...], f: Callable[[np.ndarray], float],
            sign: float, samples: int, max_evals: int) -> Refinement:
    """Bounded Nelder-Mead in u = (x - lo) / (hi - lo) in [0, 1]^n, from a grid point."""
    if not free:
        v = f(x0)
        return Refinement(choice, (), (), sign * v, 0, math.isfinite(v), "no free field: the choice itself")
    from scipy.optimize import minimize

    lo = np.array([p.lo for p in free])
    span = np.array([p.hi for p in free]) - lo
    u0 = (x0 - lo) / span
    step = 1.0 / (samples - 1)
    simplex = [u0]
    for j in range(len(free)):  # one grid step along each range, inwards where u0 is at an end
        u = u0.copy()
        u[j] += step if u0[j] + step <= 1.0 else -step
        simplex.append(u)

    def g(u: np.ndarray) -> float:
        v = f(lo + np.clip(u, 0.0, 1.0) * span)
        return v if math.isfinite(v) else 1e300  # a failed design is never the best

    f0 = g(u0)
    res = minimize(g, u0, method="Nelder-Mead", bounds=[(0.0, 1.0)] * len(free),
                   options={"initial_simplex": np.array(simplex), "xatol": XATOL,
                            "fatol": FRTOL * max(abs(f0), 1e-30), "maxfev": max_evals})
    u = np.clip(np.asarray(res.x, float), 0.0, 1.0)
    v = g(u)
    return Refinement(choice, tuple(float(x) for x in x0), tuple(float(x) for x in lo + u * span), sign * v,
                      int(res.nfev), bool(res.success) and v < 1e300, _nelder_mead_words(res, v))


def _nelder_mead_words(res: Any, v: float) -> str:
    """Nelder-Mead's outcome in words a user reads (never SciPy's raw message)."""
    if v >= 1e300:
        return "no design of the refinement could be evaluated"
    if res.success:
        return "converged (the simplex shrank below its tolerance)"
    if res.status in (1, 2):
        return "stopped: the evaluation limit (--max-evals) was reached before convergence"
    return f"stopped (solver status {res.status})"
