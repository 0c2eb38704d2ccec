"""The 84-design look-up table (paper Section 4, Table 4) at any voltages and loads.

All designs × loads are solved together; along the voltage axis each point is warm-started from the
previous one with ``FixedNewton(require_convex=True)``, so a point is accepted only if the branch was
followed through convex iterates. Any curve where that fails is re-solved with the careful path
follower (``analyses.bending.sweep_block``), which also locates where its branch ends. So the fast
path never changes an answer: it only decides when the careful one is needed.
"""

from __future__ import annotations

from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np
import xarray as xr

from softbot.analyses.bending import film_flags, sweep_block
from softbot.analyses.equilibrium import Equilibrium, FixedNewton, Newton, batched
from softbot.components import dea_block as blk
from softbot.models import single_block as sb
from softbot.models.designs import all_designs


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

    def to_xarray(self) -> xr.Dataset:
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
            attrs={"method": self.method, "source": "softbot look-up table (Atia et al. 2024, Table 4 IDs)"},
        )


def design_params(overrides: dict[str, float] | None = None) -> tuple[np.ndarray, blk.BlockParams]:
    """The 84 designs as one batched BlockParams (leading axis 84)."""
    designs = all_designs()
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


def lookup_table(
    voltages: np.ndarray, loads: np.ndarray, overrides: dict[str, float] | None = None
) -> Table:
    ids, params = design_params(overrides)
    v = jnp.asarray(np.asarray(voltages, dtype=float))
    w = jnp.asarray(np.asarray(loads, dtype=float))
    theta, ok, bd, sl = (np.asarray(a) for a in _solve_grid(params, v, w))
    theta = np.moveaxis(theta, 0, 1).copy()  # (84, V, loads)
    ok, bd, sl = (np.moveaxis(a, 0, 1).copy() for a in (ok, bd, sl))
    inst = np.full((len(ids), len(w)), np.nan)
    n_fallback = 0
    for i, j in zip(*np.nonzero(~ok.all(axis=1)), strict=True):
        n_fallback += 1
        p_i = jax.tree_util.tree_map(lambda x, i=i: x[i], params)
        r = sweep_block(p_i, np.asarray(voltages, dtype=float), float(loads[j]))
        theta[i, :, j] = r.theta
        ok[i, :, j] = r.valid
        bd[i, :, j] = r.above_breakdown
        sl[i, :, j] = r.slack
        if r.instability_voltage is not None:
            inst[i, j] = r.instability_voltage
    theta = np.where(ok, theta, np.nan)
    return Table(
        ids=ids,
        D=np.asarray(params.D),
        L=np.asarray(params.L),
        lambda1=np.array([d[3] for d in all_designs()]),
        voltage=np.asarray(voltages, dtype=float),
        load=np.asarray(loads, dtype=float),
        theta=theta,
        valid=ok,
        above_breakdown=bd & ok,
        slack=sl & ok,
        instability_voltage=inst,
        n_fallback=n_fallback,
        method="batched warm-started Newton along the voltage ramp; careful path following where it failed",
    )
