"""Closed-form statics of the spike crawler's frame (Eqs. 4-5 of the paper, in a consistent form).

Geometry (symmetric about the beam centre x = 0): a horizontal beam of length ``L``; the patch's
moment pair ``+-M`` at ``x = -+l0`` bends it with curvature ``kappa = M / EI_c`` between the two
moments and not at all outside them (a free-free frame under a self-equilibrated load); at each end
a straight leg of length ``L1`` points down and outwards at ``theta`` below the horizontal. The
beam's end slope is ``phi = kappa l0``; the legs turn rigidly with it, so each foot moves, relative
to the beam centre,

    dx = L1 (cos(theta - phi) - cos theta) - s_b            (outwards)
    dz = w_end + L1 (sin theta - sin(theta - phi))          (upwards)

with the beam's end deflection ``w_end = kappa l0^2/2 + phi (L/2 - l0)`` and its second-order
end shortening ``s_b = integral_0^{L/2} w'^2/2 dx = kappa^2 l0^3/6 + phi^2 (L/2 - l0)/2``
(the paper's first two integrals of Eq. 4). To first order ``dx = L1 sin(theta) phi``: the leg term
of Eq. 4, which is why "the deformation caused by the legs is much larger than the bending".

Deviation from the paper: Eq. 5's deflection ``M x^3/(3 L_R) + ...`` has no origin in this load
case (there are no reaction forces on a free frame under a moment pair); the deflection above is the
exact Euler-Bernoulli one.

``foot_compliance`` gives, by Castigliano's theorem, the 2x2 compliance of one foot relative to the
beam centre (clamped there by symmetry) for bending and stretching of the beam half and the leg.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class FootStroke:
    half_stroke: float  # dx of one foot, outwards [m]
    lift: float  # dz of one foot relative to the beam centre [m]
    half_stroke_linear: float
    lift_linear: float
    end_slope: float  # phi [rad]
    beam_shortening: float  # s_b [m]
    leg_part: float  # L1 (cos(theta - phi) - cos theta) [m]
    method: str = "closed form (Euler-Bernoulli, rigid legs turning with the beam end)"


def foot_stroke(
    M: float, l0: float, EI_c: float, beam_length: float, leg_length: float, leg_angle: float
) -> FootStroke:
    L, L1, th = beam_length, leg_length, leg_angle
    kappa = M / EI_c
    phi = kappa * l0
    rest = L / 2 - l0
    w_end = kappa * l0**2 / 2 + phi * rest
    s_b = kappa**2 * l0**3 / 6 + phi**2 * rest / 2
    leg = L1 * (np.cos(th - phi) - np.cos(th))
    return FootStroke(
        half_stroke=float(leg - s_b),
        lift=float(w_end + L1 * (np.sin(th) - np.sin(th - phi))),
        half_stroke_linear=float(L1 * np.sin(th) * phi),
        lift_linear=float(w_end + L1 * np.cos(th) * phi),
        end_slope=float(phi),
        beam_shortening=float(s_b),
        leg_part=float(leg),
    )


def foot_compliance(
    beam_length: float, patch_length: float, leg_length: float, leg_angle: float,
    EI_beam: float, EI_patch: float, EA_beam: float, EA_patch: float, EI_leg: float, EA_leg: float,
) -> np.ndarray:
    """2x2 compliance [m/N] of the foot (x outwards, z up) relative to the clamped beam centre."""
    L, lp, L1, th = beam_length, min(patch_length, beam_length), leg_length, leg_angle
    foot = np.array([L / 2 + L1 * np.cos(th), -L1 * np.sin(th)])
    # straight pieces: (start, end, EI, EA)
    pieces = [
        (np.array([0.0, 0.0]), np.array([lp / 2, 0.0]), EI_patch, EA_patch),
        (np.array([lp / 2, 0.0]), np.array([L / 2, 0.0]), EI_beam, EA_beam),
        (np.array([L / 2, 0.0]), foot, EI_leg, EA_leg),
    ]
    gauss = (0.5 - 0.5 / np.sqrt(3.0), 0.5 + 0.5 / np.sqrt(3.0))  # exact for the quadratic integrands
    C = np.zeros((2, 2))
    for a, b, EI, EA in pieces:
        length = float(np.hypot(*(b - a)))
        if length == 0.0:
            continue
        t = (b - a) / length
        for s in gauss:
            r = a + s * (b - a)
            # bending moment and axial force at r due to unit foot forces Fx, Fz
            m = np.array([-(foot[1] - r[1]), foot[0] - r[0]])
            n = t.copy()
            C += 0.5 * length * (np.outer(m, m) / EI + np.outer(n, n) / EA)
    return C


def body_vertical_amplitude(k_y: float, mass: float, drive_amplitude: float, omega: float) -> float:
    """Eq. 7 in its consistent form: a body on legs of vertical stiffness ``k_y`` whose rest height the
    frame's bending moves by ``p sin(wt)`` (``m y'' = -k_y (y - y0)``) responds, undamped, as
    ``y = k_y p sin(wt) / (k_y - m w^2)``. The paper prints ``/(k_y + m w^2)`` (no resonance at all);
    from its own Eq. 6 the denominator is ``k_y - m w^2``."""
    return k_y * drive_amplitude / (k_y - mass * omega**2)
