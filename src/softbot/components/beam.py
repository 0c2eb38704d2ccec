"""Planar (2-D) beam elements: stiffness and consistent mass from the element's energies.

Each element has two nodes with three DOFs each, ``[u, v, θ]`` (axial/x, transverse/y, rotation
about z, counter-clockwise). In the element's local frame the strain energy is

    U = ½∫ EA (u')² dx + ½∫ EI (ψ')² dx + ½∫ κGA (v' − ψ)² dx

and the kinetic energy ``T = ½∫ ρA (u̇² + v̇²) dx + ½∫ ρI ψ̇² dx`` (the last term, rotary inertia, is
optional). Axial displacement is linear. Bending uses the *interdependent interpolation* of Friedman
& Kosmatka (1993), whose shape functions depend on Φ = 12 EI / (κ G A L²): for Φ = 0 they are the
cubic Hermite functions of Euler–Bernoulli theory (ψ = v'), for Φ > 0 they give the exact Timoshenko
element (no shear locking). Stiffness and mass matrices are the Hessians of U and T taken by JAX
autodiff at Gauss points — no hand-typed matrices. They are exact for the polynomial fields, so a
rigid-body motion is represented exactly (used for rigid members, which carry mass).

``element_matrices`` is vectorised over elements (jit + vmap) and evaluated in batches of two fixed
sizes (``SMALL_CHUNK`` for small models, else chunks of ``CHUNK``, the last one padded), so the
Hessians are compiled once per batch size, not once per mesh size; identical elements (a uniform
mesh) are evaluated once.
"""

from __future__ import annotations

from functools import lru_cache

import jax
import jax.numpy as jnp
import numpy as np
from jax import Array

# 4-point Gauss–Legendre on [0, 1]: exact for the degree-6 integrands of cubic shape functions.
_GP, _GW = np.polynomial.legendre.leggauss(4)
GAUSS_X = jnp.asarray(0.5 * (_GP + 1.0))
GAUSS_W = jnp.asarray(0.5 * _GW)


def _bending_fields(q: Array, xi: Array, L: Array, phi: Array) -> tuple[Array, Array, Array, Array]:
    """v, v', ψ, ψ' at local coordinate ξ ∈ [0, 1] (derivatives with respect to x = ξ L)."""
    v1, t1, v2, t2 = q[1], q[2], q[4], q[5]
    d = 1.0 + phi

    def v_of(x: Array) -> Array:
        s = x / L
        n1 = (2 * s**3 - 3 * s**2 - phi * s + 1 + phi) / d
        n2 = L * (s**3 - (2 + phi / 2) * s**2 + (1 + phi / 2) * s) / d
        n3 = (-2 * s**3 + 3 * s**2 + phi * s) / d
        n4 = L * (s**3 - (1 - phi / 2) * s**2 - (phi / 2) * s) / d
        return n1 * v1 + n2 * t1 + n3 * v2 + n4 * t2

    def psi_of(x: Array) -> Array:
        s = x / L
        m1 = 6 * (s**2 - s) / (d * L)
        m2 = (3 * s**2 - (4 + phi) * s + 1 + phi) / d
        m3 = -6 * (s**2 - s) / (d * L)
        m4 = (3 * s**2 - (2 - phi) * s) / d
        return m1 * v1 + m2 * t1 + m3 * v2 + m4 * t2

    x = xi * L
    return v_of(x), jax.grad(v_of)(x), psi_of(x), jax.grad(psi_of)(x)


def strain_energy(q: Array, L: Array, EA: Array, EI: Array, phi: Array) -> Array:
    """Strain energy of one element for local DOFs ``q = [u1, v1, θ1, u2, v2, θ2]``.

    ``phi`` = 12 EI/(κGA L²); 0 means Euler–Bernoulli (no shear strain, shear term dropped).
    """
    du = (q[3] - q[0]) / L

    def density(xi: Array) -> Array:
        _, dv, psi, dpsi = _bending_fields(q, xi, L, phi)
        safe_phi = jnp.where(phi > 0, phi, 1.0)
        kGA = jnp.where(phi > 0, 12.0 * EI / (safe_phi * L**2), 0.0)
        return 0.5 * EA * du**2 + 0.5 * EI * dpsi**2 + 0.5 * kGA * (dv - psi) ** 2

    return L * jnp.sum(GAUSS_W * jax.vmap(density)(GAUSS_X))


def kinetic_energy(qdot: Array, L: Array, rhoA: Array, rhoI: Array, phi: Array) -> Array:
    """Kinetic energy of one element for local DOF rates ``qdot`` (rotary inertia ρI may be 0)."""

    def density(xi: Array) -> Array:
        u = (1 - xi) * qdot[0] + xi * qdot[3]
        v, _, psi, _ = _bending_fields(qdot, xi, L, phi)
        return 0.5 * rhoA * (u**2 + v**2) + 0.5 * rhoI * psi**2

    return L * jnp.sum(GAUSS_W * jax.vmap(density)(GAUSS_X))


def _local_matrices(
    L: Array, EA: Array, EI: Array, phi: Array, rhoA: Array, rhoI: Array
) -> tuple[Array, Array]:
    z = jnp.zeros(6)
    K = jax.hessian(strain_energy)(z, L, EA, EI, phi)
    M = jax.hessian(kinetic_energy)(z, L, rhoA, rhoI, phi)
    return K, M


# elements per compiled batch: a small batch for small models, then chunks of one size, so the Hessians
# are compiled twice in all, whatever the size of the mesh
SMALL_CHUNK, CHUNK = 64, 512


@lru_cache(maxsize=1)
def _batched():  # type: ignore[no-untyped-def]
    return jax.jit(jax.vmap(_local_matrices))


def _chunked(fn, columns: np.ndarray, fill: np.ndarray, n_out: int) -> list[np.ndarray]:  # type: ignore[no-untyped-def]
    """Evaluate a jitted, vmapped ``fn`` over the unique rows of ``columns`` (n, k) in batches of
    SMALL_CHUNK or CHUNK (padded with ``fill``), and scatter the results back to all n rows."""
    n = columns.shape[0]
    if n == 0:
        return [np.zeros((0, 6, 6)) for _ in range(n_out)]
    uniq, inverse = unique_rows(columns)
    m = uniq.shape[0]
    chunk = SMALL_CHUNK if m <= SMALL_CHUNK else CHUNK
    size = -(-m // chunk) * chunk
    padded = np.tile(fill, (size, 1))
    padded[:m] = uniq
    outs: list[list[np.ndarray]] = [[] for _ in range(n_out)]
    for start in range(0, size, chunk):
        block = jnp.asarray(padded[start : start + chunk])
        res = fn(*(block[:, j] for j in range(block.shape[1])))
        res = res if isinstance(res, tuple) else (res,)
        for o, r in zip(outs, res, strict=True):
            o.append(np.asarray(r))
    return [np.concatenate(o)[:m][inverse] for o in outs]


def unique_rows(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The distinct rows of a 2-D float array (bitwise) and the index of each row among them."""
    a = np.ascontiguousarray(a, dtype=float)
    if a.shape[0] == 0:
        return a, np.zeros(0, dtype=int)
    rows = a.view(np.dtype((np.void, a.dtype.itemsize * a.shape[1]))).ravel()
    _, first, inverse = np.unique(rows, return_index=True, return_inverse=True)
    return a[first], np.asarray(inverse).ravel()


def element_matrices(
    L: np.ndarray, EA: np.ndarray, EI: np.ndarray, phi: np.ndarray, rhoA: np.ndarray, rhoI: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Local stiffness and consistent mass matrices, shape (n, 6, 6) each, for n elements."""
    n = int(np.size(L))
    args = (L, EA, EI, phi, rhoA, rhoI)
    cols = np.column_stack([np.broadcast_to(np.asarray(a, dtype=float).ravel(), (n,)) for a in args])
    K, M = _chunked(_batched(), cols, np.array([1.0, 1.0, 1.0, 0.0, 1.0, 0.0]), 2)
    return K, M


def rotation(c: np.ndarray, s: np.ndarray) -> np.ndarray:
    """(n, 6, 6) matrices R with q_local = R q_global for elements at angle with cos c, sin s."""
    n = np.size(c)
    R = np.zeros((n, 6, 6))
    for o in (0, 3):
        R[:, o, o] = c
        R[:, o, o + 1] = s
        R[:, o + 1, o] = -s
        R[:, o + 1, o + 1] = c
        R[:, o + 2, o + 2] = 1.0
    return R


# The natural deformations of an element, in its local frame: the stretch u2 − u1 and the end rotations
# relative to the chord, θ1 − (v2 − v1)/L and θ2 − (v2 − v1)/L. They vanish for the rigid motions, the
# null space of K, so K = Bᵀ D B with D the stiffness of the deformations: D = Cᵀ K C for any C with
# B C = I, e.g. the unit vectors of the DOFs u2, θ1, θ2.
DEFORMATION_DOFS = (3, 2, 5)


def deformation_matrices(L: np.ndarray) -> np.ndarray:
    """(n, 3, 6) matrices B: natural deformations = B q_local, for elements of length L."""
    L = np.asarray(L, dtype=float).ravel()
    B = np.zeros((L.size, 3, 6))
    B[:, 0, 0], B[:, 0, 3] = -1.0, 1.0
    for row, end in ((1, 2), (2, 5)):
        B[:, row, 1], B[:, row, 4], B[:, row, end] = 1.0 / L, -1.0 / L, 1.0
    return B


def deformation_stiffness(K_local: np.ndarray) -> np.ndarray:
    """(n, 3, 3) stiffness D of the natural deformations from local stiffness matrices (n, 6, 6)."""
    idx = np.asarray(DEFORMATION_DOFS)
    return np.asarray(K_local)[:, idx[:, None], idx[None, :]]


def shear_phi(EI_over_kGA: np.ndarray, L: np.ndarray) -> np.ndarray:
    """Φ = 12 EI / (κ G A L²), the Timoshenko shear-flexibility parameter of each element, from the
    section's EI/(κGA) (a length², known before the mesh) and the element length."""
    return 12.0 * EI_over_kGA / L**2


def rectangle_shear_coefficient(nu: float | np.ndarray) -> float | np.ndarray:
    """Cowper's shear coefficient of a rectangular section, κ = 10(1+ν)/(12+11ν)."""
    return 10.0 * (1.0 + nu) / (12.0 + 11.0 * nu)


def geometric_energy(q: Array, L: Array, N: Array) -> Array:
    """Initial-stress energy ½ N ∫ (v')² dx of an element carrying axial force N (tension > 0).

    Its Hessian is the consistent geometric stiffness: compression (N < 0) softens bending; at the
    Euler load it cancels the bending stiffness of the buckling mode."""

    def density(xi: Array) -> Array:
        _, dv, _, _ = _bending_fields(q, xi, L, jnp.asarray(0.0))
        return 0.5 * N * dv**2

    return L * jnp.sum(GAUSS_W * jax.vmap(density)(GAUSS_X))


@lru_cache(maxsize=1)
def _batched_geometric():  # type: ignore[no-untyped-def]
    return jax.jit(jax.vmap(lambda L, N: jax.hessian(geometric_energy)(jnp.zeros(6), L, N)))


def geometric_matrices(L: np.ndarray, N: np.ndarray) -> np.ndarray:
    """Local geometric stiffness matrices (n, 6, 6) for element lengths L and axial forces N."""
    n = int(np.size(L))
    cols = np.column_stack([np.broadcast_to(np.asarray(a, dtype=float).ravel(), (n,)) for a in (L, N)])
    return _chunked(_batched_geometric(), cols, np.array([1.0, 0.0]), 1)[0]
