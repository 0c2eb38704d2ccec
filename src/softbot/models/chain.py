"""A chain of m building blocks in series (Atia et al. 2024, Eqs. 30–38), in 3-D.

The total energy (Eq. 34 with Eqs. 36–38)

    U(θ) = Σ_m U_int,m(θ_m, V_m) + Σ_m m_b g (−ĝ·P_cm) + W_load (−ĝ·P_tip) − F·P_tip

is written once (``energy``); ``ENERGY`` is it as a ``softbot.energy.Energy`` together with its
structured derivatives (``energy_derivatives``), which is what the solvers are given. ``gravity_dir`` ĝ is
the direction of gravity in the base frame. The default (0, 0, −1) is the paper's convention
(U_weight = weight·Z, Eqs. 23–24, 36–37): the chain stands up from its base along +Z. A hanging chain
(a finger pointing down, as in the gripper) has ĝ = (0, 0, +1).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
from jax import Array

from softbot.components import dea_block as blk
from softbot.energy import Energy
from softbot.models.kinematics import arc_point, chain_points, rot_zy
from softbot.pytree import pytree_dataclass


@pytree_dataclass
class Chain:
    """m blocks, base to tip. ``blocks`` holds BlockParams whose leaves have a leading axis of size m."""

    blocks: blk.BlockParams
    phi: Array  # (m,) direction angles, rad
    gravity_dir: Array  # (3,) unit vector in the base frame
    base_rotation: Array  # (3,3)


def make_chain(
    blocks: list[blk.BlockParams],
    phi: Array | None = None,
    gravity_dir: tuple[float, float, float] = (0.0, 0.0, -1.0),
    base_rotation: Array | None = None,
) -> Chain:
    stacked = jax.tree_util.tree_map(lambda *xs: jnp.stack(xs), *blocks)
    m = len(blocks)
    return Chain(
        blocks=stacked,
        phi=jnp.zeros(m) if phi is None else jnp.asarray(phi, dtype=float),
        gravity_dir=jnp.asarray(gravity_dir, dtype=float),
        base_rotation=jnp.eye(3) if base_rotation is None else jnp.asarray(base_rotation, dtype=float),
    )


def centreline_length(theta: Array, p: blk.BlockParams) -> Array:
    """D_m = L + 2 L_rigid − h θ (Eq. 30)."""
    return p.L + 2.0 * p.L_rigid - p.h * theta


def points(theta: Array, chain: Chain) -> tuple[Array, Array, Array]:
    return chain_points(theta, chain.phi, centreline_length(theta, chain.blocks), chain.base_rotation)


def internal_energies(theta: Array, voltage: Array, chain: Chain) -> Array:
    """U_strain − U_ele + U_NiTi of each block (m,): each depends on its own θ_m only."""
    v = jnp.broadcast_to(voltage, theta.shape)
    return jax.vmap(blk.internal_energy)(theta, v, chain.blocks)


def external_energy(theta: Array, load: Array, force: Array, chain: Chain) -> Array:
    """Block weights at their centroids, the tip weight and the tip force (Eqs. 36–38)."""
    tips, mids, _ = points(theta, chain)
    up = -chain.gravity_dir
    weights = chain.blocks.block_mass * blk.G * (mids @ up)
    tip = tips[-1]
    return jnp.sum(weights) + load * (tip @ up) - force @ tip


def energy(theta: Array, voltage: Array, load: Array, force: Array, chain: Chain) -> Array:
    """Total energy of the chain (J). ``voltage`` scalar or (m,); ``load`` a tip weight (N); ``force`` (3,)."""
    return jnp.sum(internal_energies(theta, voltage, chain)) + external_energy(theta, load, force, chain)


def energy_derivatives(
    theta: Array, voltage: Array, load: Array, force: Array, chain: Chain
) -> tuple[Array, Array]:
    """(∇U, ∇²U) by autodiff, using that the internal energies are separable: their Hessian is diagonal
    and comes from one scalar second derivative per block; only the kinematic part needs a full Hessian."""
    v = jnp.broadcast_to(voltage, theta.shape)
    g1 = jax.grad(blk.internal_energy)

    def gh(t: Array, vv: Array, p: blk.BlockParams) -> tuple[Array, Array]:
        return jax.jvp(lambda y: g1(y, vv, p), (t,), (jnp.ones_like(t),))

    gi, hi = jax.vmap(gh)(theta, v, chain.blocks)
    ge_fn = jax.grad(external_energy)
    ge = ge_fn(theta, load, force, chain)
    He = jax.jacfwd(ge_fn)(theta, load, force, chain)
    return gi + ge, He + jnp.diag(hi)


# the chain's energy as the solvers take it: U(θ, voltage, load, force, chain), the chain an argument
ENERGY = Energy(energy, derivatives=energy_derivatives)


def external_derivatives(theta: Array, load: Array, force: Array, chain: Chain) -> tuple[Array, Array]:
    """(∇, ∇²) of ``external_energy`` in closed form: the same numbers as autodiff, at a fraction of its cost.

    The external energy is linear in the blocks' arc vectors g_j = R_j a_j(θ_j) (to their tips, s = 1,
    and centroids, s = ½): U = Σ_j c1_j·g1_j + c½_j·g½_j, with c½_j = m_j g·up and c1_j the weights of the
    blocks beyond j plus the tip load and force. Bending block i turns everything beyond it about the
    world axis ω_i = R_{i+1} e_y, ∂(R_j x)/∂θ_i = ω_i × R_j x (i < j), and ∂ω_k/∂θ_i = ω_i × ω_k
    (i ≤ k); so, with N_k = Σ_{j>k} g_j c_jᵀ, s_k = Σ_{j>k} c_j·g_j, P_k = g'_k × c_k (summed over both
    kinds of point), for i < k

        ∂U/∂θ_i = c_i·g'_i + ω_i·Σ_{j>i} g_j × c_j,
        ∂²U/∂θ_i∂θ_k = ω_i·P_k + ω_iᵀ N_k ω_k − (ω_i·ω_k) s_k,   ∂²U/∂θ_k² = c_k·g''_k + ω_kᵀ N_k ω_k − s_k,

    where ' is d/dθ of a block's own arc (its shape and its length D(θ) = L + 2 L_rigid − hθ).
    """
    m = theta.shape[0]
    up = -chain.gravity_dir
    w = chain.blocks.block_mass * blk.G
    after = jnp.cumsum(w[::-1])[::-1] - w  # weight of the blocks beyond j
    c1 = after[:, None] * up + load * up - force
    ch_ = w[:, None] * up
    local = rot_zy(chain.phi, theta)
    frames = [chain.base_rotation]
    for j in range(m):
        frames.append(frames[-1] @ local[j])
    R = jnp.stack(frames[:-1])  # (m,3,3) frame at each block's base
    omega = jnp.stack([f[:, 1] for f in frames[1:]])  # (m,3) ω_i = R_{i+1} e_y

    def arc_derivs(th: Array, p: blk.BlockParams, ph: Array, s: float) -> tuple[Array, Array, Array]:
        def a(t: Array) -> Array:
            return arc_point(centreline_length(t, p), t, ph, s)

        def da(t: Array) -> tuple[Array, Array]:
            return jax.jvp(a, (t,), (jnp.ones_like(t),))

        (a0, a1), (_, a2) = jax.jvp(da, (th,), (jnp.ones_like(th),))
        return a0, a1, a2

    def world(local_vecs: Array) -> Array:
        return jnp.einsum("jab,jb->ja", R, local_vecs)

    terms = []
    for s, c in ((1.0, c1), (0.5, ch_)):
        a0, a1, a2 = jax.vmap(lambda t, p, ph, s=s: arc_derivs(t, p, ph, s))(theta, chain.blocks, chain.phi)
        terms.append((c, world(a0), world(a1), world(a2)))

    def beyond(x: Array) -> Array:  # Σ_{j>k} x_j along the first axis
        return jnp.cumsum(x[::-1], axis=0)[::-1] - x

    def total(xs: list[Array]) -> Array:  # over the two kinds of point
        return xs[0] + xs[1]

    own_g = total([jnp.sum(c * g1, axis=1) for c, _, g1, _ in terms])
    own_h = total([jnp.sum(c * g2, axis=1) for c, _, _, g2 in terms])
    M = beyond(total([jnp.cross(g0, c) for c, g0, _, _ in terms]))
    N = beyond(total([jnp.einsum("ja,jb->jab", g0, c) for c, g0, _, _ in terms]))
    s_ = beyond(total([jnp.sum(c * g0, axis=1) for c, g0, _, _ in terms]))
    P = total([jnp.cross(g1, c) for c, _, g1, _ in terms])
    grad = own_g + jnp.sum(omega * M, axis=1)
    oo = omega @ omega.T
    full = omega @ P.T + jnp.einsum("ia,kab,kb->ik", omega, N, omega) - oo * s_[None, :]
    upper = jnp.triu(full, 1)
    H = upper + upper.T + jnp.diag(own_h + jnp.einsum("ka,kab,kb->k", omega, N, omega) - s_)
    return grad, H


def energy_derivatives_closed(
    theta: Array, voltage: Array, load: Array, force: Array, chain: Chain
) -> tuple[Array, Array]:
    """``energy_derivatives`` with the kinematic part in closed form (``external_derivatives``)."""
    v = jnp.broadcast_to(voltage, theta.shape)
    g1 = jax.grad(blk.internal_energy)

    def gh(t: Array, vv: Array, p: blk.BlockParams) -> tuple[Array, Array]:
        return jax.jvp(lambda y: g1(y, vv, p), (t,), (jnp.ones_like(t),))

    gi, hi = jax.vmap(gh)(theta, v, chain.blocks)
    ge, He = external_derivatives(theta, load, force, chain)
    return gi + ge, He + jnp.diag(hi)
