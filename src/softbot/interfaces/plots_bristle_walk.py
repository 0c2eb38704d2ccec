"""Plot of the bristle robot's walking speed against drive frequency beside Eq. 17's v = δx f."""

from __future__ import annotations

from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from softbot.interfaces.files import atomic_savefig  # noqa: E402


def plot_walk_speed(path: str, walking: dict[str, Any], eq17: dict[str, Any], measured: tuple[float, float],
                    modes_hz: dict[str, float], title: str = "") -> None:
    """``walking``: label -> a ``bristle_walk.speed_curve`` result; ``eq17``: label -> Locomotion;
    ``measured``: (Hz, m/s); ``modes_hz``: label -> a frequency drawn as a vertical line."""
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    for label, c in walking.items():
        ax.plot(c["freq_hz"], 1e3 * c["speed_m_s"], "o-", ms=3, label=label)
    for label, loc in eq17.items():
        ax.plot(loc.freq_hz, 1e3 * loc.speed_m_s, "--", lw=1, label=label)
    ax.plot([measured[0]], [1e3 * measured[1]], "k*", ms=12, label=f"measured peak ({measured[0]:g} Hz)")
    for (label, f), ls in zip(modes_hz.items(), (":", "-.", (0, (1, 3)), (0, (5, 5))), strict=False):
        ax.axvline(f, color="grey", ls=ls, lw=1, label=f"{label}: {f:.2f} Hz")
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_xlabel("drive frequency (Hz)")
    ax.set_ylabel("speed (mm/s)")
    if title:
        ax.set_title(title, fontsize=10)
    ax.legend(fontsize=6.5, ncol=2)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    atomic_savefig(fig, path)
    plt.close(fig)


def plot_layout_and_payload(path: str, pads: dict[str, Any], payload: dict[str, Any],
                            measured: tuple[float, float]) -> None:
    """Left: the on-pads fundamental, the walking peak and its speed against the pads' position x_P - x_D
    (softbot.studies.papers.bristle_walk.pad_position_study); right: the same against the payload
    (payload_study). Open markers: runs with a validity flag other than deflection_not_small."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2))
    for ax, d, x, xl in ((axes[0], pads, 1e3 * pads["pad_offset_m"], "pad centre x_P - x_D (mm, > 0 inboard)"),
                         (axes[1], payload, 1e3 * payload["payload_kg"], "payload at F (g)")):
        ax.plot(x, d["f_rollers_hz"], "k:", label="rollers at D (22.79 Hz kept)")
        ax.plot(x, d["f_pads_hz"], "s-", ms=4, label="on the pads: fundamental")
        ax.plot(x, d["peak_freq_hz"], "o--", ms=4, label="walking: speed peak")
        ax.set_xlabel(xl)
        ax.set_ylabel("frequency (Hz)")
        ax.grid(alpha=0.3)
        ax2 = ax.twinx()
        ax2.plot(x, 1e3 * d["peak_speed_m_s"], "^-", color="tab:red", ms=4, label="walking: peak speed")
        ax2.axhline(1e3 * measured[1], color="tab:red", lw=0.8, ls=":", label=f"measured {1e3 * measured[1]:g} mm/s")
        ax2.set_ylabel("peak speed (mm/s)", color="tab:red")
        h1, l1 = ax.get_legend_handles_labels()
        h2, l2 = ax2.get_legend_handles_labels()
        ax.legend(h1 + h2, l1 + l2, fontsize=6.5, loc="lower left")
    axes[0].axvline(0.0, color="grey", lw=0.8)
    axes[0].set_title("pad position (identified: 0, under D)", fontsize=9)
    axes[1].set_title("payload, pads under D (prediction)", fontsize=9)
    fig.suptitle("bristle robot on its pads (walking runs: outside the small-deflection envelope)", fontsize=9)
    fig.tight_layout()
    atomic_savefig(fig, path)
    plt.close(fig)


def plot_sensitivity(path: str, rows: list[dict[str, Any]], measured: tuple[float, float]) -> None:
    """Peak speed and peak frequency of each variant of softbot.studies.papers.bristle_inputs.sensitivity."""
    labels = [f"{r['input']}: {r['value']}" for r in rows]
    y = range(len(rows))
    fig, axes = plt.subplots(1, 2, figsize=(10, 0.32 * len(rows) + 1.5), sharey=True)
    axes[0].barh(list(y), [1e3 * r["peak_speed_m_s"] for r in rows], color="tab:blue")
    axes[0].axvline(1e3 * measured[1], color="k", ls=":", lw=1, label="measured")
    axes[0].axvline(1e3 * rows[0]["peak_speed_m_s"], color="tab:blue", ls="--", lw=0.8, label="file")
    axes[0].set_xlabel("peak speed (mm/s)")
    axes[1].barh(list(y), [r["peak_freq_hz"] for r in rows], color="tab:green")
    axes[1].axvline(measured[0], color="k", ls=":", lw=1, label="measured")
    axes[1].set_xlabel("speed peak (Hz)")
    axes[1].set_xlim(10, 32)
    axes[0].set_yticks(list(y))
    axes[0].set_yticklabels(labels, fontsize=7)
    axes[0].invert_yaxis()
    for ax in axes:
        ax.grid(alpha=0.3, axis="x")
        ax.legend(fontsize=7)
    fig.suptitle("bristle robot: what the walking numbers depend on (one inferred input at a time)", fontsize=9)
    fig.tight_layout()
    atomic_savefig(fig, path)
    plt.close(fig)
