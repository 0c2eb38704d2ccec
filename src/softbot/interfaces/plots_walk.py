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


def plot_crawler_sensitivity(path: str, rows: list[dict[str, Any]], stated: tuple[float, float, float]) -> None:
    """Peak speed, speed at the stated frequency and the speed peak's frequency of each variant of
    softbot.studies.papers.crawler_inputs.sensitivity; ``stated`` = (speed mm/s, frequency Hz, threshold V)."""
    labels = [f"{r['input']}: {r['value']}" for r in rows]
    y = list(range(len(rows)))
    fig, axes = plt.subplots(1, 3, figsize=(12, 0.34 * len(rows) + 1.6), sharey=True)
    axes[0].barh([k - 0.2 for k in y], [r["peak_speed_mm_s"] for r in rows], height=0.4, color="tab:blue",
                 label="at its peak")
    axes[0].barh([k + 0.2 for k in y], [r["speed_240_mm_s"] for r in rows], height=0.4, color="tab:orange",
                 label=f"at {stated[1]:g} Hz")
    axes[0].axvline(stated[0], color="k", ls=":", lw=1, label="paper")
    axes[0].set_xlabel("speed at 120 V (mm/s)")
    axes[1].barh(y, [r["peak_freq_hz"] for r in rows], color=["tab:red" if r["peak_at_edge"] else "tab:green"
                                                             for r in rows])
    axes[1].axvline(stated[1], color="k", ls=":", lw=1, label="paper (red: window edge)")
    axes[1].set_xlabel("speed peak (Hz)")
    axes[2].barh(y, [np.nan if r["threshold_v"] is None else r["threshold_v"] for r in rows], color="tab:purple")
    axes[2].axvline(stated[2], color="k", ls=":", lw=1, label="paper")
    axes[2].set_xlabel(f"threshold at {stated[1]:g} Hz (V)")
    axes[0].set_yticks(y)
    axes[0].set_yticklabels(labels, fontsize=7)
    axes[0].invert_yaxis()
    for ax in axes:
        ax.grid(alpha=0.3, axis="x")
        ax.legend(fontsize=7)
    fig.suptitle("piezo crawler (prototype 60 mm / 30 deg): what the headline numbers depend on "
                 "(one inferred input at a time)", fontsize=9)
    fig.tight_layout()
    atomic_savefig(fig, path)
    plt.close(fig)
