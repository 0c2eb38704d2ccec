"""The design landscape of ``softbot design ROBOT.toml`` as a PNG: the explored grid coloured by the
objective, one panel per combination of the choices, the refinements' ends and the optimum marked.
Two free fields: a heat map with contours; one: the objective along it; more: the first two, the
objective at each pair the best over the others; none: a bar per choice."""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np

from softbot.interfaces.files import atomic_write

MAX_PANELS = 12


def plot_design(result: Any, path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    land = result.landscape
    nf = len(result.free)
    vals = np.asarray(land.outputs[result.objective], float)
    unit = land.unit(result.objective)
    label = f"{result.objective} [{unit}]" if unit else result.objective
    reduce = np.nanmax if result.sense == "maximize" else np.nanmin
    if nf == 0:
        fig, ax = plt.subplots(figsize=(6, 4))
        names = [", ".join(f"{c.name}={c.label(i)}{c.unit}" for c, i in zip(result.choices, idx, strict=True))
                 for idx in itertools.product(*(range(len(c.values)) for c in result.choices))]
        flat = vals.ravel()
        colors = ["tab:red" if i == int(np.ravel_multi_index(tuple(result.chosen[c.name] for c in result.choices),
                                                              vals.shape)) else "tab:blue" for i in range(flat.size)]
        ax.bar(range(flat.size), np.nan_to_num(flat), color=colors)
        ax.set_xticks(range(flat.size), names, rotation=45, ha="right", fontsize=7)
        ax.set_ylabel(label)
        ax.set_title(f"{result.sense} {result.objective}: optimum in red")
        _save(fig, path)
        return
    choice_idx = list(itertools.product(*(range(len(c.values)) for c in result.choices)))[:MAX_PANELS]
    ncol = min(4, len(choice_idx))
    nrow = -(-len(choice_idx) // ncol)
    fig, axs = plt.subplots(nrow, ncol, figsize=(max(6.0, 4.2 * ncol), 0.6 + 3.6 * nrow), squeeze=False,
                            layout="constrained", sharey=nf == 1)
    finite = vals[np.isfinite(vals)]
    vmin, vmax = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
    fx = result.free[0]
    xs = land.axes[0].values.astype(float)
    mappable = None
    for k, cidx in enumerate(choice_idx):
        ax = axs[k // ncol][k % ncol]
        sub = vals[(slice(None),) * nf + cidx]
        title = ", ".join(f"{c.name}={c.label(i):g}{c.unit}" if not isinstance(c.label(i), str)
                          else f"{c.name}={c.label(i)}" for c, i in zip(result.choices, cidx, strict=True))
        is_best = cidx == tuple(result.chosen[c.name] for c in result.choices)
        if nf == 1:
            ax.plot(xs, sub, "o-", color="tab:blue", ms=3)
            ax.set_ylabel(label)
        else:
            fy = result.free[1]
            ys = land.axes[1].values.astype(float)
            z = sub if nf == 2 else reduce(sub.reshape(len(xs), len(ys), -1), axis=2)  # best over the others
            mappable = ax.pcolormesh(xs, ys, z.T, shading="nearest", cmap="viridis", vmin=vmin, vmax=vmax)
            if np.isfinite(z).sum() >= 4 and len(xs) > 1 and len(ys) > 1:
                ax.contour(xs, ys, z.T, levels=8, colors="white", linewidths=0.5)
            ax.set_ylabel(f"{fy.name} [{fy.unit}]" if fy.unit else fy.name)
        for r in result.refinements:
            if r.choice != cidx or not r.end:
                continue
            ex = fx.shown(r.end[0])
            ey = result.free[1].shown(r.end[1]) if nf >= 2 else r.value
            ax.plot(ex, ey, "x", color="tab:orange", ms=7)
        if is_best:
            ox = fx.shown(result.optimum[fx.name])
            oy = result.free[1].shown(result.optimum[result.free[1].name]) if nf >= 2 else result.value
            ax.plot(ox, oy, "*", color="red", ms=16, mec="black", label="optimum")
            ax.legend(loc="best", fontsize=7)
        ax.set_xlabel(f"{fx.name} [{fx.unit}]" if fx.unit else fx.name)
        ax.set_title(title or result.objective, fontsize=9)
    for k in range(len(choice_idx), nrow * ncol):
        axs[k // ncol][k % ncol].set_visible(False)
    if mappable is not None:
        fig.colorbar(mappable, ax=axs, label=label, shrink=0.8)
    fig.suptitle(f"design landscape of {result.robot}\n{result.sense} {result.objective}: "
                 "x refinements' ends, * the optimum", fontsize=9)
    _save(fig, path)


def _save(fig: Any, path: str) -> None:
    import io

    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, dpi=110, format="png")
    plt.close(fig)
    atomic_write(path, lambda f: f.write(buf.getvalue()))
