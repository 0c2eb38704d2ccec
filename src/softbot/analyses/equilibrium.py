"""Equilibria of energies U(x; args): Newton on ∇U with the Hessian, and load-path following.

The energy is a value (``softbot.energy.Energy``, or a plain function ``f(x, *args)``): the solvers
use its structured ``derivatives`` when it has them, autodiff otherwise. Solvers are values passed in
(``minimize(energy, x0, args, solver=Newton())``); energies and solvers are hashable and hold no
numbers, everything numeric is in ``args``, so ``minimize`` is pure and jits once per shape
(``jit_minimize``). No state is kept here between calls.

``Newton``        globalised: eigenvalue-modified Hessian (a descent direction even where U is not
                  convex), step cap and Armijo backtracking; iterates until converged or ``max_iter``.
``FixedNewton``   a fixed number of capped Newton steps, no line search: the fast batched path for
                  well-posed problems (the block table, benchmarks). Whether it converged is still
                  reported, from the size of its last step and the Hessian there.
``LocalNewton``   capped Newton that refuses to leave the convex region it starts in (every iterate
                  must have a positive-definite Hessian). ``follow`` uses it to stay on one branch of
                  equilibria; when it fails, the branch has been lost (a fold: pull-in, snap-through).

Every result says how it was obtained: ``method``, ``converged``, ``stable`` (Hessian positive
definite), ``iterations``, ``step`` (size of the last Newton step) and ``min_eig``; ``Equilibrium`` and
``PathResult`` satisfy ``softbot.results.Result``.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import jax
import jax.numpy as jnp
import numpy as np
from jax import Array

from softbot.configuration import require_x64
from softbot.energy import Energy, as_energy
from softbot.pytree import pytree_dataclass, replace, static_field
from softbot.results import Flag, dataset_attrs, header, json_ready

if TYPE_CHECKING:
    import xarray as xr

# what the solvers take: an ``Energy`` (with structured derivatives, if it has them) or a plain
# function ``f(x, *args)`` (autodiff derivatives)
EnergyLike = Energy | Callable[..., Array]


@pytree_dataclass
class Equilibrium:
    x: Array
    step: Array  # size of the last Newton step (inf-norm, units of x)
    min_eig: Array  # smallest Hessian eigenvalue at x
    iterations: Array
    converged: Array
    stable: Array
    method: str = static_field(default="newton")
    flags: tuple[Flag, ...] = static_field(default=())

    def to_json(self) -> dict[str, Any]:
        return {**header(self), **json_ready(self._fields())}

    def to_dataset(self) -> xr.Dataset:
        """One variable per field; batch axes (those of ``converged``) are ``point_i``, those of x
        beyond them ``dof``. Units are those of the energy's variables, which a solver does not know."""
        import xarray as xr

        batch = tuple(f"point_{i}" for i in range(np.ndim(self.converged)))
        dof = ("dof",) * (np.ndim(self.x) - len(batch))
        data = {k: ((*batch, *dof) if k == "x" else batch, np.asarray(v)) for k, v in self._fields().items()}
        ds = xr.Dataset(data, attrs=dataset_attrs(self))
        for k in ds.data_vars:
            ds[k].attrs["units"] = ""
        return ds

    def _fields(self) -> dict[str, Any]:
        return {"x": self.x, "step": self.step, "min_eig": self.min_eig, "iterations": self.iterations,
                "converged": self.converged, "stable": self.stable}


def _min_eig(H: Array) -> Array:
    return H if H.ndim == 0 else jnp.linalg.eigvalsh(H)[0]


def _cap(d: Array, max_step: float) -> Array:
    n = jnp.max(jnp.abs(d))
    return d * jnp.minimum(1.0, max_step / jnp.where(n > 0, n, 1.0))


def _finish(
    f: Energy, x: Array, args: tuple, step: Array, it: Array, xtol: float, method: str
) -> Equilibrium:
    """Judge the result by the solver's own measure: the Newton step that would follow, and H there.

    Comparisons with NaN are False, so a diverged solve is never reported converged or stable.
    """
    g, H = f.gradient_and_hessian(x, args)
    # materialise once: otherwise XLA re-derives the whole Newton chain for each output field
    x, g, H, step = jax.lax.optimization_barrier((x, g, H, step))
    if H.ndim == 0:
        nxt = jnp.abs(g / H)
        lam = H
        stable = H > 0
    else:
        nxt = jnp.max(jnp.abs(jnp.linalg.solve(H, g)))
        lam = jnp.linalg.eigvalsh(H)[0]
        stable = lam > 1e-12 * jnp.max(jnp.abs(H))
    return Equilibrium(
        x=x, step=jnp.maximum(step, nxt), min_eig=lam, iterations=it, converged=nxt < xtol, stable=stable,
        method=method,
    )


@dataclass(frozen=True)
class NextStep:
    """Judge a fixed-step Newton solve by the Newton step that would follow the last one (one more
    derivative evaluation), against the solver's ``xtol``."""


@dataclass(frozen=True)
class LastStep:
    """Judge a fixed-step Newton solve by the last step taken, which must be below ``xtol``: Newton
    converges quadratically, so the error left is of order step² (< 1e-13 rad for the default) — the
    fast path (no derivative evaluation after the last step)."""

    xtol: float = 3e-7


@dataclass(frozen=True)
class FixedNewton:
    """``require_convex``: report not-converged if any iterate had a Hessian that was not positive
    definite — so a warm start that crossed a fold can never pass for a continuation of its branch.
    ``judge``: how convergence is decided, ``NextStep()`` or ``LastStep(xtol)``."""

    iters: int = 6
    xtol: float = 1e-9
    max_step: float = 0.5
    require_convex: bool = False
    judge: NextStep | LastStep = NextStep()

    method = "fixed-step newton"

    def minimize(self, f: EnergyLike, x0: Array, args: tuple) -> Equilibrium:
        require_x64("an equilibrium solve")
        f = as_energy(f)
        x0 = jnp.asarray(x0, dtype=float)
        if isinstance(self.judge, LastStep):
            return self._minimize_last(f, x0, args, self.judge.xtol)

        def body(_: int, s: tuple) -> tuple:
            x, _step, convex = s
            g, H = f.gradient_and_hessian(x, args)
            if self.require_convex:
                convex = convex & (_min_eig(H) > 0)
            d = self._direction(g, H)
            return x + d, jnp.max(jnp.abs(d)), convex

        # scalar problems unroll (small graphs, faster batched); vector ones loop (fast compiles)
        x, step, convex = jax.lax.fori_loop(
            0, self.iters, body, (x0, jnp.asarray(jnp.inf), jnp.asarray(True)), unroll=x0.ndim == 0
        )
        res = _finish(f, x, args, step, jnp.asarray(self.iters), self.xtol, self.method)
        return self._convex_gate(res, convex)

    def _direction(self, g: Array, H: Array) -> Array:
        """Capped Newton step; where it is not a descent direction (H not positive definite), a
        scaled gradient step instead (such an iterate is never certified as converged)."""
        if H.ndim == 0:
            d = jnp.where(H > 0, -g / H, -jnp.sign(g) * self.max_step)
        else:
            d = -jnp.linalg.solve(H, g)
            d = jnp.where(jnp.dot(d, g) < 0, d, -g / jnp.max(jnp.abs(jnp.diag(H))))
        return _cap(d, self.max_step)

    def _convex_gate(self, res: Equilibrium, convex: Array) -> Equilibrium:
        return replace(res, converged=res.converged & convex) if self.require_convex else res

    def _minimize_last(self, f: Energy, x0: Array, args: tuple, xtol: float) -> Equilibrium:
        x, d, H, convex = x0, jnp.asarray(jnp.inf), jnp.asarray(jnp.nan), jnp.asarray(True)
        for _ in range(self.iters):
            g, H = f.gradient_and_hessian(x, args)
            lam = _min_eig(H)
            convex = convex & (lam > 0)
            d = self._direction(g, H)
            x = x + d
        step = jnp.max(jnp.abs(d))
        lam = _min_eig(H)
        res = Equilibrium(
            x=x, step=step, min_eig=lam, iterations=jnp.asarray(self.iters),
            converged=step < xtol, stable=lam > 0, method=self.method,
        )
        return self._convex_gate(res, convex)


@dataclass(frozen=True)
class Newton:
    max_iter: int = 60
    xtol: float = 1e-10
    max_step: float = 0.3
    c_armijo: float = 1e-4
    method = "newton (modified Hessian, Armijo line search)"

    def minimize(self, f: EnergyLike, x0: Array, args: tuple) -> Equilibrium:
        require_x64("an equilibrium solve")
        f = as_energy(f)
        x0 = jnp.asarray(x0, dtype=float)

        def direction(g: Array, H: Array) -> Array:
            if H.ndim == 0:
                return -g / jnp.maximum(jnp.abs(H), 1e-12 * (1.0 + jnp.abs(g)))
            w, Q = jnp.linalg.eigh(H)
            floor = 1e-8 * jnp.max(jnp.abs(w)) + 1e-300
            return -Q @ ((Q.T @ g) / jnp.maximum(jnp.abs(w), floor))

        def cond(s: tuple) -> Array:
            _, it, step, _ = s
            return (it < self.max_iter) & (step >= self.xtol)

        def body(s: tuple) -> tuple:
            x, it, _, _ = s
            g, H = f.gradient_and_hessian(x, args)
            d = _cap(direction(g, H), self.max_step)
            fx = f(x, *args)
            slope = jnp.sum(g * d)
            small = jnp.max(jnp.abs(d)) < 1e-6  # quadratic regime: energy differences are round-off

            def ls_cond(t: Array) -> Array:
                bad = f(x + t * d, *args) > fx + self.c_armijo * t * slope
                return bad & (t > 1e-10) & ~small

            t = jax.lax.while_loop(ls_cond, lambda t: 0.5 * t, jnp.asarray(1.0))
            xn = x + t * d
            return xn, it + 1, jnp.max(jnp.abs(t * d)), slope

        x, it, step, _ = jax.lax.while_loop(
            cond, body, (x0, jnp.asarray(0), jnp.asarray(jnp.inf), jnp.asarray(0.0))
        )
        return _finish(f, x, args, step, it, self.xtol, self.method)


@dataclass(frozen=True)
class LocalNewton:
    max_iter: int = 30
    xtol: float = 1e-10
    max_step: float = 0.05
    method = "local newton (convex region only)"

    def minimize(self, f: EnergyLike, x0: Array, args: tuple) -> Equilibrium:
        require_x64("an equilibrium solve")
        f = as_energy(f)
        x0 = jnp.asarray(x0, dtype=float)

        def cond(s: tuple) -> Array:
            _, it, step, ok = s
            return (it < self.max_iter) & (step >= self.xtol) & ok

        def body(s: tuple) -> tuple:
            x, it, _, _ = s
            g, H = f.gradient_and_hessian(x, args)
            ok = _min_eig(H) > 0
            d = -g / H if H.ndim == 0 else -jnp.linalg.solve(H, g)
            d = _cap(d, self.max_step)
            return jnp.where(ok, x + d, x), it + 1, jnp.max(jnp.abs(d)), ok

        x, it, step, ok = jax.lax.while_loop(
            cond, body, (x0, jnp.asarray(0), jnp.asarray(jnp.inf), jnp.asarray(True))
        )
        res = _finish(f, x, args, step, it, self.xtol, self.method)
        return replace(res, converged=ok & res.converged & res.stable, stable=res.stable & ok)


Solver = FixedNewton | Newton | LocalNewton


def batched(fn: Callable[..., Any], *xs: Any, batch_size: int = 1024) -> Any:
    """``vmap(fn)(*xs)`` evaluated in chunks of ``batch_size``: the working set stays in cache, which on
    a CPU is worth about 2x over one vmap across a large batch. Leading axes of ``xs`` must agree."""
    require_x64("a batched solve")
    return jax.lax.map(lambda a: fn(*a), xs, batch_size=batch_size)


def bucket(n: int, batch_size: int = 1024) -> int:
    """A row count ≥ n from a small set of sizes (≤ 12.5 % more than n beyond 8 batches), so that jitted
    batched solves of many different sizes (a branch and bound's levels) compile a few times, not each."""
    if n <= batch_size:
        return max(16, 1 << max(0, (n - 1).bit_length()))
    nb = -(-n // batch_size)
    step = 1 if nb <= 8 else 1 << (nb.bit_length() - 4)
    return -(-nb // step) * step * batch_size


def pad_rows(x: Any, n: int) -> Any:
    """``x`` (leading axis ≥ 1) padded to ``n`` rows by repeating its first row."""
    x = jnp.asarray(x)
    return x if x.shape[0] == n else jnp.concatenate([x, jnp.repeat(x[:1], n - x.shape[0], axis=0)])


THREADED_MIN = 16  # batches: below this many a batch is solved from one thread (the split costs more)


def cpu_threads(n: int, batch_size: int) -> int:
    """How many threads to solve ``n`` rows from: this machine's cores, on a CPU device and a large batch."""
    if n < THREADED_MIN * batch_size:
        return 1
    try:
        device = getattr(jax.config, "jax_default_device", None) or jax.devices()[0]
    except RuntimeError:
        return 1
    return max(1, os.cpu_count() or 1) if getattr(device, "platform", str(device)) == "cpu" else 1


def threaded(call: Callable[..., Any], arrays: tuple[Any, ...], batch_size: int = 1024, pad: bool = False) -> Any:
    """``call(*arrays)`` for a jitted batched ``call`` whose rows are independent, its outputs' leading axis
    the rows'. On a CPU one XLA map runs on one core: equal parts of the rows dispatched from as many Python
    threads run side by side (1.7x on 2 cores); every row's numbers are its own, bit for bit. ``pad``: the
    rows (of each part) rounded up to one of a few sizes (``bucket``), for callers whose row count
    changes from call to call (each size is a compile). ``call`` must make no custom call (no batched
    LAPACK: ``jnp.linalg.solve``, ``eigh``): such a call splits its batch over XLA's CPU pool and waits
    for it, and programs doing so side by side can leave the pool no thread to run the parts
    (``softbot.analyses.gait_run.side_by_side_safe``); the chain solves use their own LDLᵀ, and a test
    checks the compiled program."""
    n = len(arrays[0])
    parts = cpu_threads(n, batch_size)
    size = -(-n // parts) if n else 0
    rows = bucket(size, batch_size) if pad and size else size
    chunks = [tuple(pad_rows(a[s:s + size], rows) for a in arrays) for s in range(0, n, size)] if n else [arrays]
    if len(chunks) == 1:
        out = call(*chunks[0])
    else:
        with ThreadPoolExecutor(len(chunks)) as pool:
            outs = list(pool.map(lambda c: jax.block_until_ready(call(*c)), chunks))
        out = jax.tree_util.tree_map(lambda *a: jnp.concatenate(a), *outs)
    return out if len(chunks) * rows == n or not n else jax.tree_util.tree_map(lambda a: a[:n], out)


def minimize(energy: EnergyLike, x0: Array, args: tuple = (), solver: Solver | None = None) -> Equilibrium:
    """The equilibrium of ``energy(x, *args)`` nearest ``x0`` that ``solver`` finds. Pure: call it
    inside a jitted function, or outside one, where it runs compiled (``jit_minimize``: once per
    energy, solver and shapes). Run op by op, a solver's loops would be traced and compiled anew at
    every call (about 10 s for a 3-block chain on a 2-core machine, against milliseconds)."""
    solver = solver or Newton()
    if jax.config.jax_disable_jit or _traced(x0, args):  # type: ignore[attr-defined]
        return solver.minimize(energy, x0, args)
    return jit_minimize(energy, x0, args, solver)


def _traced(*values: Any) -> bool:
    return any(isinstance(leaf, jax.core.Tracer) for leaf in jax.tree_util.tree_leaves(values))


def _minimize(energy: EnergyLike, x0: Array, args: tuple, solver: Solver) -> Equilibrium:
    return solver.minimize(energy, x0, args)


# ``minimize`` compiled once per (energy, solver, shapes of x0 and args): energies and solvers are
# hashable values, everything numeric is an argument
jit_minimize = jax.jit(_minimize, static_argnames=("energy", "solver"))

PATH_METHOD = "path following (globalised Newton, then local Newton; fold by bisection + extended system)"


@dataclass(frozen=True)
class PathResult:
    """Equilibria along a load path s_k (e.g. voltage), followed on one branch from s_0."""

    s: np.ndarray
    x: np.ndarray  # (K, ...) NaN where no equilibrium on the branch exists
    valid: np.ndarray  # (K,) bool: converged and stable on the followed branch
    min_eig: np.ndarray
    iterations: np.ndarray
    lost_at: float | None  # the load at which the branch ends (fold), None if it never ends
    x_at_loss: np.ndarray | None
    method: str = PATH_METHOD
    flags: tuple[Flag, ...] = ()

    @property
    def converged(self) -> np.ndarray:
        """(K,) a point counts as solved only on the followed branch, so this is ``valid``."""
        return self.valid

    def to_json(self) -> dict[str, Any]:
        return {**header(self), **json_ready({
            "s": self.s, "x": self.x, "valid": self.valid, "min_eig": self.min_eig, "iterations": self.iterations,
            "lost_at": self.lost_at, "x_at_loss": self.x_at_loss,
        })}

    def to_dataset(self) -> xr.Dataset:
        """Variables over the load ``s`` (and ``dof`` for a vector x); ``lost_at`` an attribute (NaN: never).
        Units are those of the energy's variables and load, which the follower does not know."""
        import xarray as xr

        dims = ("s",) if self.x.ndim == 1 else ("s", "dof")
        ds = xr.Dataset(
            {"x": (dims, self.x), "valid": ("s", self.valid), "min_eig": ("s", self.min_eig),
             "iterations": ("s", self.iterations)},
            coords={"s": self.s},
            attrs={**dataset_attrs(self), "lost_at": np.nan if self.lost_at is None else self.lost_at},
        )
        for k in (*ds.data_vars, "s"):
            ds[k].attrs["units"] = ""
        return ds


def follow(
    f: EnergyLike,
    x0: Array,
    s_values: np.ndarray,
    args: tuple = (),
    first: Solver | None = None,
    local: LocalNewton | None = None,
    bisections: int = 48,
) -> PathResult:
    """Follow the equilibrium branch of ``f(x, s, *args)`` through ``s_values`` (increasing).

    The first point is solved with ``first`` (globalised Newton) from ``x0``; each later point with
    ``LocalNewton`` from the previous one, which cannot jump to another branch. Where it fails the
    branch has been lost; the load of the fold is then located by bisection and refined with the
    extended system ∇U = 0, H v = 0 (the critical load, e.g. the pull-in voltage).
    """
    first = first or Newton()
    local = local or LocalNewton()
    s_values = np.asarray(s_values, dtype=float)

    def solve(solver: Solver, x: Array, s: float) -> Equilibrium:
        # the load is one more argument of the energy: f(x, s, *args); a strong float64 so that every
        # load reuses one compilation
        return jit_minimize(f, x, (jnp.asarray(s, dtype=float), *args), solver)

    r0 = solve(first, jnp.asarray(x0, dtype=float), s_values[0])
    xs, valid, eigs, iters = [], [], [], []
    x_prev = r0.x
    ok0 = bool(r0.converged & r0.stable)
    lost_at: float | None = None
    x_loss: np.ndarray | None = None
    if not ok0:
        lost_at, x_loss = float(s_values[0]), None
    alive = ok0
    for k, s in enumerate(s_values):
        if not alive:
            xs.append(np.full(np.shape(x_prev), np.nan))
            valid.append(False)
            eigs.append(np.nan)
            iters.append(0)
            continue
        r = r0 if k == 0 else solve(local, x_prev, s)
        if bool(r.converged):
            x_prev = r.x
            xs.append(np.asarray(r.x))
            valid.append(True)
            eigs.append(float(r.min_eig))
            iters.append(int(r.iterations))
            continue
        reached, lo, x_lo, h = _substeps(lambda x, t: solve(local, x, t), x_prev, float(s_values[k - 1]),
                                         float(s), bisections)
        if reached is not None:
            x_prev = reached.x
            xs.append(np.asarray(reached.x))
            valid.append(True)
            eigs.append(float(reached.min_eig))
            iters.append(int(r.iterations) + int(reached.iterations))
            continue
        hi = lo + 2.0 * h
        s_fold, x_fold = _refine_fold(f, x_lo, lo, args)
        if s_fold is None or not (lo - 1e-3 * abs(lo) <= s_fold <= hi + 1e-3 * abs(hi)):
            s_fold, x_fold = 0.5 * (lo + hi), np.asarray(x_lo)
        lost_at, x_loss = float(s_fold), np.asarray(x_fold)
        alive = False
        xs.append(np.full(np.shape(x_prev), np.nan))
        valid.append(False)
        eigs.append(np.nan)
        iters.append(int(r.iterations))
    return PathResult(
        s=s_values,
        x=np.array(xs),
        valid=np.array(valid, dtype=bool),
        min_eig=np.array(eigs),
        iterations=np.array(iters),
        lost_at=lost_at,
        x_at_loss=x_loss,
    )


def _substeps(solve: Callable[[Array, float], Equilibrium], x_prev: Array, lo: float, s: float,
              bisections: int) -> tuple[Equilibrium | None, float, Array, float]:
    """The local step from ``lo`` to ``s`` failed: either it was too long for Newton's basin (the branch goes
    on) or the branch ends there (a fold). Continue in sub-steps, halving on failure: reaching ``s`` means the
    branch goes on (its equilibrium returned); a sub-step that shrinks to round-off locates the fold (None).
    Also returned: the last load reached, its equilibrium's x and the last sub-step."""
    x_lo = x_prev
    h = 0.5 * (s - lo)
    for _ in range(4 * bisections):
        t = min(lo + h, s)
        rm = solve(x_lo, t)
        if bool(rm.converged):
            lo, x_lo = t, rm.x
            if t >= s:
                return rm, lo, x_lo, h
        else:
            h *= 0.5
        if h <= 1e-12 * max(abs(lo), 1.0):
            break
    return None, lo, x_lo, h


def _fold_energy(f: EnergyLike, scalar: bool, xv: Array, sv: Array, args: tuple) -> Array:
    return f(xv[0] if scalar else xv, sv, *args)


def _fold_residual_of(z: Array, args: tuple, f: EnergyLike, scalar: bool) -> Array:
    """[∇U; H v; v·v − 1] at z = (x, s, v): compiled once per energy and shape (the energy a static argument,
    the parameters traced), not at every fold a path meets."""
    n = (z.shape[0] - 1) // 2
    xv, sv, vv = z[:n], z[n], z[n + 1:]

    def grad(y: Array) -> Array:
        return jax.grad(_fold_energy, argnums=2)(f, scalar, y, sv, args)

    return jnp.concatenate([grad(xv), jax.jvp(grad, (xv,), (vv,))[1], jnp.array([vv @ vv - 1.0])])


_fold_residual = jax.jit(_fold_residual_of, static_argnums=(2, 3))
_fold_jacobian = jax.jit(jax.jacfwd(_fold_residual_of), static_argnums=(2, 3))
_fold_hessian = jax.jit(lambda x, s, args, f, scalar: jax.hessian(_fold_energy, argnums=2)(f, scalar, x, s, args),
                        static_argnums=(3, 4))


def _refine_fold(
    f: EnergyLike, x: Array, s: float, args: tuple, iters: int = 30
) -> tuple[float | None, np.ndarray]:
    """Newton on the extended system [∇U(x,s); H(x,s) v; v·v − 1] for the fold (x*, s*, v*)."""
    # a scalar energy (one block) takes x as a number; a chain of one block takes a vector of one
    scalar = jnp.ndim(x) == 0
    x = jnp.atleast_1d(jnp.asarray(x, dtype=float))

    H = _fold_hessian(x, jnp.asarray(s, dtype=float), args, f, scalar)
    w, Q = jnp.linalg.eigh(H)
    v = Q[:, 0]
    n = x.shape[0]
    z = jnp.concatenate([x, jnp.array([s]), v])
    scale_s = max(abs(s), 1.0)
    for _ in range(iters):
        r = _fold_residual(z, args, f, scalar)
        J = _fold_jacobian(z, args, f, scalar)
        try:
            dz = np.linalg.solve(np.asarray(J), -np.asarray(r))
        except np.linalg.LinAlgError:
            return None, np.asarray(x)
        z = z + dz
        if not np.all(np.isfinite(np.asarray(z))):
            return None, np.asarray(x)
        if abs(dz[n]) < 1e-13 * scale_s and np.max(np.abs(dz[:n])) < 1e-12:
            break
    else:
        return None, np.asarray(x)
    xs = np.asarray(z[:n])
    return float(z[n]), (xs[0] if scalar else xs)
