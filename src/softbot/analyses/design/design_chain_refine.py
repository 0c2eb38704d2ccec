"""Refinement and verification of ``design_chain``'s candidates (softbot.analyses.design.design_chain): free voltages
(and, with custom blocks, D, L, lambda1) refined by least squares through the equilibrium, then each
candidate verified by the forward path-following solve.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from softbot.analyses.bending import path_to, solve_chain, sweep_chain
from softbot.analyses.block_envelope import block_flags
from softbot.analyses.design.design_chain_results import CUSTOM_BOUNDS, ChainDesign
from softbot.analyses.design.design_chain_search import _Space, _target_error2, _top
from softbot.analyses.design.design_inputs import MAX_VOLTAGE
from softbot.components import dea_block as blk
from softbot.models import chain as ch
from softbot.models.kinematics import end_axis
from softbot.results import Flag


# ------------------------------------------------------------------------ refinement, verification
def _chain_of(blocks: list[dict[str, float]], phi: np.ndarray) -> ch.Chain:
    return ch.make_chain([blk.make_block(b) for b in blocks], phi=phi)


def _tip_and_axis(theta: jax.Array, chain: ch.Chain) -> jax.Array:
    tips, _, R = ch.points(theta, chain)
    return jnp.concatenate([tips[-1], end_axis(R[-1], chain.phi[-1], theta[-1])])


_NAMES = ("D", "L", "lambda1")
_SCALE = np.array([CUSTOM_BOUNDS[k][1] for k in _NAMES])
_energy_grad = jax.grad(ch.energy)


def _unpack(x: jax.Array, volts: jax.Array, dl0: jax.Array, free_v: tuple[int, ...],
            custom: bool) -> tuple[jax.Array, jax.Array]:
    v = volts
    for q, j in enumerate(free_v):
        v = v.at[j].set(x[q] * MAX_VOLTAGE)
    dl = x[len(free_v):].reshape(dl0.shape) * jnp.asarray(_SCALE) if custom else dl0
    return v, dl


def _chain_at(dl: jax.Array, phi: jax.Array) -> ch.Chain:
    blocks = jax.vmap(lambda a: blk.make_block({"D": a[0], "L": a[1], "lambda1": a[2]}))(dl)
    return ch.Chain(blocks=blocks, phi=phi, gravity_dir=jnp.array([0.0, 0.0, -1.0]), base_rotation=jnp.eye(3))


def _residual(x: jax.Array, thetas: jax.Array, volts: jax.Array, dl0: jax.Array, phi: jax.Array,
              pos: jax.Array, dirs: jax.Array, loads: jax.Array, dir_scale: jax.Array,
              has_dir: tuple[bool, ...], free_v: tuple[int, ...], custom: bool) -> jax.Array:
    """Tip (and direction) residuals of every target, differentiable in x through the equilibrium."""
    v, dl = _unpack(x, volts, dl0, free_v, custom)
    chain = _chain_at(dl, phi)
    out = []
    for j in range(len(has_dir)):
        th = jax.lax.stop_gradient(thetas[j])
        args = (v[j], loads[j], jnp.zeros(3), chain)
        H = jax.lax.stop_gradient(jax.hessian(ch.energy)(th, *args))
        th_hat = th - jnp.linalg.solve(H, _energy_grad(th, *args))  # exact at θ*: the implicit derivative
        ta = _tip_and_axis(th_hat, chain)
        out.append(ta[:3] - pos[j])
        if has_dir[j]:
            out.append(dir_scale * (ta[3:] - dirs[j]))
    return jnp.concatenate(out)


_STATIC = ("has_dir", "free_v", "custom")
_residual_j = jax.jit(_residual, static_argnames=_STATIC)
_jacobian_j = jax.jit(jax.jacfwd(_residual), static_argnames=_STATIC)


def _refine(blocks: list[dict[str, float]], phi: np.ndarray, volts: np.ndarray, sp: _Space,
            custom: bool) -> tuple[list[dict[str, float]], np.ndarray]:
    """Least squares on the free voltages (and with ``custom`` the blocks' D, L, λ1), the Jacobian
    through the equilibrium by implicit differentiation. Returns the refined blocks and voltages."""
    from scipy.optimize import least_squares

    free_v = tuple(j for j, t in enumerate(sp.targets) if t.voltage is None)
    x0, lo, hi = [], [], []
    for j in free_v:
        x0.append(volts[j] / MAX_VOLTAGE)
        lo.append(0.0)
        hi.append(1.0)
    if custom:
        for b in blocks:
            for k in _NAMES:
                a, z = CUSTOM_BOUNDS[k]
                x0.append(b[k] / z)
                lo.append(a / z)
                hi.append(1.0)
    if not x0:
        return blocks, volts
    x0a = np.clip(np.array(x0), lo, hi)
    dl0 = jnp.array([[b[k] for k in _NAMES] for b in blocks])
    vj, phj = jnp.asarray(volts, dtype=float), jnp.asarray(phi, dtype=float)
    T = len(sp.targets)
    pos = jnp.asarray(np.array([t.position for t in sp.targets]))
    dirs = jnp.asarray(np.array([t.direction if t.direction is not None else np.zeros(3) for t in sp.targets]))
    loads = jnp.asarray(np.array([t.load for t in sp.targets]))
    statics = {"has_dir": tuple(t.direction is not None for t in sp.targets), "free_v": free_v, "custom": custom}
    cache: dict[bytes, jax.Array] = {}

    def thetas(x: np.ndarray) -> jax.Array:
        key = np.asarray(x).tobytes()
        if key not in cache:
            v, dl = _unpack(jnp.asarray(x), vj, dl0, free_v, custom)
            chain = _chain_at(dl, phj)
            cache.clear()
            cache[key] = jnp.stack([solve_chain(chain, v[j], loads[j]).x for j in range(T)])
        return cache[key]

    def args(x: np.ndarray) -> tuple:
        return (jnp.asarray(x), thetas(x), vj, dl0, phj, pos, dirs, loads, jnp.asarray(sp.dir_scale))

    # residuals in mm: in metres the gradient of a µm-sized residual is below any sensible gtol
    sol = least_squares(lambda x: 1e3 * np.asarray(_residual_j(*args(x), **statics)), x0a,
                        jac=lambda x: 1e3 * np.asarray(_jacobian_j(*args(x), **statics)),
                        bounds=(lo, hi), method="trf", xtol=1e-12, ftol=1e-14, gtol=1e-14, max_nfev=40)
    v, dl = _unpack(jnp.asarray(sol.x), vj, dl0, free_v, custom)
    new_blocks = [dict(zip(_NAMES, (float(a) for a in np.asarray(dl[i])), strict=True)) for i in range(len(blocks))] \
        if custom else blocks
    return new_blocks, np.asarray(v)


def _verify(ids: tuple[int, ...], blocks: list[dict[str, float]], phi: np.ndarray, volts: np.ndarray,
            sp: _Space, search_error: float) -> tuple[ChainDesign | None, str]:
    """The forward path-following solve at each target; None (and why) if any ramp is not stable."""
    chain = _chain_of(blocks, phi)
    m = len(blocks)
    T = len(sp.targets)
    tips, axes, thetas, e2 = np.zeros((T, 3)), np.zeros((T, 3)), np.zeros((T, m)), np.zeros(T)
    flags: list[Flag] = []
    ta_fn = jax.jit(_tip_and_axis)
    for j, t in enumerate(sp.targets):
        r = sweep_chain(chain, path_to(np.array([volts[j]])), t.load)
        if not (bool(np.all(r.converged)) and bool(np.all(r.stable))):
            lost = "" if r.instability_voltage is None else f" (branch lost at {r.instability_voltage / 1e3:.4g} kV)"
            return None, f"target {j + 1}: the ramp to {volts[j] / 1e3:.4g} kV is not stable{lost}"
        thetas[j] = r.theta[-1]
        ta = np.asarray(ta_fn(jnp.asarray(r.theta[-1]), chain))
        tips[j], axes[j] = ta[:3], ta[3:]
        e2[j] = float(_target_error2(tips[j], axes[j], t, sp.dir_scale))
        flags.extend(block_flags(blocks, r.voltage, t.load, r.theta, r.field))
    seen: dict[str, Flag] = {}
    for f in flags:
        if f.name not in seen or abs(f.value) > abs(seen[f.name].value):
            seen[f.name] = f
    err = float(np.sqrt(np.mean(e2)))
    return ChainDesign(ids=ids, blocks=tuple(blocks), phi=phi, voltages=volts, tips=tips, axes=axes, theta=thetas,
                       errors=np.sqrt(e2), error=err, search_error=search_error, stable=True,
                       flags=tuple(seen.values())), ""


def _merge(a: tuple[np.ndarray, ...], b: tuple[np.ndarray, ...], keep: int) -> tuple[np.ndarray, ...]:
    """The best ``keep`` of two sets of (index, φ, voltages, err²), each chain once."""
    rows = [np.concatenate([x, y]) for x, y in zip(a, b, strict=True)]
    key = np.concatenate([rows[0], rows[1], rows[2]], axis=1)
    _, first = np.unique(key, axis=0, return_index=True)
    sel = first[_top(rows[3][first], keep)]
    return tuple(r[sel] for r in rows)
