"""Actuators of a frame robot and the loads they put on the frame, in SI (the ``[[actuators]]`` table
of a robot file is read by ``softbot.robotfile.actuators``).

* ``piezo_patch``: a patch bonded on a straight member run between two nodes; the bond's shear
  resultant Q at ±l0 from the patch centre acts at the patch mid-plane (``softbot.components.piezo_patch``),
  so the frame receives a force pair and a moment pair, as consistent nodal loads of the elements the
  points lie on (``point_load``). A section with ``bonded_patch = "<name>"`` is the composite of the
  member and the patch (``bonded_section``).
* ``force_pair``: equal and opposite forces along the line of two nodes (a DEA between its clamps;
  its spring and dashpot are a ``[[springs]]`` entry), ``pair_vector``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from softbot.components import piezo_patch as pp
from softbot.errors import InputError
from softbot.models.frame import FrameModel, Section


def bonded_section(base: Section, width: float, thickness: float, patch: pp.PiezoPatch, name: str) -> Section:
    """The composite section of a rectangular member with the patch bonded on one face.

    EA and EI about the composite neutral axis, mass of both layers; the loss factor is the
    substrate's weighted by its share of the bending stiffness (the ceramic's own loss is small)."""
    beam = pp.BeamSection(E=base.E, width=width, thickness=thickness)
    EI_c, arm = (float(v) for v in pp.composite_section(patch, beam))
    Ab, Ap = width * thickness, float(patch.width * patch.thickness)
    # the ceramic's own share about the composite neutral axis (arm: patch mid-plane to that axis)
    EI_p = float(patch.Y) * (float(patch.width) * float(patch.thickness) ** 3 / 12.0 + Ap * arm**2)
    EI_b = EI_c - EI_p
    EA_c = base.E * Ab + float(patch.Y) * Ap
    mu = base.rho * Ab + float(patch.density) * Ap
    A = EA_c / base.E
    return Section(
        E=base.E, A=A, I=EI_c / base.E, rho=mu / A, nu=base.nu,
        loss_factor=base.loss_factor * EI_b / EI_c, name=name,
    )


def _line(model: FrameModel, a: str, b: str, where: str) -> tuple[np.ndarray, np.ndarray, float]:
    pa, pb = model.xy[model.node_index(a)], model.xy[model.node_index(b)]
    d = pb - pa
    L = float(np.linalg.norm(d))
    if not L > 0:
        raise InputError(where, "the two nodes coincide")
    return pa, d / L, L


def point_load(model: FrameModel, p: np.ndarray, axial: float, moment: float, direction: np.ndarray,
               where: str) -> np.ndarray:
    """Consistent nodal loads (all DOFs) of a force ``axial`` along ``direction`` and a moment at a
    point ``p`` that lies on a straight beam element: linear shape functions for the force,
    the derivatives of the Hermite functions for the moment (its virtual work is M·v'(p))."""
    xy, E = model.xy, model.elements
    a, b = xy[E[:, 0]], xy[E[:, 1]]
    d = b - a
    L = np.linalg.norm(d, axis=1)
    s = np.einsum("ij,ij->i", p[None, :] - a, d) / np.maximum(L**2, 1e-300)
    off = np.abs(d[:, 0] * (p[1] - a[:, 1]) - d[:, 1] * (p[0] - a[:, 0])) / np.maximum(L, 1e-300)
    scale = float(np.ptp(xy[:, 0]) + np.ptp(xy[:, 1])) or 1.0
    ok = (s >= -1e-12) & (s <= 1 + 1e-12) & (off <= 1e-9 * scale) & ~model.element_rigid
    if not np.any(ok):
        raise InputError(where, f"the load point ({p[0]:.6g}, {p[1]:.6g}) m lies on no beam element")
    e = int(np.flatnonzero(ok)[0])
    i, j = E[e]
    t = d[e] / L[e]
    n = np.array([-t[1], t[0]])
    xi, Le = float(np.clip(s[e], 0.0, 1.0)), float(L[e])
    f = np.zeros(model.n_dof)
    F = axial * np.asarray(direction, float)
    f[3 * i:3 * i + 2] += (1 - xi) * F
    f[3 * j:3 * j + 2] += xi * F
    dN = ((-6 * xi + 6 * xi**2) / Le, 1 - 4 * xi + 3 * xi**2, (6 * xi - 6 * xi**2) / Le, -2 * xi + 3 * xi**2)
    f[3 * i:3 * i + 2] += moment * dN[0] * n
    f[3 * i + 2] += moment * dN[1]
    f[3 * j:3 * j + 2] += moment * dN[2] * n
    f[3 * j + 2] += moment * dN[3]
    return f


def patch_load(model: FrameModel, a: str, b: str, patch: pp.PiezoPatch, substrate: Section, width: float,
               thickness: float, side: str, omega: float, where: str) -> np.ndarray:
    """Load vector (all DOFs) of the patch at 1 V: the bond's shear resultant Q at ±l0 from the
    patch centre, along the member line, at the patch mid-plane (arm to the composite neutral axis),
    so a force pair and a moment pair. Positive voltage with d31 < 0 contracts the patch."""
    pa, t, L = _line(model, a, b, where)
    pt = pp.PiezoPatch(
        length=L, width=patch.width, thickness=patch.thickness, density=patch.density, Y=patch.Y, d31=patch.d31,
        adhesive_shear_modulus=patch.adhesive_shear_modulus, adhesive_thickness=patch.adhesive_thickness,
    )
    beam = pp.BeamSection(E=substrate.E, width=width, thickness=thickness)
    Q, l0 = pp.shear_lag(pt, 1.0, omega)
    _, arm = pp.composite_section(pt, beam)
    Qs = float(Q) * math.copysign(1.0, float(pt.d31))  # signed: the force on the beam's +t end
    sgn = 1.0 if side == "top" else -1.0
    centre = pa + 0.5 * L * t
    f = np.zeros(model.n_dof)
    for s in (1.0, -1.0):
        F = s * Qs
        M = -sgn * float(arm) * F
        f += point_load(model, centre + s * float(l0) * t, F, M, t, where)
    return f


def pair_vector(m: Any, between: list[str], field: str) -> np.ndarray:
    """Unit pair vector g of nodes a, b: as a load, equal and opposite forces along a–b; as a
    measurement, g·u is the change of the distance a–b."""
    if len(between) != 2:
        raise InputError(field, "must name two nodes")
    a, b = (m.node_index(n) for n in between)
    e = m.xy[b] - m.xy[a]
    e = e / np.linalg.norm(e)
    g = np.zeros(m.n_dof)
    g[3 * a : 3 * a + 2] -= e
    g[3 * b : 3 * b + 2] += e
    return g
