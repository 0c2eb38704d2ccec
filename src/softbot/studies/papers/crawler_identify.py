"""The spike crawler's prototype and its least-known input identified from stated facts
(Wang et al. 2021).

**The prototype.** Table 1 gives the robot of the article as 202 x 20 x 30 mm. With the 100 mm body
(Table 3), 100 + 2 L cos(theta) = 202 mm and L sin(theta) = 30 mm: L = 60 mm, theta = 30 deg
(103.9 + 100 = 203.9 mm and 30.0 mm; no other design of the 4 x 4 grid fits both within 10 %).
That is the robot driven at 240 Hz and 120 V, and the "fastest prototype" of the voltage study.

**Body thickness, identified.** The printed 0.2 mm body (Table 3) cannot carry the robot; the paper
states that the prototype is driven at its resonance, 240 Hz, where its speed peaks. softbot's
walking engine puts the speed peak of a hopping crawler at the free frame's second symmetric
elastic mode (the legs and beam bending in phase: 344 Hz at 2 mm; the feet-held mode is where the
stuck feet make a notch, not a peak). The thickness is the one that puts that free mode at 240 Hz
(``identified_thickness``: a root of the modal frequency in t, Brent's method; the frame's stiffness
grows as t^3 and its mass as t, so f ~ t and the root is unique). It is *identified* from one stated
fact, not fitted to a reported result; the speed peak of the engine is then checked against it.

**Damping, not identifiable from the threshold.** The second stated fact, no motion below 40 V, was
meant to fix the effective damping (resin loss, bond line, contact losses). In softbot's model it
cannot: below the threshold the feet stick, so the robot is the feet-held frame, whose first
symmetric mode at the identified thickness (165 Hz) lies *below* 240 Hz; the feet's horizontal
reaction is then near its quasi-static value whatever the damping, and the stance of 30 deg legs
already sits at its friction limit (it slid there under the robot's weight). Measured with the
engine at 1.4 mm and 240 Hz: the step per cycle at 30 V is 7.5 um with a loss factor of 0.04 and
5.0 um with 0.3 (and 36 / 17 um at 50 V), so no damping gives "no motion at 30 V"; the threshold
row says so. The loss factor stays the file's inferred 0.04 (glassy photopolymer, tan delta
0.02-0.06) and is varied in the sensitivity table (docs/piezo_crawler.md).
"""

from __future__ import annotations

import math
from typing import Any

import scipy.optimize as so

from softbot.analyses import gait
from softbot.robotfile.document import with_values
from softbot.studies.engines.memo import Memo, once
from softbot.studies.kinds.walk_answers import load
from softbot.studies.papers.examples import load_example

LEGS_MM = (40, 50, 60, 70)  # Table 3's grid (softbot.studies.papers.crawler_studies builds on this module)
ANGLES_DEG = (30, 45, 60, 75)
PROTOTYPE = (60, 30)  # mm, deg: Table 1's 202 x 20 x 30 mm
TABLE1_SIZE_MM = (202.0, 30.0)  # overall length and height
WORKING_HZ = 240.0  # the stated drive, at the prototype's resonance and speed peak
BODY_MM = 100.0
PEAK_MODE = 2  # the free frame's third elastic mode: its second symmetric one, where the speed peaks


def overall_size_mm(leg_mm: float, angle_deg: float) -> tuple[float, float]:
    a = math.radians(angle_deg)
    return BODY_MM + 2 * leg_mm * math.cos(a), leg_mm * math.sin(a)


def designs_fitting_table1(rel: float = 0.10) -> list[tuple[int, int]]:
    """The grid's designs whose overall length and height are both within ``rel`` of Table 1's."""
    out = []
    for L in LEGS_MM:
        for a in ANGLES_DEG:
            x, y = overall_size_mm(L, a)
            if abs(x / TABLE1_SIZE_MM[0] - 1) <= rel and abs(y / TABLE1_SIZE_MM[1] - 1) <= rel:
                out.append((L, a))
    return out


def _doc(leg_mm: float, angle_deg: float, **more: str) -> dict[str, Any]:
    return with_values(load_example("piezo_crawler.toml"),
                       {"leg_length": f"{leg_mm} mm", "leg_angle": f"{angle_deg} deg", **more})


def peak_mode_hz(thickness_mm: float) -> float:
    """The prototype's free-frame mode the speed peaks at, for a body ``thickness_mm`` thick."""
    L, a = PROTOTYPE
    p = gait.prepare(load(_doc(L, a, body_thickness=f"{thickness_mm} mm")))
    return float(gait.natural_frequencies_hz(p)[PEAK_MODE])


def identified_thickness(memo: Memo | None = None) -> float:
    """The body thickness [mm] that puts the prototype's peak mode at 240 Hz (to 1e-4 mm); kept in
    ``memo`` (softbot.studies.engines.memo) where one is given."""
    return once(memo, ("crawler identified_thickness", _example_key()),
                lambda: float(so.brentq(lambda t: peak_mode_hz(t) - WORKING_HZ, 1.0, 2.0, xtol=1e-4)))


def _example_key() -> str:
    """The example file's contents, the key of every result computed from it."""
    return repr(load_example("piezo_crawler.toml"))


def prototype_doc(memo: Memo | None = None, **more: str) -> dict[str, Any]:
    """The prototype (60 mm / 30 deg) with its identified body thickness."""
    L, a = PROTOTYPE
    return _doc(L, a, body_thickness=f"{identified_thickness(memo):.4f} mm", **more)
