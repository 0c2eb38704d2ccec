"""Plots for people (matplotlib, Agg; files written atomically)."""

from __future__ import annotations

from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from softbot.interfaces.files import atomic_savefig  # noqa: E402


def plot_angle_vs_voltage(path: str, curves: list[tuple[str, Any]], title: str = "") -> None:
    """θ vs V for BendResults; the end of a branch (instability) is marked with an x."""
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for label, r in curves:
        th = np.degrees(r.theta) if r.theta.ndim == 1 else np.degrees(np.nansum(r.theta, axis=1))
        th = np.where(r.valid, th, np.nan)
        (line,) = ax.plot(r.voltage / 1e3, th, label=label)
        if np.any(r.above_breakdown if r.above_breakdown.ndim == 1 else r.above_breakdown.any(axis=1)):
            bd = r.above_breakdown if r.above_breakdown.ndim == 1 else r.above_breakdown.any(axis=1)
            ax.plot(r.voltage[bd] / 1e3, th[bd], ":", color=line.get_color(), lw=3, alpha=0.5)
        if r.instability_voltage is not None and np.any(r.valid):
            k = np.flatnonzero(r.valid)[-1]
            ax.plot([r.instability_voltage / 1e3], [th[k]], "x", color=line.get_color(), ms=9)
    ax.set_xlabel("voltage (kV)")
    ax.set_ylabel("bending angle (deg)" if curves and curves[0][1].theta.ndim == 1 else "total bending angle (deg)")
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3)
    if curves:
        ax.legend(fontsize=8)
    fig.text(0.01, 0.01, "dotted: film field above breakdown strength; x: equilibrium lost", fontsize=7, alpha=0.7)
    atomic_savefig(fig, path)
    plt.close(fig)


def plot_chain(path: str, chain: Any, r: Any, title: str = "", n_shapes: int = 4) -> None:
    """Chain centrelines at a few voltages (x-z and y-z views) and the total angle vs voltage."""
    import jax.numpy as jnp

    from softbot.models import chain as ch

    fig, axes = plt.subplots(1, 3, figsize=(13, 4.2))
    valid = np.flatnonzero(r.valid)
    picks = valid[np.linspace(0, len(valid) - 1, min(n_shapes, len(valid))).astype(int)] if len(valid) else []
    for k in picks:
        pts = centreline(chain, r.theta[k])
        for ax, (i, j) in zip(axes[:2], [(0, 2), (1, 2)], strict=True):
            ax.plot(pts[:, i] * 1e3, pts[:, j] * 1e3, label=f"{r.voltage[k] / 1e3:.2g} kV")
        tips, _, _ = ch.points(jnp.asarray(r.theta[k]), chain)
        axes[0].plot(np.asarray(tips)[:, 0] * 1e3, np.asarray(tips)[:, 2] * 1e3, "k.", ms=4)
    for ax, lab in zip(axes[:2], ["x (mm)", "y (mm)"], strict=True):
        ax.set_xlabel(lab)
        ax.set_ylabel("z (mm)")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    tot = np.degrees(np.sum(r.theta, axis=1))
    axes[2].plot(r.voltage / 1e3, np.where(r.valid, tot, np.nan))
    axes[2].set_xlabel("voltage (kV)")
    axes[2].set_ylabel("total bending angle (deg)")
    axes[2].grid(alpha=0.3)
    fig.suptitle(title, fontsize=10)
    atomic_savefig(fig, path)
    plt.close(fig)


def centreline(chain: Any, theta: np.ndarray, n: int = 20) -> np.ndarray:
    """Points along the chain's centreline (for drawing)."""
    import jax.numpy as jnp

    from softbot.models import chain as ch
    from softbot.models.kinematics import arc_point

    _, _, frames = ch.points(jnp.asarray(theta), chain)
    tips, _, _ = ch.points(jnp.asarray(theta), chain)
    lengths = ch.centreline_length(jnp.asarray(theta), chain.blocks)
    pts = [np.zeros(3)]
    start = np.zeros(3)
    for m in range(len(theta)):
        for s in np.linspace(0, 1, n)[1:]:
            local = arc_point(lengths[m], jnp.asarray(theta[m]), chain.phi[m], s)
            pts.append(start + np.asarray(frames[m]) @ np.asarray(local))
        start = np.asarray(tips[m])
    return np.array(pts)
