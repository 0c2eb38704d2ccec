"""Identifying the building-block paper's unstated film parameters from what it states.

The paper never gives the film thickness t0 or the DE centroid offset h_c (nor the film width w0 or the
block mass). The one stated fact that constrains them is that the 84-design look-up table spans
"approximately from 3° to 30°" (Section 4) — at 0 V and no external load, the table's condition.

At 0 V the film acts on a block only through its force w0·t0·σ1(λ1)/λ1 times the lever h_c, with
λ1 = λpre1 − h_c θ/L0 (Eq. 12). So:

* the **stiffest** design (thickest, shortest rods, least stretch: ID 64) bends little and almost
  linearly, θ ≈ h_c·F·L/(E I): its 3° fixes mainly the film force, i.e. t0 (given w0);
* the **most compliant** one (thinnest, longest rods, most stretch: ID 21) bends until the film has lost
  most of its tension by shortening h_c·θ: its 30° fixes mainly h_c.

Two facts, two unknowns: an exactly determined fit (``calibrate`` with as many rows as parameters; no
standard error follows). w0 is not a third unknown: it follows from h_c and the stated cap geometry
(``dea_block.film_arc_width``). The block mass barely matters here (its weight has a lever of a few
mm against the film's); it stays the geometric estimate of 3 g and its effect is reported.

Which designs sit at the ends is itself a result of the parameters, so the fit is repeated with the
designs that are the ends at the fitted values until they no longer change.

The matches these values give (table min = 3°, max = 30°) are by construction and must never be
reported as a reproduction.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from softbot.errors import InputError
from softbot.models.designs import design
from softbot.studies.engines.calibrate import calibrate
from softbot.studies.engines.table import lookup_table
from softbot.studies.materials.measurements import Measurements

STATED_RANGE_DEG = (3.0, 30.0)  # paper, Section 4: "approximately from 3° to 30°"
IDENTIFIED = ("t0", "h_c")


@dataclass(frozen=True)
class Identification:
    values: dict[str, float]  # SI
    end_ids: tuple[int, int]  # designs at the lower and upper end of the range
    range_deg: tuple[float, float]  # the table's min and max at the identified values
    converged: bool
    message: str


def table_range(overrides: dict[str, float] | None = None) -> tuple[float, int, float, int]:
    """(min °, its ID, max °, its ID) of the 84-design table at 0 V, no load."""
    t = lookup_table(np.array([0.0]), np.array([0.0]), overrides)
    th = np.degrees(t.theta[:, 0, 0])
    if not np.all(np.isfinite(th)):
        bad = [int(i) for i in t.ids[~np.isfinite(th)]]
        raise InputError("identify", f"designs {bad} have no stable equilibrium at 0 V")
    i, j = int(np.argmin(th)), int(np.argmax(th))
    return float(th[i]), int(t.ids[i]), float(th[j]), int(t.ids[j])


def range_end_rows(ids: tuple[int, int], ends_deg: tuple[float, float]) -> Measurements:
    """Two 'measurements': the given designs at 0 V, no load, at the given angles."""
    d = np.array([design(i) for i in ids])
    return Measurements(D=d[:, 0], L=d[:, 1], lambda1=d[:, 2], voltage=np.zeros(2), load=np.zeros(2),
                        theta=np.radians(np.asarray(ends_deg, dtype=float)), extra={})


def identify(
    ends_deg: tuple[float, float] = STATED_RANGE_DEG,
    fixed: dict[str, float] | None = None,
    start: dict[str, float] | None = None,
    max_rounds: int = 4,
) -> Identification:
    """Solve t0 and h_c so that the table's smallest and largest initial angles are ``ends_deg``.

    ``fixed``: other block parameters held at given values (e.g. a block mass); ``start``: starting
    values of t0 and h_c (default: the current defaults).
    """
    lo, hi = (float(e) for e in ends_deg)
    if not 0 < lo < hi:
        raise InputError("range", f"need 0 < min < max, got {lo!r}, {hi!r} deg")
    fixed = dict(fixed or {})
    x = {**fixed, **(start or {})}
    _, i_lo, _, i_hi = table_range(x)
    msg = ""
    ok = False
    for _ in range(max_rounds):
        c = calibrate(range_end_rows((i_lo, i_hi), (lo, hi)), list(IDENTIFIED), {**fixed, **x})
        x = {**x, **c.fitted}
        mn, j_lo, mx, j_hi = table_range(x)
        msg = c.message
        if not c.converged:
            break
        if (j_lo, j_hi) == (i_lo, i_hi):
            ok = True
            break
        i_lo, i_hi = j_lo, j_hi  # other designs are the ends at these values: fit to them instead
    else:
        msg += f"; the end designs kept changing over {max_rounds} rounds"
    return Identification(values={k: x[k] for k in IDENTIFIED}, end_ids=(i_lo, i_hi), range_deg=(mn, mx),
                          converged=ok, message=msg)


def sensitivity(
    lows: tuple[float, ...] = (2.5, 3.0, 3.5), highs: tuple[float, ...] = (25.0, 27.0, 30.0, 33.0, 35.0),
    fixed: dict[str, float] | None = None,
) -> dict[tuple[float, float], Identification]:
    """The identification repeated over readings of "approximately 3°" and "approximately 30°"."""
    return {(lo, hi): identify((lo, hi), fixed) for lo in lows for hi in highs}
