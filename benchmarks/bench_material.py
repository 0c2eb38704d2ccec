"""Elastomer fitting benchmarks (issue 22): the four shipped VHB 4910 curves, softbot against SciPy
``least_squares`` with finite-difference Jacobians of the same residuals, in one run.

Cases (rates in fits per second; compile time reported apart):
  fit4_ogden1_2maxwell  the default model on the four curves, 1 start:  autodiff Jacobian (softbot)
                        vs the same jitted residuals with SciPy's 2-point FD Jacobian ('baseline')
  model_search          every model of ``laws.elastomer_models.SEARCH`` fitted (1 start each) and ranked by
                        BIC, softbot vs the FD baseline of the same search

The final costs are printed too: an FD Jacobian through an implicit integration is noisy and may stop
elsewhere; the speed ratio means something only beside them.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import jax.numpy as jnp
import numpy as np

import softbot  # noqa: F401
from softbot.laws.elastomer_models import SEARCH, parse_model
from softbot.studies.materials import material_fit as mf
from softbot.studies.materials.material_data import read_curve

DATA = Path(__file__).resolve().parents[1] / "src" / "softbot" / "data" / "elastomer_tests" / "vhb4910_hossain2012"


def _curves():
    return [read_curve(p) for p in sorted(DATA.glob("*.txt"))]


def _fd_fit(curves, model: str) -> tuple[float, float, int]:
    """SciPy least_squares, '2-point' Jacobian, same residuals, start and tolerances as softbot's first start."""
    from scipy.optimize import least_squares

    spec = parse_model(model)
    b = mf.Batch.of(curves)
    stress, _ = mf._compiled(spec, mf.SUBSTEPS, "backward_euler")
    t, lam = jnp.asarray(b.t), jnp.asarray(b.lam)

    def res(th):
        P, _ = stress(jnp.asarray(th), t, lam)
        r = np.where(b.mask, (np.asarray(P) - b.stress) / b.scale[:, None], 0.0).ravel()
        return np.where(np.isfinite(r), r, 1e3)

    v0 = spec.start(float(np.max(np.abs(b.stress))), float(np.max(b.t)))
    th0 = np.array([p.theta(v) for p, v in zip(spec.params, v0, strict=True)])
    res(th0)  # compile apart
    clock = time.perf_counter()
    sol = least_squares(res, th0, jac="2-point", method="trf", x_scale="jac", xtol=1e-10, ftol=1e-12, gtol=1e-10,
                        max_nfev=300 * (len(th0) + 1))
    return time.perf_counter() - clock, float(sol.cost), int(sol.nfev)


def _soft_fit(curves, model: str) -> tuple[float, float, float, object]:
    clock = time.perf_counter()
    mf.fit(curves, model, starts=1)  # compiles (the persistent cache may already hold it)
    first = time.perf_counter() - clock
    clock = time.perf_counter()
    r = mf.fit(curves, model, starts=1)
    return time.perf_counter() - clock, first, r.ssr / 2, r


def run() -> dict:
    curves = _curves()
    cases = []
    soft, first, cost, r = _soft_fit(curves, "ogden1+2maxwell")
    base, bcost, bnfev = _fd_fit(curves, "ogden1+2maxwell")
    cases.append({"name": "fit4_ogden1_2maxwell", "unit": "fits/s", "softbot": 1 / soft, "baseline": 1 / base,
                  "ratio": base / soft, "compile_s": first - soft, "softbot_cost": cost, "baseline_cost": bcost,
                  "softbot_evaluations": r.nfev, "baseline_evaluations": bnfev, "mean_r2": r.mean_r2})
    print(f"[material] {cases[-1]}", file=sys.stderr, flush=True)  # partial results survive an interruption
    s_tot = b_tot = c_tot = 0.0
    rows = []
    for m in SEARCH:
        s, f1, c, rr = _soft_fit(curves, m)
        b, bc, _ = _fd_fit(curves, m)
        s_tot, b_tot, c_tot = s_tot + s, b_tot + b, c_tot + (f1 - s)
        rows.append({"model": m, "softbot_s": s, "baseline_s": b, "softbot_cost": c, "baseline_cost": bc,
                     "bic": rr.bic, "mean_r2": rr.mean_r2})
        print(f"[material] search {rows[-1]}", file=sys.stderr, flush=True)
    cases.append({"name": "model_search", "unit": "searches/s", "softbot": 1 / s_tot, "baseline": 1 / b_tot,
                  "ratio": b_tot / s_tot, "compile_s": c_tot, "models": rows,
                  "best_bic": min(rows, key=lambda x: x["bic"])["model"]})
    return {"benchmark": "material", "cases": cases}


if __name__ == "__main__":
    import json

    out = run()
    for c in out["cases"]:
        print(f"{c['name']}: softbot {1 / c['softbot']:.3f} s, FD baseline {1 / c['baseline']:.3f} s, "
              f"ratio {c['ratio']:.2f}x, compile {c['compile_s']:.1f} s")
        for m in c.get("models", []):
            print(f"   {m['model']:24s} softbot {m['softbot_s']:6.2f} s cost {m['softbot_cost']:.4f} | FD "
                  f"{m['baseline_s']:6.2f} s cost {m['baseline_cost']:.4f} | BIC {m['bic']:.1f} R2 {m['mean_r2']:.4f}")
    print(json.dumps(out, default=float))
