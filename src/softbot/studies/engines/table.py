"""The 84-design look-up table (paper Section 4, Table 4) at any voltages and loads.

All designs × loads are solved together; along the voltage axis each point is warm-started from the
previous one with ``FixedNewton(require_convex=True)``, so a point is accepted only if the branch was
followed through convex iterates. Any curve where that fails is re-solved with the careful path
follower (``analyses.bending.sweep_block``), which also locates where its branch ends. So the fast
path never changes an answer: it only decides when the careful one is needed.

The table is an axis specification of the one sweep (``softbot.studies.engines.sweep``): design ID x
voltage x load over the block document ``block_doc``, with ``BlockTable`` as the evaluator whose
whole-grid path is the batched solver above.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar

import jax
import jax.numpy as jnp
import numpy as np
import xarray as xr

from softbot import validity
from softbot.analyses.bending import film_flags, sweep_block
from softbot.analyses.equilibrium import Equilibrium, FixedNewton, Newton, batched
from softbot.components import dea_block as blk
from softbot.errors import InputError
from softbot.models import single_block as sb
from softbot.models.designs import all_designs, design
from softbot.results import Flag, dataset_attrs, header, json_ready
from softbot.studies.engines.sweep import (
    Axis,
    ChunkExecutor,
    Grid,
    InProcess,
    PointStore,
    SweepResult,
    run_sweep,
    si_axis,
    si_values,
)
from softbot.studies.kinds.answer import Answer


@dataclass(frozen=True)
class Table:
    ids: np.ndarray
    D: np.ndarray
    L: np.ndarray
    lambda1: np.ndarray
    voltage: np.ndarray
    load: np.ndarray
    theta: np.ndarray  # (84, V, loads) rad, NaN where no equilibrium on the branch
    valid: np.ndarray  # converged and stable
    above_breakdown: np.ndarray
    slack: np.ndarray
    instability_voltage: np.ndarray  # (84, loads) V, NaN where the branch never ends
    n_fallback: int
    method: str

    @property
    def converged(self) -> np.ndarray:
        return self.valid

    @property
    def flags(self) -> tuple[Flag, ...]:
        out = []
        if self.above_breakdown.any():
            out.append(Flag("film_breakdown", float(self.above_breakdown.sum()), 0.0,
                            "points whose film field is above the (unstretched) breakdown strength"))
        if self.slack.any():
            out.append(Flag("film_slack", float(self.slack.sum()), 0.0,
                            "points whose film has gone slack (net tension <= 0): the membrane model fails"))
        # the envelope (data/validity/blocks.toml): the calibrated voltages and loads, the rods' strain
        strain = validity.niti_bending_strain(self.D[:, None, None], self.theta, self.L[:, None, None])
        return (*out, *validity.BLOCKS.check({"voltage": self.voltage, "payload": self.load, "niti_strain": strain}))

    def to_dataset(self) -> xr.Dataset:
        dims = ("id", "voltage", "load")
        return xr.Dataset(
            {
                "theta_deg": (dims, np.degrees(self.theta), {"units": "deg"}),
                "valid": (dims, self.valid),
                "above_breakdown": (dims, self.above_breakdown),
                "slack": (dims, self.slack),
                "instability_voltage_kV": (("id", "load"), self.instability_voltage / 1e3, {"units": "kV"}),
                "D_mm": ("id", self.D * 1e3, {"units": "mm"}),
                "L_mm": ("id", self.L * 1e3, {"units": "mm"}),
                "lambda1": ("id", self.lambda1),
            },
            coords={
                "id": self.ids,
                "voltage": ("voltage", self.voltage / 1e3, {"units": "kV"}),
                "load": ("load", self.load, {"units": "N"}),
            },
            attrs={**dataset_attrs(self), "source": "softbot look-up table (Atia et al. 2024, Table 4 IDs)"},
        )

    def to_json(self) -> dict[str, Any]:
        return {**header(self), "id": self.ids, "D_mm": self.D * 1e3, "L_mm": self.L * 1e3,
                "lambda1": self.lambda1, "voltage_kV": self.voltage / 1e3, "load_N": self.load,
                "theta_deg": np.degrees(self.theta), "valid": self.valid, "above_breakdown": self.above_breakdown,
                "slack": self.slack, "instability_voltage_kV": self.instability_voltage / 1e3,
                "n_fallback": self.n_fallback}

    @classmethod
    def from_sweep(cls, res: SweepResult) -> Table:
        """The table of a sweep over ``table_axes`` with ``BlockTable``."""
        ids = np.array([int(t) for t in res.axes[0].texts])
        dll = np.array([design(int(i)) for i in ids]).reshape(len(ids), 3)
        o = res.outputs
        return cls(ids=ids, D=dll[:, 0], L=dll[:, 1], lambda1=dll[:, 2], voltage=si_values(res.axes[1]),
                   load=si_values(res.axes[2]), theta=o["theta_rad"], valid=o["valid"].astype(bool),
                   above_breakdown=o["above_breakdown"].astype(bool), slack=o["slack"].astype(bool),
                   instability_voltage=o["instability_voltage_v"][:, 0, :].copy(),
                   n_fallback=int(res.attrs["n_fallback"]), method=res.method)


def design_params(overrides: dict[str, float] | None = None,
                  ids: Any = None) -> tuple[np.ndarray, blk.BlockParams]:
    """The 84 designs (or those of ``ids``) as one batched BlockParams (leading axis: the designs)."""
    designs = all_designs() if ids is None else [(int(i), *design(int(i))) for i in ids]
    ov = overrides or {}
    ids = np.array([d[0] for d in designs])
    D = jnp.array([d[1] for d in designs])
    L = jnp.array([d[2] for d in designs])
    lam = jnp.array([d[3] for d in designs])
    params = jax.vmap(lambda a, b, c: blk.make_block({**ov, "D": a, "L": b, "lambda1": c}))(D, L, lam)
    return ids, params


def _first(p: blk.BlockParams, v: jnp.ndarray, w: jnp.ndarray) -> Equilibrium:
    return Newton(max_iter=40).minimize(sb.energy, jnp.asarray(0.0), (v, w, p))


def _next(p: blk.BlockParams, theta: jnp.ndarray, v: jnp.ndarray, w: jnp.ndarray) -> Equilibrium:
    return FixedNewton(iters=4, max_step=0.1, require_convex=True).minimize(sb.energy, theta, (v, w, p))


@jax.jit
def _solve_grid(params: blk.BlockParams, voltages: jnp.ndarray, loads: jnp.ndarray):
    """θ for every design × load (flattened to one batch) along the voltage ramp."""
    n_d = params.D.shape[0]
    n_w = loads.shape[0]
    rep = jax.tree_util.tree_map(lambda x: jnp.repeat(x, n_w, axis=0), params)
    w = jnp.tile(loads, n_d)
    r0 = batched(lambda p, ww: _first(p, voltages[0], ww), rep, w, batch_size=256)
    ok0 = r0.converged & r0.stable

    def step(carry, v):
        th, ok = carry
        r = batched(lambda p, t, ww: _next(p, t, v, ww), rep, th, w, batch_size=1024)
        ok = ok & r.converged & r.stable
        return (r.x, ok), (r.x, ok)

    (_, _), (ths, oks) = jax.lax.scan(step, (r0.x, ok0), voltages[1:])
    theta = jnp.concatenate([r0.x[None], ths], axis=0)  # (V, n_d*n_w)
    ok = jnp.concatenate([ok0[None], oks], axis=0)
    E, bd, sl = jax.vmap(
        lambda t, v: batched(lambda tt, p: film_flags(tt, v, p), t, rep, batch_size=1024)
    )(theta, voltages)
    shape = (voltages.shape[0], n_d, n_w)
    return theta.reshape(shape), ok.reshape(shape), bd.reshape(shape), sl.reshape(shape)


def block_doc(overrides: dict[str, float] | None = None) -> dict[str, Any]:
    """The block model as a document the sweep sets fields of: a design ID, a voltage, a tip load
    and the block parameters (SI) every design shares."""
    return {"kind": "block", "name": "look-up table", "id": 1, "voltage": "0.0 V", "load": "0.0 N",
            "parameters": dict(overrides or {})}


def table_axes(doc: dict[str, Any], voltages: Any, loads: Any, ids: Any = None) -> list[Axis]:
    """Design ID x voltage (V) x load (N): the look-up table's axes."""
    ids_ = [d[0] for d in all_designs()] if ids is None else [int(i) for i in ids]
    id_axis = Axis(name="id", path="id", values=np.array(ids_, dtype=float), unit="", texts=tuple(ids_))
    return [id_axis, si_axis(doc, "voltage", voltages, "V"), si_axis(doc, "load", loads, "N")]


@dataclass(frozen=True)
class BlockTable:
    """Bending angle, validity and film flags of single blocks over design ID x voltage x load, the
    whole grid in one batch (``grid``), each curve warm-started along the voltage axis."""

    method: str = "batched warm-started Newton along the voltage ramp; careful path following where it failed"

    def point(self, doc: dict[str, Any]) -> dict[str, Any]:
        raise InputError("--over", "the look-up table is solved along its voltage axis as a whole")

    def grid(self, doc: dict[str, Any], axes: list[Axis]) -> Grid:
        if [a.path for a in axes] != ["id", "voltage", "load"]:
            raise InputError("--over", "the look-up table's axes are id, voltage, load (in that order)")
        ids, params = design_params(doc.get("parameters"), [int(t) for t in axes[0].texts])
        voltages, loads = si_values(axes[1]), si_values(axes[2])
        theta, ok, bd, sl = (np.asarray(a) for a in _solve_grid(params, jnp.asarray(voltages), jnp.asarray(loads)))
        theta = np.moveaxis(theta, 0, 1).copy()  # (designs, V, loads)
        ok, bd, sl = (np.moveaxis(a, 0, 1).copy() for a in (ok, bd, sl))
        inst = np.full((len(ids), len(loads)), np.nan)
        n_fallback = 0
        for i, j in zip(*np.nonzero(~ok.all(axis=1)), strict=True):
            n_fallback += 1
            p_i = jax.tree_util.tree_map(lambda x, i=i: x[i], params)
            r = sweep_block(p_i, voltages, float(loads[j]))
            theta[i, :, j] = r.theta
            ok[i, :, j] = r.valid
            bd[i, :, j] = r.above_breakdown
            sl[i, :, j] = r.slack
            if r.instability_voltage is not None:
                inst[i, j] = r.instability_voltage
        outputs = {"theta_rad": np.where(ok, theta, np.nan), "valid": ok, "above_breakdown": bd & ok,
                   "slack": sl & ok, "instability_voltage_v": np.repeat(inst[:, None, :], len(voltages), axis=1)}
        return Grid(outputs=outputs, bool_outputs={"valid", "above_breakdown", "slack"},
                    units={"theta_rad": "rad", "valid": "", "slack": "", "above_breakdown": ""},
                    attrs={"n_fallback": n_fallback})


def lookup_table(
    voltages: np.ndarray, loads: np.ndarray, overrides: dict[str, float] | None = None, ids: Any = None
) -> Table:
    """The table of the designs ``ids`` (default all 84): the one sweep over ``table_axes``."""
    doc = block_doc(overrides)
    return Table.from_sweep(run_sweep(doc, table_axes(doc, voltages, loads, ids), outputs=BlockTable()))


TABLE_CHUNK = 12  # designs solved (and kept by a store) together: 84 = 7 chunks of one compiled shape


def table_records(t: Table, first: int) -> dict[int, tuple[dict[str, Any] | None, str]]:
    """A table of consecutive designs as a store's records (``studies.sweep.PointStore``), by the
    designs' positions from ``first``. Its fallback count is a chunk's, not a design's: it is put on
    the chunk's first design (0 on the others), so the kept records sum to the table's."""
    return {first + i: ({"theta_rad": t.theta[i], "valid": t.valid[i].astype(float),
                         "above_breakdown": t.above_breakdown[i].astype(float), "slack": t.slack[i].astype(float),
                         "instability_voltage_v": t.instability_voltage[i],
                         "n_fallback": float(t.n_fallback if i == 0 else 0)}, "")
            for i in range(len(t.ids))}


def table_from_records(records: dict[int, tuple[dict[str, Any] | None, str]], ids: np.ndarray,
                       voltages: np.ndarray, loads: np.ndarray) -> Table:
    """The table of designs ``ids`` from their records (every position 0..len(ids)-1 present)."""
    recs = [records[k][0] or {} for k in range(len(ids))]
    dll = np.array([design(int(i)) for i in ids]).reshape(len(ids), 3)

    def stack(name: str) -> np.ndarray:
        return np.stack([np.asarray(r[name], dtype=float) for r in recs])

    return Table(ids=np.asarray(ids), D=dll[:, 0], L=dll[:, 1], lambda1=dll[:, 2], voltage=np.asarray(voltages),
                 load=np.asarray(loads), theta=stack("theta_rad"), valid=stack("valid") > 0.5,
                 above_breakdown=stack("above_breakdown") > 0.5, slack=stack("slack") > 0.5,
                 instability_voltage=stack("instability_voltage_v"),
                 n_fallback=int(sum(float(r["n_fallback"]) for r in recs)), method=BlockTable().method)


def table_chunk(voltages: np.ndarray, loads: np.ndarray, overrides: dict[str, float] | None, ids: np.ndarray,
                part: tuple[int, int]) -> dict[int, tuple[dict[str, Any] | None, str]]:
    """The records of designs ``ids[start:stop]`` (``part = (start, stop)``), by their positions in
    ``ids``: what one executor task computes (module level, so a Dask worker can run it)."""
    start, stop = part
    return table_records(lookup_table(voltages, loads, overrides, ids[start:stop]), start)


def chunked_table(voltages: np.ndarray, loads: np.ndarray, overrides: dict[str, float] | None = None,
                  ids: Any = None, store: PointStore | None = None, chunk: int = TABLE_CHUNK,
                  progress: Callable[[int, int], None] | None = None,
                  executor: ChunkExecutor | None = None) -> Table:
    """The table solved ``chunk`` designs at a time, each finished chunk kept in ``store`` as it
    arrives; the chunks a store already holds (an interrupted run's, ``--resume``) are not solved again.
    ``executor`` computes the chunks (default ``InProcess``, one after the other; a Dask cluster's,
    ``softbot.interfaces.dask_sweep``, in any order). The chunks are the same whether a run was
    interrupted or not and whichever computes them, so the table is too. ``progress(done, n)`` counts
    the designs done (kept ones included) as each chunk arrives."""
    ids_ = np.array([d[0] for d in all_designs()] if ids is None else [int(i) for i in ids])
    records = store.done() if store is not None else {}
    n = len(ids_)
    parts = [(start, min(n, start + chunk)) for start in range(0, n, chunk)
             if not all(k in records for k in range(start, min(n, start + chunk)))]  # kept whole or not at all
    done = n - sum(stop - start for start, stop in parts)
    results = (executor or InProcess()).map_chunks(table_chunk, (voltages, loads, overrides, ids_), parts)
    try:
        for part in results:
            if store is not None:
                store.keep(part)  # as it arrives: an interruption loses only the chunks in flight
            records.update(part)
            done += len(part)
            if progress is not None:
                progress(done, n)
    finally:
        close = getattr(results, "close", None)
        if close is not None:
            close()  # an executor's tasks still running are cancelled now, not when the frame is freed
    return table_from_records(records, ids_, voltages, loads)


@dataclass(frozen=True)
class TableAnswer(Answer):
    """``softbot table``'s answer: the table (``table``, SI) and the block parameters set for every design."""

    table: Table
    parameters: dict[str, float]
    inner: ClassVar[str] = "table"

    @property
    def flags(self) -> tuple[Flag, ...]:
        return self.table.flags

    @property
    def single(self) -> bool:
        """One voltage and one load: each design's angle is one number."""
        return self.table.voltage.size == 1 and self.table.load.size == 1

    def to_json(self) -> dict[str, Any]:
        """The command's JSON (the names and units ``softbot table --json`` has always had): one row per design."""
        t, single = self.table, self.single
        deg = np.degrees(t.theta)
        return {**header(self), **json_ready({
            "parameters": self.parameters, "voltage_kV": t.voltage / 1e3, "load_N": t.load,
            "theta_deg_layout": "number" if single else "[voltage][load]",
            "rows": [{"id": int(t.ids[i]), "D_mm": float(t.D[i] * 1e3), "L_mm": float(t.L[i] * 1e3),
                      "lambda1": float(t.lambda1[i]), "theta_deg": float(deg[i, 0, 0]) if single else deg[i],
                      "valid": bool(t.valid[i].all()) if single else t.valid[i],
                      "instability_voltage_kV": [None if np.isnan(x) else x / 1e3 for x in t.instability_voltage[i]]}
                     for i in range(len(t.ids))],
        })}


def look_up_table(voltages: np.ndarray, loads: np.ndarray, parameters: dict[str, float] | None = None,
                  **options: Any) -> TableAnswer:
    """``softbot table``'s entry: the 84 designs at ``voltages`` x ``loads`` with ``parameters`` set for
    every design (``chunked_table``'s ``options``: store, chunk, executor, progress)."""
    return TableAnswer(table=chunked_table(voltages, loads, parameters, **options), parameters=dict(parameters or {}))
