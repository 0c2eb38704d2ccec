"""Report section: the modular DEA building blocks (Atia et al. 2024); the numbers come from
``softbot.studies.papers.block_checks.report_numbers``."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from softbot.interfaces.files import atomic_savefig  # noqa: E402
from softbot.interfaces.plots import centreline, plot_grasp  # noqa: E402
from softbot.interfaces.report.section import Section  # noqa: E402
from softbot.interfaces.writers import write_table_csv  # noqa: E402
from softbot.models.designs import (  # noqa: E402
    DESIGN_D,
    DESIGN_L,
    DESIGN_LAMBDA1,
    PAPER_LOADS_G,
    TABLE1_IDS,
    design,
)
from softbot.studies.papers.block_checks import REPORT_VOLTAGES as VOLTAGES  # noqa: E402
from softbot.studies.papers.block_checks import TABLE2_LOADS as LOADS  # noqa: E402
from softbot.studies.papers.block_checks import report_numbers  # noqa: E402


def run(out: Path) -> Section:
    sec = Section(title="Modular DEA building blocks (Atia et al. 2024)")
    nums = report_numbers()
    write_table_csv(nums.table, out / "blocks_table.csv")
    th0 = _lookup_table(sec, out, nums.table, nums.table_seconds)
    _table1_ids(sec, out, nums.table)
    _configurations(sec, out, nums.configurations)
    _grasp(sec, out, nums.grasp, nums.gripper, th0)
    return sec


def _lookup_table(sec: Section, out: Path, table: Any, t_table: float) -> np.ndarray:
    """The look-up table at 0 V, no external load; its initial angles (deg), by D, L and lambda1."""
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
        f"(first call includes compilation). Initial angles span {np.nanmin(th0):.2f}-{np.nanmax(th0):.2f} deg, "
        "the paper's 'approximately from 3 to 30 deg' by construction: the unstated film thickness t0 and "
        "centroid offset h_c were identified from those two ends (docs/building_blocks.md). "
        "Full table: <a href='blocks_table.csv'>blocks_table.csv</a>."
    )
    return th0


def _table1_ids(sec: Section, out: Path, table: Any) -> None:
    """Angle against voltage of the Table 1 IDs at the five loads."""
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


def _configurations(sec: Section, out: Path, configurations: Any) -> None:
    """The paper's configurations: shapes and accumulated angle."""
    fig, axes = plt.subplots(2, 3, figsize=(13, 8))
    rows = []
    for col, (ids, chain, sweeps) in enumerate(configurations):
        for g, r in zip(PAPER_LOADS_G, sweeps, strict=True):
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


def _grasp(sec: Section, out: Path, gv: Any, gripper: Any, th0: np.ndarray) -> None:
    """The two-finger grasp of an 8 g object, fingers of two ID-36 blocks (studies/papers/gripper_check.py),
    and the stated facts it rests on beside the table's two ends."""
    res = gv.result
    plot_grasp(str(out / "blocks_grasp.png"), gripper, res)
    sec.images.append(("blocks_grasp.png", "Two fingers of two ID-36 blocks grasping an 8 g, 20 mm object."))
    betas, forces = gv.base_angle_scan
    fig, a = plt.subplots(figsize=(5.5, 3.4))
    a.plot(np.degrees(betas), forces * 1e3, "o-", label="grasp force per finger at 2.8 kV (auto base gap)")
    a.axhline(gv.required_force * 1e3, color="k", ls="--", label="F_req = m g / (N_f mu), mu = 0.5")
    a.set_xlabel("base tilt beta (deg)")
    a.set_ylabel("force (mN)")
    a.grid(alpha=0.3)
    a.legend(fontsize=7)
    atomic_savefig(fig, out / "blocks_grasp_tilt.png")
    plt.close(fig)
    sec.images.append(("blocks_grasp_tilt.png", "Grasp force against the unstated base tilt (face at mid-stroke)."))
    touch = "never" if res.touch_voltage is None else f"{res.touch_voltage / 1e3:.3g} kV"
    sec.paragraphs.append(
        f"Grasp: fingertips touch at {touch}; grasp force {gv.grasp_force * 1e3:.1f} mN per finger at 2.8 kV "
        f"against F_req = {gv.required_force * 1e3:.1f} mN (8 g, 2 fingers, mu = 0.5): "
        f"{'the grasp holds' if gv.holds else 'the grasp does NOT hold with these assumptions'}, margin "
        f"{100 * gv.margin:+.1f} %. Base gap, tilt and friction are not stated in the paper; softbot's choices and "
        "their reasons are in docs/building_blocks.md."
    )
    lo, hi = gv.base_gap_range
    ang = ("nowhere in the scan" if gv.base_angle_range is None else
           f"{np.degrees(gv.base_angle_range[0]):.1f}-{np.degrees(gv.base_angle_range[1]):.0f} deg (scan ends at "
           f"{np.degrees(betas[-1]):.0f} deg)")
    rng_rows = [
        ["initial angle, smallest of 84", "approx. 3", f"{np.nanmin(th0):.2f}",
         f"{np.nanmin(th0) - 3:+.2f} deg", "identification fact (t0, h_c solved from it)"],
        ["initial angle, largest of 84", "approx. 30", f"{np.nanmax(th0):.2f}",
         f"{np.nanmax(th0) - 30:+.2f} deg", "identification fact (t0, h_c solved from it)"],
        ["gripper holds 8 g (2 x 2 x ID 36)", "holds", "holds" if gv.holds else "does not hold",
         f"F/F_req = {gv.grasp_force / gv.required_force:.3f}", "prediction, with the unstated set-up below"],
        ["  friction for which it holds", "-", f"mu >= {gv.friction_min:.3f}", "default 0.5", "unstated"],
        ["  base gap for which it holds", "-", f"{lo * 1e3:.1f}-{hi * 1e3:.1f} mm",
         f"default {gv.base_gap * 1e3:.1f} mm", "from touching at 0 V to the largest that holds"],
        ["  base tilt for which it holds", "-", ang, "default 45 deg", "gap re-placed at mid-stroke"],
    ]
    sec.tables.append((["stated fact", "paper", "softbot", "deviation", "status"], rng_rows))
