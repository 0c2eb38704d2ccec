"""A gripper of identical fingers, each a chain of blocks hanging from a palm (paper Section 4.3).

Geometry (world frame: X horizontal, Z up, object centred at X = 0). Each finger's base sits at
X = ±base_gap/2 and points down, tilted inward by ``base_angle`` β (the paper's base rotation θ0 of
Eq. 43). At 0 V a finger curls *outward* (its blocks bend toward the local +X = away from the object);
voltage straightens it, and because of the tilt the tip then swings inward until it meets the object's
face at X = ±object_width/2. The fingers are symmetric, so one finger is solved and the other mirrors it.

Gravity acts along world −Z, i.e. along (sin β, 0, cos β) in the finger frame: a hanging finger, not the
paper's upright convention of Eqs. 23/36 (which would pull the finger the wrong way).

Unstated in the paper, inferred (see docs/building_blocks.md):
``object_width = 20 mm``  an 8 g object of density ≈ 1 g/cm³ is a 2 cm cube.
``base_angle = 45°``  the photo-only set-up (Figs. 12, 13b) tilts the finger bases inward; 45° makes the
    straightening stroke of a 2 × ID 36 finger move its tip mostly horizontally.
``base_gap = auto``  the object face is placed at the middle of the fingertip's horizontal stroke over
    0 – V_max, so the fingers touch part-way up the ramp as the paper's flowchart (Fig. 13a) expects.
``friction = 0.5``  fingertip (sensor pad) on the object; a typical polymer-on-polymer value.

With the identified block defaults (t0, h_c) this set-up holds the 8 g object with a margin of +13.9 %
(89.3 mN per finger against 78.5 mN); one assumption at a time it holds for μ ≥ 0.439, base gaps of
51.9–57.0 mm (auto: 56.45 mm) and β ≥ 40.9°. ``softbot.studies.papers.gripper_check`` computes these.
"""

from __future__ import annotations

from dataclasses import dataclass

import jax.numpy as jnp
import numpy as np
from jax import Array

from softbot.components import dea_block as blk
from softbot.models import chain as ch


@dataclass(frozen=True)
class Gripper:
    finger: ch.Chain
    n_fingers: int
    base_angle: float  # rad, inward tilt
    base_x: float  # m, |X| of a finger base
    object_half_width: float  # m
    object_mass: float  # kg
    friction: float


def finger_frame(beta: float) -> np.ndarray:
    """World-from-finger rotation for the right-hand finger (base at +X)."""
    s, c = np.sin(beta), np.cos(beta)
    x_f = np.array([c, 0.0, -s])
    y_f = np.array([0.0, -1.0, 0.0])
    z_f = np.array([-s, 0.0, -c])
    return np.stack([x_f, y_f, z_f], axis=1)


def make_finger(blocks: list[blk.BlockParams], beta: float) -> ch.Chain:
    return ch.make_chain(blocks, gravity_dir=(float(np.sin(beta)), 0.0, float(np.cos(beta))))


def tip_world(theta: Array, g: Gripper) -> Array:
    """(X, Z) of the right-hand fingertip in the world."""
    tips, _, _ = ch.points(theta, g.finger)
    R = jnp.asarray(finger_frame(g.base_angle))
    p = R @ tips[-1]
    return jnp.array([g.base_x + p[0], p[2]])


def required_force(g: Gripper) -> float:
    """F_req = object weight / (N_f μ) (Eq. 44; the paper's '= 0' there is a typo)."""
    return g.object_mass * blk.G / (g.n_fingers * g.friction)
