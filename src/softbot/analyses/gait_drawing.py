"""What a drawing of a gait needs: the frame's nodal motion along a trajectory, split into the rigid
forward travel and the motion a drawing magnifies."""

from __future__ import annotations

from typing import Any

import numpy as np

from softbot.analyses.gait_results import Gait
from softbot.analyses.gait_system import Prepared


def frame_motion(p: Prepared, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Nodal (x, y) displacements along a trajectory ``q`` (n_t, n), for drawing: ``(u_travel,
    u_motion)``, each (n_t, n_nodes, 2). ``u_travel`` is the centre of mass's forward travel from the
    stance (true scale, every node alike); ``u_motion`` is everything else relative to the stance
    (vibration, pitch, flight), the part a drawing magnifies: a foot on the ground has no vertical
    ``u_motion``, so it stays on the ground line at any magnification."""
    B = p.reduced.basis
    n_nodes = B.shape[0] // 3
    qq = np.asarray(q)
    u = (qq - p.q0[None, :]) @ B.T
    u = u.reshape(len(qq), n_nodes, 3)[:, :, :2]
    travel = (qq - p.q0[None, :]) @ p.com[0]
    u_t = np.zeros_like(u)
    u_t[:, :, 0] = travel[:, None]
    return u_t, u - u_t


def drawing(p: Prepared, g: Gait) -> dict[str, Any]:
    """What a drawing of gait ``g`` needs (a gait with trajectories): the frame's nodes and members,
    the times, the motion split by ``frame_motion``, the feet, their contact and the ground."""
    tr = g.trajectories or {}
    if "q" not in tr:
        raise ValueError("drawing a gait needs its trajectories (walk(..., trajectories=True))")
    u_travel, u_motion = frame_motion(p, tr["q"])
    r = p.robot
    return {"xy0": r.model.xy, "elements": r.model.elements, "t": tr["t"], "u_rigid": u_travel,
            "u_elastic": u_motion, "feet": r.foot_indices, "in_contact": tr["in_contact"], "ground_y": r.ground_y}
