"""Shapes of curved members, as graphs y(x) over a span, with arc length.

``sinusoidal arch`` is the bristle-robot paper's Eq. 1: with its foot at (x0, y0),

    y(x) = y0 + h · sin(π (x − x0) / l),   x0 ≤ x ≤ x0 + l

(the paper writes it centred, y = h sin(π/l (x + l/2)), foot at x = −l/2). ``parabolic arch`` is
y0 + 4h (x − x0)(x0 + l − x)/l². Arc length is integrated with a dense composite Simpson rule, and a
curved member is cut into straight elements of equal arc length.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

CURVE_KINDS = ("sinusoidal arch", "parabolic arch")


@dataclass(frozen=True)
class ArchCurve:
    kind: str
    x0: float
    y0: float
    span: float
    rise: float
    _table: tuple[np.ndarray, np.ndarray] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.kind not in CURVE_KINDS:
            raise ValueError(self.kind)
        # Dense arc-length table (2^14 Simpson panels): relative error far below 1e-10.
        x = np.linspace(self.x0, self.x0 + self.span, 2 * 8192 + 1)
        g = np.sqrt(1.0 + self.slope(x) ** 2)
        h = x[1] - x[0]
        s = np.zeros_like(x)
        # Simpson on each pair of panels, trapezoid-corrected for the odd points in between.
        pair = h / 3.0 * (g[:-2:2] + 4 * g[1:-1:2] + g[2::2])
        s[2::2] = np.cumsum(pair)
        s[1:-1:2] = s[:-2:2] + h / 12.0 * (5 * g[:-2:2] + 8 * g[1:-1:2] - g[2::2])
        object.__setattr__(self, "_table", (x, s))

    def y(self, x: np.ndarray | float) -> np.ndarray:
        t = (np.asarray(x, dtype=float) - self.x0) / self.span
        if self.kind == "sinusoidal arch":
            return self.y0 + self.rise * np.sin(np.pi * t)
        return self.y0 + 4.0 * self.rise * t * (1.0 - t)

    def slope(self, x: np.ndarray | float) -> np.ndarray:
        t = (np.asarray(x, dtype=float) - self.x0) / self.span
        if self.kind == "sinusoidal arch":
            return self.rise * np.pi / self.span * np.cos(np.pi * t)
        return 4.0 * self.rise / self.span * (1.0 - 2.0 * t)

    def tangent(self, x: float) -> np.ndarray:
        d = np.array([1.0, float(self.slope(x))])
        return d / np.linalg.norm(d)

    def contains(self, x: float, tol: float = 1e-9) -> bool:
        return self.x0 - tol * self.span <= x <= self.x0 + self.span * (1 + tol)

    def arc_length(self, x: np.ndarray | float) -> np.ndarray:
        """Arc length from the foot x0 to x."""
        xs, ss = self._table
        return np.interp(np.asarray(x, dtype=float), xs, ss)

    def x_at_arc(self, s: np.ndarray | float) -> np.ndarray:
        xs, ss = self._table
        return np.interp(np.asarray(s, dtype=float), ss, xs)

    @property
    def length(self) -> float:
        return float(self._table[1][-1])

    def points_between(self, xa: float, xb: float, n: int) -> np.ndarray:
        """n + 1 points from x = xa to x = xb at equal arc-length spacing, shape (n + 1, 2)."""
        s = np.linspace(float(self.arc_length(xa)), float(self.arc_length(xb)), n + 1)
        x = self.x_at_arc(s)
        x[0], x[-1] = xa, xb
        return np.column_stack([x, self.y(x)])
