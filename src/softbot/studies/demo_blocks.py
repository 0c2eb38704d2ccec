"""Demo section: the modular DEA building blocks (Atia et al. 2024)."""

from __future__ import annotations

import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from softbot.analyses.bending import sweep_chain  # noqa: E402
from softbot.analyses.grasp import auto_base_x, grasp  # noqa: E402
from softbot.components import dea_block as blk  # noqa: E402
from softbot.interfaces.files import atomic_savefig, atomic_write_text  # noqa: E402
from softbot.models.chain import make_chain  # noqa: E402
from softbot.models.designs import (  # noqa: E402
    DESIGN_D,
    DESIGN_L,
    DESIGN_LAMBDA1,
    PAPER_CONFIGURATIONS,
    PAPER_LOADS_G,
    TABLE1_IDS,
    design,
)
from softbot.models.gripper import Gripper, make_finger  # noqa: E402
from softbot.studies.demo import Section  # noqa: E402
from softbot.studies.table import lookup_table  # noqa: E402

VOLTAGES = np.arange(0.0, 2.85e3, 100.0)
LOADS = np.array(PAPER_LOADS_G) * 1e-3 * blk.G


def _block(i: int) -> blk.BlockParams:
    D, L, lam = design(i)
    return blk.make_block({"D": D, "L": L, "lambda1": lam})


def run(out: Path) -> Section:
    from softbot.interfaces.cli.table import table_csv
    from softbot.interfaces.plots import centreline, plot_grasp

    sec = Section(title="Modular DEA building blocks (Atia et al. 2024)")
    t0 = time.perf_counter()
    table = lookup_table(VOLTAGES, np.concatenate([[0.0], LOADS]))
    t_table = time.perf_counter() - t0
    atomic_write_text(out / "blocks_table.csv", table_csv(table))

    # 1. look-up table at 0 V, no external load
    th0 = np.degrees(table.theta[:, 0, 0]).reshape(len(DESIGN_D), len(DESIGN_L), len(DESIGN_LAMBDA1))
    fig, axes = plt.subplots(1, len(DESIGN_D), figsize=(14, 3.4), sharey=True)
    for a, d, grid in zip(axes, DESIGN_D, th0, strict=True):
        im = a.imshow(grid, vmin=np.nanmin(th0), vmax=np.nanmax(th0), cmap="viridis", aspect="auto", origin="lower")
        for (i, j), v in np.ndenumerate(grid):
            id_ = 1 + DESIGN_D.index(d) * 21 + i * 7 + j
            a.text(j, i, f"{id_}\n{v:.1f}", ha="center", va="center", fontsize=6, color="w")
        a.set_xticks(range(len(DESIGN_LAMBDA1)), [f"{x:g}" for x in DESIGN_LAMBDA1])
        a.set_yticks(range(len(DESIGN_L)), [f"{x * 1e3:g}" for x in DESIGN_L])
        a.set_title(f"D = {d * 1e3:g} mm", fontsize=9)
        a.set_xlabel("lambda1")
    axes[0].set_ylabel("L (mm)")
    fig.colorbar(im, ax=axes, label="initial angle theta0 (deg)")
    fig.suptitle("Look-up table: ID and initial bending angle at 0 V, no external load", fontsize=10)
    atomic_savefig(fig, out / "blocks_table.png")
    plt.close(fig)
    sec.images.append(("blocks_table.png", "The 84-design look-up table (IDs as in the paper's Table 4)."))
    sec.paragraphs.append(
        f"All 84 designs x {len(VOLTAGES)} voltages x {len(LOADS) + 1} loads solved in {t_table * 1e3:.0f} ms "
        f"(first call includes compilation). Initial angles span {np.nanmin(th0):.1f}-{np.nanmax(th0):.1f} deg "
        "(the paper: approximately 3-30 deg; see docs/building_blocks.md for why the upper end differs). "
        "Full table: <a href='blocks_table.csv'>blocks_table.csv</a>."
    )

    # 2. angle vs voltage of the Table 1 IDs at the five loads
    fig, axes = plt.subplots(3, 3, figsize=(12, 9), sharex=True)
    for a, id_ in zip(axes.ravel(), TABLE1_IDS, strict=True):
        i = id_ - 1
        for j, g in enumerate(PAPER_LOADS_G):
            th = np.degrees(table.theta[i, :, j + 1])
            a.plot(VOLTAGES / 1e3, th, label=f"{g:g} g")
            bd = table.above_breakdown[i, :, j + 1]
            if bd.any():
                a.plot(VOLTAGES[bd] / 1e3, th[bd], "k:", lw=2.5, alpha=0.4)
        D, L, lam = design(id_)
        a.set_title(f"ID {id_}: D={D * 1e3:g} mm, L={L * 1e3:g} mm, lambda1={lam:g}", fontsize=8)
        a.grid(alpha=0.3)
    for a in axes[-1]:
        a.set_xlabel("voltage (kV)")
    for a in axes[:, 0]:
        a.set_ylabel("theta (deg)")
    axes[0, 0].legend(fontsize=7)
    fig.suptitle("Single blocks (Table 1 IDs) at the paper's loads; dotted: film field above breakdown", fontsize=10)
    atomic_savefig(fig, out / "blocks_table1.png")
    plt.close(fig)
    sec.images.append(("blocks_table1.png", "Bending angle vs voltage for the D-optimal IDs at 1, 3, 6, 11, 21 g."))

    # 3. the paper's configurations
    fig, axes = plt.subplots(2, 3, figsize=(13, 8))
    rows = []
    for col, ids in enumerate(PAPER_CONFIGURATIONS):
        chain = make_chain([_block(i) for i in ids])
        for j, g in enumerate(PAPER_LOADS_G):
            r = sweep_chain(chain, VOLTAGES, float(LOADS[j]))
            tot = np.degrees(np.sum(r.theta, axis=1))
            axes[1, col].plot(VOLTAGES / 1e3, tot, label=f"{g:g} g")
            if g == PAPER_LOADS_G[1]:
                for k in (0, len(VOLTAGES) - 1):
                    pts = centreline(chain, r.theta[k])
                    axes[0, col].plot(pts[:, 0] * 1e3, pts[:, 2] * 1e3, label=f"{VOLTAGES[k] / 1e3:g} kV, {g:g} g")
            rows.append([",".join(map(str, ids)), f"{g:g}", f"{tot[0]:.2f}", f"{tot[-1]:.2f}",
                         "yes" if r.valid.all() else "no"])
        axes[0, col].set_title(f"Conf {','.join(map(str, ids))}", fontsize=9)
        axes[0, col].set_aspect("equal", adjustable="datalim")
        axes[0, col].set_xlabel("x (mm)")
        axes[0, col].set_ylabel("z (mm)")
        axes[0, col].legend(fontsize=7)
        axes[1, col].set_xlabel("voltage (kV)")
        axes[1, col].set_ylabel("total bending angle (deg)")
        axes[1, col].legend(fontsize=7)
        for a in axes[:, col]:
            a.grid(alpha=0.3)
    atomic_savefig(fig, out / "blocks_configurations.png")
    plt.close(fig)
    sec.images.append(("blocks_configurations.png", "The paper's configurations: shapes and accumulated angle."))
    sec.tables.append((["configuration", "load g", "total deg @ 0 kV", "total deg @ 2.8 kV", "all stable"], rows))

    # 4. two-finger grasp of an 8 g object, fingers of two ID-36 blocks
    p36 = _block(36)
    beta = np.radians(45.0)
    finger = make_finger([p36, p36], beta)
    gripper = Gripper(finger=finger, n_fingers=2, base_angle=beta, base_x=auto_base_x(finger, beta, 2.8e3, 10e-3),
                object_half_width=10e-3, object_mass=8e-3, friction=0.5)
    res = grasp(gripper, np.arange(0.0, 2.85e3, 50.0))
    plot_grasp(str(out / "blocks_grasp.png"), gripper, res)
    sec.images.append(("blocks_grasp.png", "Two fingers of two ID-36 blocks grasping an 8 g, 20 mm object."))
    touch = "never" if res.touch_voltage is None else f"{res.touch_voltage / 1e3:.3g} kV"
    sec.paragraphs.append(
        f"Grasp: fingertips touch at {touch}; grasp force {res.grasp_force * 1e3:.1f} mN per finger at 2.8 kV "
        f"against F_req = {res.required_force * 1e3:.1f} mN (8 g, 2 fingers, mu = 0.5): "
        f"{'the grasp holds' if res.reaches_required else 'the grasp does NOT hold with these assumptions'}. "
        "Base gap, tilt and friction are not stated in the paper; softbot's choices are in docs/building_blocks.md."
    )
    return sec
