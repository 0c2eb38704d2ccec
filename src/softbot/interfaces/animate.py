"""Animated GIF of a simulated gait (matplotlib Agg + Pillow; the file is written atomically).

Pure numpy/matplotlib: this module takes arrays, never models, and does not import JAX.
Drawn node positions are ``xy0 + u_rigid + magnify * u_elastic``: the rigid-body motion is shown
true to scale, only the elastic part is magnified.
"""

from __future__ import annotations

import dataclasses
import math
import os
import tempfile
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.animation import FuncAnimation, PillowWriter  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402

from softbot.errors import InputError  # noqa: E402
from softbot.interfaces.files import _umask  # noqa: E402

#: the automatic magnification makes the largest elastic displacement this fraction of the frame size
AUTO_FRACTION = 0.08
#: ground tick spacing [m] (finer only when the view is too narrow to show two of them)
TICK_SPACING = 5e-3
DPI = 80
_AX_WIDTH_IN = 5.8  # drawing area width [in]; 464 px at DPI
_MIN_AX_WIDTH_IN = 4.4
_MAX_AX_HEIGHT_IN = 4.6
_MIN_AX_HEIGHT_IN = 1.8
_TOP_BAND_IN = 0.62  # labels live above the drawing, never over it
_BOTTOM_IN = 0.05
_BELOW_GROUND_IN = 0.34  # ground ticks and their labels
_TICK_IN = 0.07


def auto_magnify(xy0: np.ndarray, u_elastic: np.ndarray) -> float:
    """Magnification for which the largest elastic nodal displacement is ~8 % of the frame size.

    Frame size: the larger side of the undeformed frame's bounding box. The factor is rounded to
    two significant figures so that the label reads well; 1.0 when there is no elastic motion.
    """
    xy0 = np.asarray(xy0, dtype=float)
    u = np.asarray(u_elastic, dtype=float)
    size = float(np.max(np.ptp(xy0, axis=0))) if xy0.size else 0.0
    umax = float(np.max(np.linalg.norm(u, axis=-1))) if u.size else 0.0
    if size <= 0.0 or umax <= 0.0:
        return 1.0
    return _round_sig(AUTO_FRACTION * size / umax, 2)


def gait_gif(
    path: str,
    *,
    xy0: np.ndarray,
    elements: np.ndarray,
    t: np.ndarray,
    u_rigid: np.ndarray,
    u_elastic: np.ndarray,
    feet: list[int],
    in_contact: np.ndarray,
    magnify: float | None = None,
    ground_y: float = 0.0,
    title: str = "",
    fps: int = 20,
    max_frames: int = 120,
    follow: bool = True,
) -> dict:
    """Write an animated GIF of a gait; returns ``{"frames": n, "magnify": factor, "path": path}``.

    xy0 (n_nodes, 2) undeformed node coordinates [m], y up; elements (n_el, 2) node index pairs;
    t (n_t,) times [s]; u_rigid and u_elastic (n_t, n_nodes, 2) the rigid-body and elastic parts of
    the nodal displacement [m]; feet node indices (markers: filled in contact, open in flight);
    in_contact (n_t, len(feet)) bool. ``magnify=None`` picks :func:`auto_magnify`. Longer series are
    subsampled evenly to ``max_frames``. With ``follow`` the view moves with the body's rigid x
    motion; the ground ticks (every 5 mm) and the travel label show the progress.
    """
    xy0, elements, t, u_rigid, u_elastic, feet_a, contact = _checked(
        xy0, elements, t, u_rigid, u_elastic, feet, in_contact
    )
    if magnify is None:
        magnify = auto_magnify(xy0, u_elastic)
    elif not (math.isfinite(float(magnify)) and float(magnify) > 0):
        raise InputError("magnify", f"must be a positive number or None (automatic), got {magnify!r}")
    magnify = float(magnify)
    if isinstance(fps, bool) or not isinstance(fps, int | np.integer) or fps < 1:
        raise InputError("fps", f"must be a positive integer, got {fps!r}")
    if isinstance(max_frames, bool) or not isinstance(max_frames, int | np.integer) or max_frames < 1:
        raise InputError("max_frames", f"must be a positive integer, got {max_frames!r}")
    if not math.isfinite(float(ground_y)):
        raise InputError("ground_y", f"must be finite, got {ground_y!r}")
    ground_y = float(ground_y)

    n_t = t.shape[0]
    idx = np.linspace(0, n_t - 1, max_frames).round().astype(int) if n_t > max_frames else np.arange(n_t)
    t, u_rigid, u_elastic, contact = t[idx], u_rigid[idx], u_elastic[idx], contact[idx]
    drawn = xy0[None] + u_rigid + magnify * u_elastic  # (n_f, n_nodes, 2)
    ghost = xy0[None] + u_rigid
    body_x = u_rigid[:, :, 0].mean(axis=1)  # the body's rigid x displacement per frame
    travel = body_x - body_x[0]

    target = Path(path)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".gif")
        os.close(fd)
    except OSError as e:
        raise InputError("--animate", f"cannot write {path}: {e.strerror or e}") from None
    fig = None
    try:
        fig, anim = _animation(
            drawn, ghost, elements, feet_a, contact, t, travel, body_x, xy0, magnify, ground_y, title, fps, follow
        )
        anim.save(tmp, writer=PillowWriter(fps=int(fps)), dpi=DPI)
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; results are for everyone to read
        os.replace(tmp, target)
    except OSError as e:
        raise InputError("--animate", f"cannot write {path}: {e.strerror or e}") from None
    finally:
        if fig is not None:
            plt.close(fig)
        if os.path.exists(tmp):
            os.unlink(tmp)
    return {"frames": int(len(idx)), "magnify": magnify, "path": str(path)}


def _checked(
    xy0: Any, elements: Any, t: Any, u_rigid: Any, u_elastic: Any, feet: Any, in_contact: Any
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    xy0 = _finite("xy0", xy0)
    if xy0.ndim != 2 or xy0.shape[1] != 2 or xy0.shape[0] < 1:
        raise InputError("xy0", f"must have shape (n_nodes, 2), got {xy0.shape}")
    n = xy0.shape[0]
    el = np.asarray(elements)
    if el.size == 0:
        el = el.reshape(0, 2)
    if el.ndim != 2 or el.shape[1] != 2:
        raise InputError("elements", f"must have shape (n_el, 2), got {el.shape}")
    whole = np.issubdtype(el.dtype, np.floating) and bool(np.all(np.isfinite(el) & (el == np.round(el))))
    if not (np.issubdtype(el.dtype, np.integer) or whole):
        raise InputError("elements", "must hold integer node indices")
    el = el.astype(int)
    if el.size and (el.min() < 0 or el.max() >= n):
        raise InputError("elements", f"node indices must lie in 0..{n - 1}")
    t = _finite("t", t)
    if t.ndim != 1 or t.shape[0] < 1:
        raise InputError("t", f"must have shape (n_t,) with n_t >= 1, got {t.shape}")
    n_t = t.shape[0]
    u = {}
    for name, a in (("u_rigid", u_rigid), ("u_elastic", u_elastic)):
        u[name] = _finite(name, a)
        if u[name].shape != (n_t, n, 2):
            raise InputError(name, f"must have shape (n_t, n_nodes, 2) = {(n_t, n, 2)}, got {u[name].shape}")
    f = np.asarray(list(feet))
    if f.size == 0:
        f = f.astype(int)
    if f.ndim != 1 or not np.issubdtype(f.dtype, np.integer):
        raise InputError("feet", "must be a list of node indices")
    if f.size and (f.min() < 0 or f.max() >= n):
        raise InputError("feet", f"node indices must lie in 0..{n - 1}")
    c = np.asarray(in_contact)
    if c.size == 0 and f.size == 0:
        c = c.reshape(n_t, 0)
    if c.shape != (n_t, f.size):
        raise InputError("in_contact", f"must have shape (n_t, len(feet)) = {(n_t, f.size)}, got {c.shape}")
    if not (c.dtype == bool or np.all((c == 0) | (c == 1))):
        raise InputError("in_contact", "must be bool (True: foot in contact)")
    return xy0, el, t, u["u_rigid"], u["u_elastic"], f, c.astype(bool)


def _finite(name: str, a: Any) -> np.ndarray:
    try:
        arr = np.asarray(a, dtype=float)
    except (TypeError, ValueError):
        raise InputError(name, "must be a numeric array") from None
    if not np.all(np.isfinite(arr)):
        raise InputError(name, "must be finite (no NaN or inf)")
    return arr


@dataclasses.dataclass(frozen=True)
class _View:
    """The one view of a whole animation (metres; in the body's frame when following) and the figure's
    size in inches that shows it with equal axes."""

    x_lo: float
    x_hi: float
    y_bottom: float
    y_hi: float
    per_in: float  # metres per inch
    ax_w: float
    ax_h: float
    fig_w: float
    fig_h: float

    @property
    def width(self) -> float:
        return self.x_hi - self.x_lo


def _view(drawn: np.ndarray, ghost: np.ndarray, xy0: np.ndarray, shift: np.ndarray, ground_y: float) -> _View:
    """Equal axes, the drawing area sized to the data; labels above, ticks below."""
    rel_x = np.concatenate([drawn[:, :, 0], ghost[:, :, 0]], axis=1) - shift[:, None]
    x_lo, x_hi = float(rel_x.min()), float(rel_x.max())
    y_hi = float(max(drawn[:, :, 1].max(), ghost[:, :, 1].max()))
    y_lo = float(min(drawn[:, :, 1].min(), ghost[:, :, 1].min(), ground_y))
    span = max(x_hi - x_lo, y_hi - y_lo, float(np.max(np.ptp(xy0, axis=0))), 1e-6)
    pad = 0.08 * span
    x_lo, x_hi, y_hi = x_lo - pad, x_hi + pad, y_hi + pad
    view_w = x_hi - x_lo
    ax_w = _AX_WIDTH_IN
    per_in = view_w / ax_w
    body_h = (y_hi - min(y_lo, ground_y)) / per_in
    if body_h + _BELOW_GROUND_IN > _MAX_AX_HEIGHT_IN:  # tall: narrow the figure instead
        per_in = (y_hi - min(y_lo, ground_y)) / (_MAX_AX_HEIGHT_IN - _BELOW_GROUND_IN)
        ax_w = view_w / per_in
        body_h = _MAX_AX_HEIGHT_IN - _BELOW_GROUND_IN
        if ax_w < _MIN_AX_WIDTH_IN:  # but not so narrow that the labels collide: widen the view
            extra = (_MIN_AX_WIDTH_IN - ax_w) * per_in / 2
            x_lo, x_hi, ax_w = x_lo - extra, x_hi + extra, _MIN_AX_WIDTH_IN
    if body_h + _BELOW_GROUND_IN < _MIN_AX_HEIGHT_IN:  # flat: more sky
        y_hi += (_MIN_AX_HEIGHT_IN - _BELOW_GROUND_IN - body_h) * per_in
        body_h = _MIN_AX_HEIGHT_IN - _BELOW_GROUND_IN
    ax_h = body_h + _BELOW_GROUND_IN
    return _View(x_lo=x_lo, x_hi=x_hi, y_bottom=min(y_lo, ground_y) - _BELOW_GROUND_IN * per_in, y_hi=y_hi,
                 per_in=per_in, ax_w=ax_w, ax_h=ax_h, fig_w=ax_w + 0.3, fig_h=ax_h + _TOP_BAND_IN + _BOTTOM_IN)


def _ground(ax: Any, v: _View, shift: np.ndarray, ground_y: float) -> None:
    """A line, a light band below it, ticks (and a few mm labels) fixed to the ground."""
    reach_lo = v.x_lo + float(shift.min())  # everything any frame shows
    reach_hi = v.x_hi + float(shift.max())
    spacing = _tick_spacing(v.width, reach_hi - reach_lo)
    k0, k1 = math.floor(reach_lo / spacing) - 1, math.ceil(reach_hi / spacing) + 1
    ticks = np.arange(k0, k1 + 1) * spacing
    ax.axhspan(v.y_bottom, ground_y, color="0.93", zorder=0, lw=0)
    ax.axhline(ground_y, color="0.35", lw=1.2, zorder=1)
    tick_len = _TICK_IN * v.per_in
    ax.add_collection(
        LineCollection([((x, ground_y), (x, ground_y - tick_len)) for x in ticks], colors="0.35", lw=0.8, zorder=1)
    )
    label_every = max(1, math.ceil(v.width / spacing / 7))
    for k, x in zip(range(k0, k1 + 1), ticks, strict=True):
        if k % label_every == 0:
            ax.text(x, ground_y - 1.4 * tick_len, f"{x * 1e3:g}", ha="center", va="top", fontsize=7,
                    color="0.45", clip_on=True)
    ax.text(1.0, 0.0, "ground (mm)", transform=ax.transAxes, ha="right", va="bottom", fontsize=6.5, color="0.55")


def _band(fig: Any, v: _View, magnify: float, title: str) -> tuple[Any, Any]:
    """The labels in the band above the drawing; the time's and the travel's texts, which change."""
    top = 1 - 0.06 / v.fig_h
    left, right = 0.15 / v.fig_w, 1 - 0.15 / v.fig_w
    line2 = top - 0.26 / v.fig_h
    time_txt = fig.text(left, top, "", ha="left", va="top", fontsize=10, family="monospace")
    fig.text(right, top, f"deformation \u00d7 {magnify:g}", ha="right", va="top", fontsize=9, color="0.3")
    if title:
        fig.text(0.5, top, title, ha="center", va="top", fontsize=10, weight="bold")
    travel_txt = fig.text(left, line2, "", ha="left", va="top", fontsize=9, color="tab:red")
    legend = "\u25cf contact  \u25cb flight" + ("   grey: undeformed" if magnify != 1.0 else "")
    fig.text(right, line2, legend, ha="right", va="top", fontsize=8, color="0.4")
    return time_txt, travel_txt


def _animation(
    drawn: np.ndarray,
    ghost: np.ndarray,
    elements: np.ndarray,
    feet: np.ndarray,
    contact: np.ndarray,
    t: np.ndarray,
    travel: np.ndarray,
    body_x: np.ndarray,
    xy0: np.ndarray,
    magnify: float,
    ground_y: float,
    title: str,
    fps: int,
    follow: bool,
) -> tuple[Any, FuncAnimation]:
    n_f = drawn.shape[0]
    shift = body_x if follow else np.zeros(n_f)
    v = _view(drawn, ghost, xy0, shift, ground_y)
    fig = plt.figure(figsize=(v.fig_w, v.fig_h), dpi=DPI)
    ax = fig.add_axes((0.15 / v.fig_w, _BOTTOM_IN / v.fig_h, v.ax_w / v.fig_w, v.ax_h / v.fig_h))
    ax.set_aspect("equal", adjustable="box")
    ax.set_axis_off()
    ax.set_ylim(v.y_bottom, v.y_hi)
    _ground(ax, v, shift, ground_y)

    # Travel trail on the ground: from the start to the body's current position.
    (trail,) = ax.plot([], [], color="tab:red", lw=3, alpha=0.6, solid_capstyle="butt", zorder=2)
    ax.plot([body_x[0] + float(xy0[:, 0].mean())], [ground_y], marker="|", color="tab:red", ms=9, mew=1.5, zorder=2)

    ghost_lines = LineCollection([], colors="0.75", lw=1.0, zorder=3)
    members = LineCollection([], colors="0.1", lw=2.2, zorder=4, capstyle="round")
    ax.add_collection(ghost_lines)
    ax.add_collection(members)
    foot_marks = [ax.plot([], [], "o", ms=8, mew=1.6, color="tab:blue", zorder=5)[0] for _ in feet]
    time_txt, travel_txt = _band(fig, v, magnify, title)

    steps = np.diff(t)[np.diff(t) > 0]
    dt_ms = float(steps.min()) * 1e3 if steps.size else 1.0
    t_dec = int(min(4, max(1, math.ceil(-math.log10(dt_ms) - 1e-9))))  # enough digits to tell frames apart
    tr_scale = float(np.max(np.abs(travel))) * 1e3
    tr_dec = 3 if tr_scale < 10 else 2 if tr_scale < 100 else 1
    x_mid = float(xy0[:, 0].mean())

    def draw(k: int) -> list[Any]:
        members.set_segments(drawn[k][elements])  # (n_el, 2, 2)
        ghost_lines.set_segments(ghost[k][elements] if magnify != 1.0 else [])
        for j, (node, mark) in enumerate(zip(feet, foot_marks, strict=True)):
            mark.set_data([drawn[k, node, 0]], [drawn[k, node, 1]])
            mark.set_markerfacecolor("tab:blue" if contact[k, j] else "white")
        trail.set_data([x_mid + body_x[0], x_mid + body_x[k]], [ground_y, ground_y])
        ax.set_xlim(v.x_lo + shift[k], v.x_hi + shift[k])
        time_txt.set_text(f"t = {t[k] * 1e3:.{t_dec}f} ms")
        travel_txt.set_text(f"travel {travel[k] * 1e3:.{tr_dec}f} mm")
        return [members, ghost_lines, trail, time_txt, travel_txt, *foot_marks]

    anim = FuncAnimation(fig, draw, frames=n_f, init_func=lambda: draw(0), interval=1000 / fps, blit=False,
                         repeat=False, cache_frame_data=False)
    return fig, anim


def _tick_spacing(view_w: float, reach: float) -> float:
    """5 mm, unless the view is narrower than two ticks (then 2, 1, 0.5 mm, ...) or the walk very long."""
    spacing = TICK_SPACING
    ladder = [2e-3, 1e-3, 5e-4, 2e-4, 1e-4, 5e-5, 2e-5, 1e-5, 5e-6, 2e-6, 1e-6]
    for finer in ladder:
        if view_w >= 2 * spacing:
            break
        spacing = finer
    while reach / spacing > 4000:  # bounded work for very long walks
        spacing *= 10
    return spacing


def _round_sig(x: float, digits: int) -> float:
    if x == 0 or not math.isfinite(x):
        return x
    return round(x, digits - 1 - math.floor(math.log10(abs(x))))
