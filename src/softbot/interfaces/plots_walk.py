"""Plots of gaits (matplotlib, Agg; files written atomically)."""

from __future__ import annotations

from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from softbot.interfaces.files import atomic_savefig  # noqa: E402
from softbot.interfaces.plots import flag_footer  # noqa: E402


def plot_trajectories(path: str, g: Any, title: str) -> None:
    """Foot and centre-of-mass positions (top) and foot heights (bottom) over the measured cycles."""
    tr = g.trajectories
    t = 1e3 * (np.asarray(tr["t"]) - tr["t"][0])
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7.5, 6), sharex=True)
    fx = np.asarray(tr["foot_x"])
    for j in range(fx.shape[1]):
        a1.plot(t, 1e6 * (fx[:, j] - fx[0, j]), label=f"foot {j + 1}")
    a1.plot(t, 1e6 * (np.asarray(tr["body_x"]) - tr["body_x"][0]), "k", lw=2, label="centre of mass")
    a1.set_ylabel("forward travel [um]")
    a1.legend(fontsize=8)
    a1.grid(alpha=0.3)
    fy = np.asarray(tr["foot_y"])
    for j in range(fy.shape[1]):
        a2.plot(t, 1e6 * fy[:, j], label=f"foot {j + 1} height")
    a2.set_xlabel("t [ms] (measured cycles)")
    a2.set_ylabel("height above ground [um]")
    a2.legend(fontsize=8)
    a2.grid(alpha=0.3)
    fig.suptitle(f"{title}\n{g.frequency_hz:.4g} Hz, {g.amplitude:.4g} {g.amplitude_unit}: {1e3 * g.speed:.3g} mm/s, "
                 f"{g.regime}", fontsize=10)
    fig.tight_layout()
    flag_footer(fig, g.flags)
    atomic_savefig(fig, path)
    plt.close(fig)


def plot_speed_frequency(path: str, curves: list[tuple[str, list[Any]]], title: str,
                         marks: list[tuple[float, str]] | None = None) -> None:
    """Speed against drive frequency, one line per label; jumping points marked."""
    fig, ax = plt.subplots(figsize=(7, 4.2))
    for label, gaits in curves:
        f = np.array([g.frequency_hz for g in gaits])
        v = np.array([1e3 * g.speed for g in gaits])
        (line,) = ax.plot(f, v, "-", label=label)
        jump = np.array([g.jumping for g in gaits])
        if np.any(jump):
            ax.plot(f[jump], v[jump], "^", color=line.get_color(), ms=5)
    for x, text in marks or []:
        ax.axvline(x, color="0.5", ls=":", lw=1)
        ax.text(x, ax.get_ylim()[1], text, rotation=90, va="top", ha="right", fontsize=7, color="0.4")
    ax.set_xlabel("drive frequency [Hz]")
    ax.set_ylabel("speed [mm/s]")
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.text(0.01, -0.01, "triangles: the robot jumps (flight higher than walk.jump_height)", fontsize=7, alpha=0.7,
             va="top")
    flag_footer(fig, {f.name: f for _, gaits in curves for g in gaits for f in g.flags}.values(), below=0.05)
    atomic_savefig(fig, path)
    plt.close(fig)
