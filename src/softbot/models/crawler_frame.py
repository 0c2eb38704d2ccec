"""The crawler's frame as a finite-element model (``softbot.models.frame``): statics and resonances.

Nodes: centre ``C``, the moment points ``ML``/``MR`` at ``-+l0``, the patch ends ``PL``/``PR``, the beam
ends ``EL``/``ER`` and the feet ``FL``/``FR``. The patch-covered part of the beam is one equivalent
section with the composite bending and axial stiffness and the mass of resin plus ceramic; the legs
have the beam's section; each foot pad is a point mass. Used to cross-check the closed-form statics
(``softbot.models.crawler_statics``) and to give the frame's own resonances beside the lumped ones.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from softbot.components import piezo_patch as pp


@dataclass(frozen=True)
class FrameStroke:
    half_stroke: float  # foot x relative to the centre, outwards [m] (linear)
    lift: float  # foot y relative to the centre [m] (linear)
    end_slope: float  # rotation of the right beam end [rad]
    method: str


@dataclass(frozen=True)
class FrameModes:
    sliding_hz: np.ndarray  # symmetric modes, feet on the ground and free to slide
    held_hz: np.ndarray  # symmetric modes, feet held (stuck)
    working_hz: float  # the second symmetric sliding mode (the first: the body sinking on splaying legs)
    method: str


def available() -> bool:
    try:
        import softbot.models.frame  # noqa: F401
    except ImportError:
        return False
    return True


def _build(crawler: Any, elements: int, feet: str) -> tuple[Any, dict[str, str]]:
    from softbot.models.frame import FrameBuilder, Section

    spec = crawler.spec
    patch, beam = spec.patch, crawler.beam
    L, lp, L1, th = spec.beam_length, float(patch.length), spec.leg_length, spec.leg_angle
    EI_c, _ = pp.composite_section(patch, beam)
    E = float(beam.E)
    A_b = float(beam.width * beam.thickness)
    A_p = float(patch.width * patch.thickness)
    EA_c = E * A_b + float(patch.c11_E) * A_p
    mu_c = spec.body_density * A_b + float(patch.density) * A_p
    composite = Section(E=E, A=EA_c / E, I=float(EI_c) / E, rho=mu_c / (EA_c / E), nu=0.42, name="beam+patch")
    plain = Section.rectangle(width=spec.body_width, thickness=spec.body_thickness, E=E, nu=0.42,
                              rho=spec.body_density, name="beam")
    _, l0, _ = pp.equivalent_moment(patch, beam, max(spec.voltage, 1.0), 2 * np.pi * 240.0)
    l0 = float(l0)
    fb = FrameBuilder()
    fb.node("C", 0.0, 0.0)
    for side, s in (("L", -1.0), ("R", 1.0)):
        fb.node(f"M{side}", s * l0, 0.0)
        fb.node(f"P{side}", s * lp / 2, 0.0)
        fb.node(f"E{side}", s * L / 2, 0.0)
        fb.node(f"F{side}", s * (L / 2 + L1 * np.cos(th)), -L1 * np.sin(th))
        n1 = max(2, int(round(elements * l0 / (L / 2))))
        n2 = max(1, int(round(elements * (lp / 2 - l0) / (L / 2))))
        n3 = max(2, int(round(elements * (L - lp) / L)))
        fb.beam("C", f"M{side}", composite, elements=n1, name=f"patch-inner-{side}")
        fb.beam(f"M{side}", f"P{side}", composite, elements=n2, name=f"patch-outer-{side}")
        fb.beam(f"P{side}", f"E{side}", plain, elements=n3, name=f"beam-{side}")
        fb.beam(f"E{side}", f"F{side}", plain, elements=max(2, elements), name=f"leg-{side}")
        fb.mass(f"F{side}", spec.foot_mass)
        if feet == "held":
            fb.support(f"F{side}", "x", "y")
        elif feet == "sliding":
            fb.support(f"F{side}", "y")
    if feet == "free-centre":
        fb.support("C", "x", "y", "rotation")
    else:
        fb.symmetry(x=0.0, impose="symmetric")
    return fb.build(), {"centre": "C", "foot": "FR", "end": "ER", "moment_left": "ML", "moment_right": "MR"}


def frame_statics(crawler: Any, moment: float, elements: int = 16) -> FrameStroke:
    """Linear FEM foot displacement under the patch's moment pair (centre held: symmetric load)."""
    from softbot.analyses.harmonic import static

    model, n = _build(crawler, elements, "free-centre")
    f = model.load({(n["moment_right"], "rotation"): moment, (n["moment_left"], "rotation"): -moment})
    u = static(model, f).u
    return FrameStroke(
        half_stroke=float(model.value(u, n["foot"], "x") - model.value(u, n["centre"], "x")),
        lift=float(model.value(u, n["foot"], "y") - model.value(u, n["centre"], "y")),
        end_slope=float(model.value(u, n["end"], "rotation")),
        method="softbot.models.frame (linear FEM), softbot.analyses.harmonic.static",
    )


def frame_modes(crawler: Any, n: int = 4, elements: int = 16) -> FrameModes:
    """Symmetric modes of the frame with the feet on the ground (sliding) and held (stuck)."""
    from softbot.analyses.modes import modes

    sliding_model, names = _build(crawler, elements, "sliding")
    held_model, _ = _build(crawler, elements, "held")
    ms = modes(sliding_model, n=n)
    mh = modes(held_model, n=n)
    # The lowest symmetric mode with the feet sliding is the body sinking as the legs splay (slow,
    # large spread, little bending); the next one bends the frame and drives the feet: the working
    # mode, the counterpart of the lumped model's upper symmetric mode.
    f = np.asarray(ms.frequencies_hz)
    return FrameModes(
        sliding_hz=f,
        held_hz=np.asarray(mh.frequencies_hz),
        working_hz=float(f[1] if len(f) > 1 else f[0]),
        method=f"softbot.analyses.modes ({ms.method}), half model with symmetry imposed",
    )
