"""The bristle robot's appendix and pad layout, identified together with L_BD (Calabrese et al. 2019).

The paper shows the appendix D-B-A only in its Figs. 4 and 11. Two stated conditions fix it:

1. rollers at D and D' (with the DEA's 2k) give the FEM's f1 = 22.79 Hz (sec. 2.4.2), and
2. the robot standing on its pads moves as the paper's scheme says (sec. 2.4.1, Fig. 12: D moves
   horizontally, A-B and B-D rotate rigidly about D), so its on-pads fundamental equals the supported
   one.

For a rigid appendix a pad at horizontal distance d from D rises by d·δθ when the appendix turns by
δθ: a pad that stays on the ground keeps D horizontal only if d = 0, so condition 2 puts the pads'
centre P under D, and condition 1 then sets how far below D the appendix reaches (its inertia about
D). The unknowns are B's position (``L_BD`` and the angle ``phi_BD`` of B-D below the horizontal,
outwards from D) with A-B horizontal, running back inwards from B, the pad centred on it
(``pad_at`` = L_AB/2, the 9 mm steel pad on the 10 mm A-B). The mirror layout (B-D inwards under the
arch, A-B outwards) gives the same P and the same frequencies to 0.01 Hz: the conditions fix P and the
depth, not which way A-B points (docs/bristle_robot.md).

Everything here is a frame eigenvalue problem (softbot.analyses.modes) on the robot file with other
supports; the Jacobian is by finite differences (the loader is not differentiable), the residuals and
the sensitivities are reported.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from softbot.studies.papers.examples import load_example

TARGET_HZ = 22.79  # sec. 2.4.2, rollers at D and D'
TARGET_SIGMA_HZ = 0.005  # half a unit of its last digit
WALK_TABLES = ("actuators", "feet", "walk")


def base_doc() -> dict[str, Any]:
    return load_example("bristle_robot.toml")


def with_layout(doc: dict[str, Any], L_BD: float, phi_deg: float, pad_at: float | None = None) -> dict[str, Any]:
    """``doc`` with B-D of length ``L_BD`` [m] at ``phi_deg`` below the horizontal (and the pad centre
    ``pad_at`` [m] along A-B from B)."""
    d = copy.deepcopy(doc)
    d["parameters"]["L_BD"] = f"{1e3 * float(L_BD)!r} mm"
    d["parameters"]["phi_BD"] = f"{float(phi_deg)!r} deg"
    if pad_at is not None:
        d["parameters"]["pad_at"] = f"{1e3 * float(pad_at)!r} mm"
    return d


def _frame(doc: dict[str, Any], supports: list[dict[str, Any]] | None = None) -> Any:
    from softbot.robotfile.frame_robot import load as load_frame

    d = {k: v for k, v in copy.deepcopy(doc).items() if k not in WALK_TABLES}
    if supports is not None:
        d["supports"] = supports
    return load_frame(d)


def pad_nodes(doc: dict[str, Any]) -> tuple[str, str]:
    """The feet of the walking tables (the pads' contacts), one per side."""
    feet = [f["node"] for f in doc["feet"]]
    return feet[0], feet[1]


def pad_offset(doc: dict[str, Any]) -> float:
    """x_P - x_D [m] of the left half: the pad centre's horizontal position relative to D (> 0 inboard)."""
    fr = _frame(doc)
    p, _ = pad_nodes(doc)
    m = fr.model
    return float(m.xy[m.node_index(p), 0] - m.xy[m.node_index("D"), 0])


def _symmetric_f1(fr: Any) -> float:
    from softbot.analyses.modes import modes

    ms = modes(fr.model, n=4)
    sym = [f for f, s in zip(ms.frequencies_hz, ms.symmetry, strict=True) if s == "symmetric"]
    if not sym:
        raise RuntimeError("no symmetric mode among the first four")
    return float(sym[0])


def fundamentals(doc: dict[str, Any]) -> tuple[float, float]:
    """(rollers at D, D'; on the pads): the symmetric fundamental [Hz] with the paper's static scheme
    and with rollers at the pads' centres instead (the pads slide, F held in x by symmetry)."""
    p, p2 = pad_nodes(doc)
    on_pads = [{"node": p, "fix": ["y"]}, {"node": p2, "fix": ["y"]}, {"node": "F", "fix": ["x"]}]
    return _symmetric_f1(_frame(doc)), _symmetric_f1(_frame(doc, on_pads))


def residuals(doc: dict[str, Any]) -> np.ndarray:
    """[f_rollers - 22.79 Hz, (f_pads - f_rollers) / f_rollers]: both zero at the identified layout."""
    fr, fp = fundamentals(doc)
    return np.array([fr - TARGET_HZ, (fp - fr) / fr])


@dataclass(frozen=True)
class Layout:
    L_BD: float  # m
    phi_deg: float  # B-D below the horizontal, outwards from D
    pad_at: float  # m, pad centre along A-B from B
    pad_offset: float  # m, x_P - x_D (> 0 inboard)
    depth: float  # m, B below D
    f_rollers: float  # Hz
    f_pads: float  # Hz
    residuals: np.ndarray  # as ``residuals``
    jacobian: np.ndarray  # d residuals / d (L_BD [mm], phi [deg])
    condition: float
    stderr: np.ndarray  # (L_BD [m], phi [deg]) from the 0.005 Hz of 22.79 Hz
    iterations: int

    def to_json(self) -> dict[str, Any]:
        return {"L_BD_mm": 1e3 * self.L_BD, "phi_BD_deg": self.phi_deg, "pad_at_mm": 1e3 * self.pad_at,
                "pad_offset_mm": 1e3 * self.pad_offset, "depth_B_mm": 1e3 * self.depth,
                "f_rollers_hz": self.f_rollers, "f_pads_hz": self.f_pads, "residuals": self.residuals.tolist(),
                "jacobian": self.jacobian.tolist(), "condition": self.condition,
                "stderr": {"L_BD_mm": 1e3 * float(self.stderr[0]), "phi_BD_deg": float(self.stderr[1])},
                "iterations": self.iterations, "status": "identified"}


def _current(doc: dict[str, Any]) -> tuple[float, float, float]:
    from softbot.units import Q_

    par = doc["parameters"]
    return (float(Q_(par["L_BD"]).to("m").magnitude), float(Q_(par["phi_BD"]).to("deg").magnitude),
            float(Q_(par["pad_at"]).to("m").magnitude))


def _jacobian(doc: dict[str, Any], L: float, phi: float, r0: np.ndarray,
              h: tuple[float, float] = (0.05, 0.1)) -> np.ndarray:
    J = np.zeros((2, 2))
    J[:, 0] = (residuals(with_layout(doc, L + 1e-3 * h[0], phi)) - r0) / h[0]
    J[:, 1] = (residuals(with_layout(doc, L, phi + h[1])) - r0) / h[1]
    return J


def identify(doc: dict[str, Any] | None = None, start: tuple[float, float] | None = None, tol_hz: float = 1e-3,
             max_iter: int = 8) -> Layout:
    """Newton on (L_BD, phi_BD) for ``residuals`` = 0, from ``start`` (m, deg; default: the file's)."""
    doc = base_doc() if doc is None else doc
    L0, phi0, pad_at = _current(doc)
    L, phi = (L0, phi0) if start is None else start
    r = residuals(with_layout(doc, L, phi))
    J = _jacobian(doc, L, phi, r)
    it = 0
    while it < max_iter and (abs(r[0]) > tol_hz or abs(r[1]) * TARGET_HZ > tol_hz):
        step = np.linalg.solve(J, -r)
        L, phi = L + 1e-3 * float(step[0]), phi + float(step[1])
        r = residuals(with_layout(doc, L, phi))
        it += 1
        if it % 2 == 0:
            J = _jacobian(doc, L, phi, r)
    J = _jacobian(doc, L, phi, r)
    final = with_layout(doc, L, phi)
    fr, fp = fundamentals(final)
    # the stated 22.79 Hz moves by its sigma, the on-pads condition is exact: d(L, phi) = J^-1 (sigma, 0)
    dz = np.linalg.solve(J, np.array([TARGET_SIGMA_HZ, 0.0]))
    return Layout(
        L_BD=L, phi_deg=phi, pad_at=pad_at, pad_offset=pad_offset(final), depth=L * math.sin(math.radians(phi)),
        f_rollers=fr, f_pads=fp, residuals=r, jacobian=J, condition=float(np.linalg.cond(J)),
        stderr=np.array([1e-3 * abs(float(dz[0])), abs(float(dz[1]))]), iterations=it,
    )


def layout_at_offset(offset: float, doc: dict[str, Any] | None = None, tol_hz: float = 2e-3) -> dict[str, Any]:
    """The layout with the pad centre ``offset`` [m] from D (x_P - x_D, > 0 inboard) whose rollers-at-D
    fundamental is still 22.79 Hz (the depth of B re-identified by a secant on condition 1 alone):
    how the on-pads fundamental moves with the pad's position."""
    doc = base_doc() if doc is None else doc
    L0, phi0, pad_at = _current(doc)
    u = pad_at - offset  # B outboard of D
    v = L0 * math.sin(math.radians(phi0))  # B below D: start from the identified depth

    def f_of(v: float) -> tuple[float, dict[str, Any]]:
        d = with_layout(doc, math.hypot(u, v), math.degrees(math.atan2(v, u)))
        return fundamentals(d)[0] - TARGET_HZ, d

    r0, d0 = f_of(v)
    v1 = v * 1.05
    r1, d1 = f_of(v1)
    for _ in range(10):
        if abs(r1) <= tol_hz:
            break
        v, v1, r0 = v1, v1 - r1 * (v1 - v) / (r1 - r0), r1
        r1, d1 = f_of(v1)
    fr, fp = fundamentals(d1)
    return {"doc": d1, "pad_offset_m": offset, "depth_m": v1, "L_BD_m": math.hypot(u, v1),
            "phi_deg": math.degrees(math.atan2(v1, u)), "f_rollers_hz": fr, "f_pads_hz": fp}


def paper_equations_reading(doc: dict[str, Any] | None = None) -> dict[str, Any]:
    """The reading of Eqs. 10b/12b taken before (B-D along the arch's tangent at D, A-B outwards, the pad
    at A), with L_BD identified from 22.79 Hz alone: its pads stand outboard of D and the robot on them
    has a lower fundamental (condition 2 fails)."""
    from softbot.studies.engines import fit as fitting

    doc = copy.deepcopy(base_doc() if doc is None else doc)
    doc["nodes"]["B"] = {"from": "D", "length": "L_BD", "tangent_of": "arch", "sense": -1}
    doc["nodes"]["P"] = {"from": "B", "length": "L_AB", "angle": "180 deg"}  # the pad at A's place
    doc["nodes"]["A"] = {"from": "B", "length": "L_AB", "angle": "180 deg", "sense": 1}
    # A and P coincide: drop the member P-A and keep B-P as A-B
    doc["members"] = [m for m in doc["members"] if {m["from"], m["to"]} not in ({"P", "A"}, {"P2", "A2"})]
    for m in doc["members"]:
        if {m["from"], m["to"]} in ({"B", "P"}, {"B2", "P2"}):
            m["elements"] = 2
    doc["nodes"].pop("A")
    doc["nodes"].pop("A2")
    r = fitting.fit({k: v for k, v in doc.items() if k not in WALK_TABLES}, ["L_BD"],
                    [fitting.parse_target(f"f1={TARGET_HZ} Hz")])
    d = copy.deepcopy(doc)
    d["parameters"]["L_BD"] = f"{1e3 * r.fitted['L_BD']!r} mm"
    fr, fp = fundamentals(d)
    return {"doc": d, "L_BD_m": r.fitted["L_BD"], "pad_offset_m": pad_offset(d), "f_rollers_hz": fr, "f_pads_hz": fp}
