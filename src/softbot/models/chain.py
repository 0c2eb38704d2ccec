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
from softbot.models.kinematics import chain_points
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
