"""A frame's static deflection held against the small-deflection assumption of its linear FEM
(``data/validity/frame.toml``): the largest nodal translation over the thinnest beam's depth, and the
largest rotation. Linear beam theory keeps neither membrane stretching (it matters once a deflection is
a fair part of the depth) nor the rotation's sin/cos (it matters past about 0.1 rad)."""

from __future__ import annotations

import numpy as np

from softbot import validity
from softbot.analyses.harmonic import static
from softbot.analyses.modes import MechanismError, weight_pattern
from softbot.models.frame import FrameModel
from softbot.results import Flag
from softbot.units import G


def deflection_flags(model: FrameModel, u: np.ndarray) -> tuple[Flag, ...]:
    """Flags of a static displacement ``u`` (all DOFs: x, y, rotation per node) of ``model``."""
    t = model.element_thickness
    beams = t[t > 0] if t is not None else np.zeros(0)
    u3 = np.asarray(u, dtype=float).reshape(-1, 3)
    values: dict[str, float] = {"rotation": float(np.max(np.abs(u3[:, 2]), initial=0.0))}
    if beams.size:
        values["deflection_ratio"] = float(validity.deflection_ratio(np.max(np.hypot(u3[:, 0], u3[:, 1])),
                                                                     float(np.min(beams))))
    return validity.check("frame", values)


def gravity_flags(model: FrameModel) -> tuple[Flag, ...]:
    """Flags of the frame's sag under its own weight and its payloads (every mass, g along -y): what
    the structure carries against small deflection. A frame that is not held (a mechanism) carries
    nothing statically, and gets no flag here."""
    try:
        u = static(model, G * weight_pattern(model)).u
    except MechanismError:
        return ()
    return deflection_flags(model, u)
