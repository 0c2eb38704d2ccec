"""One block on its own: the planar energy of Eqs. 17–25, written out without the chain machinery.

Same kinematics as ``softbot.models.chain`` (Eq. 30–33 centreline; see that module for why softbot
uses them for single blocks too, where the paper's Eqs. 23–24 put the weight and load on the rod line),
so a one-block chain must agree with this to round-off — which the tests check.
"""

from __future__ import annotations

from jax import Array

from softbot.components import dea_block as blk
from softbot.models.kinematics import _sinc


def heights(theta: Array, p: blk.BlockParams) -> tuple[Array, Array]:
    """Z of the block's centroid and of its tip for a block standing along +Z."""
    Dm = p.L + 2.0 * p.L_rigid - p.h * theta
    zc = Dm * 0.5 * _sinc(0.5 * theta)  # (Dm/θ) sin(θ/2)
    zt = Dm * _sinc(theta)  # (Dm/θ) sin θ
    return zc, zt


def energy(theta: Array, voltage: Array, load: Array, p: blk.BlockParams) -> Array:
    """U_tot = U_strain − U_ele + U_NiTi + U_weight + U_load (Eq. 25); ``load`` is a tip weight in N."""
    zc, zt = heights(theta, p)
    return blk.internal_energy(theta, voltage, p) + p.block_mass * blk.G * zc + load * zt
