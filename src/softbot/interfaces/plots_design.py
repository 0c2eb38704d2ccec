"""Plots of ``softbot design``: the k chain shapes against their targets, and the gripper candidates' margins."""

from __future__ import annotations

from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from softbot.interfaces.files import atomic_savefig  # noqa: E402
from softbot.interfaces.plots import centreline  # noqa: E402


def plot_chain_designs(path: str, r: Any) -> None:
    """x-z and y-z views: each design's verified centreline at each target, the targets as stars."""
    from softbot.components.dea_block import make_block
    from softbot.models.chain import make_chain

    fig, axes = plt.subplots(1, 2, figsize=(10, 4.6))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, d in enumerate(r.designs):
        chain = make_chain([make_block(b) for b in d.blocks], phi=d.phi)
        c = colours[k % len(colours)]
        label = ",".join(map(str, d.ids)) + f" ({d.error * 1e3:.3g} mm)"
        for j in range(len(r.targets)):
            pts = centreline(chain, d.theta[j])
            for ax, (a, b) in zip(axes, [(0, 2), (1, 2)], strict=True):
                ax.plot(pts[:, a] * 1e3, pts[:, b] * 1e3, color=c, label=label if j == 0 and a == 0 else None)
    for t in r.targets:
        for ax, (a, b) in zip(axes, [(0, 2), (1, 2)], strict=True):
            ax.plot(t.position[a] * 1e3, t.position[b] * 1e3, "k*", ms=12)
    for ax, lab in zip(axes, ["x (mm)", "y (mm)"], strict=True):
        ax.set_xlabel(lab)
        ax.set_ylabel("z (mm)")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle(f"design chain: top {len(r.designs)} ({r.search} search), targets as stars", fontsize=10)
    atomic_savefig(fig, path)
    plt.close(fig)


def plot_gripper_designs(path: str, r: Any) -> None:
    """Margin F_gr/F_req − 1 of each reported candidate at its voltage, with the asked margin."""
    fig, ax = plt.subplots(figsize=(7, 4))
    labels = [f"{','.join(map(str, d.ids))} x{d.n_fingers}\n{np.degrees(d.base_angle):.0f} deg, "
              f"{d.voltage / 1e3:.3g} kV" for d in r.designs]
    ax.bar(range(len(r.designs)), [100 * d.margin for d in r.designs])
    ax.axhline(100 * (r.safety - 1), color="k", ls="--", label="asked margin")
    ax.set_xticks(range(len(r.designs)), labels, fontsize=8)
    ax.set_ylabel("margin (%)")
    ax.legend(fontsize=8)
    fig.suptitle(f"design gripper: {r.object_mass * 1e3:g} g object", fontsize=10)
    atomic_savefig(fig, path)
    plt.close(fig)
