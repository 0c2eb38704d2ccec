"""``softbot material fit|predict``: elastomer laws fitted to uniaxial tests, and their predictions."""

from __future__ import annotations

import argparse
from typing import Any

from softbot.errors import InputError
from softbot.interfaces.cli.common import check_png_path, print_result

DEFAULT_MODEL = "ogden1+2maxwell"


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("material", help="fit an elastomer law to uniaxial tests; predict tests with it")
    s = p.add_subparsers(dest="material_command", required=True, parser_class=type(p))
    f = s.add_parser("fit", help="fit a viscohyperelastic law to uniaxial cyclic / relaxation / creep tests")
    f.add_argument("files", nargs="+", metavar="FILE",
                   help="tests: CSV 'time [s],stretch,stress [kPa]' or 6-column whitespace 'time dt l1 l2 l3 stress'")
    f.add_argument("--model", default=DEFAULT_MODEL,
                   help=f"EQUILIBRIUM[+BRANCH...] (default {DEFAULT_MODEL}), or 'search' to try the candidate "
                        "models and rank them by BIC; equilibria: neo_hookean, mooney_rivlin, yeohN, ogdenN, gent, "
                        "arruda_boyce; branches: [k]maxwell, [k]maxwell_ogden, [k]bb")
    f.add_argument("--out", metavar="PARAMS.toml", help="write the fitted law as a materials entry")
    f.add_argument("--name", default="FITTED_ELASTOMER", help="the entry's name in PARAMS.toml")
    f.add_argument("--starts", type=int, default=4, help="least-squares starts (seeded; default 4)")
    _unit_options(f)
    f.add_argument("--json", action="store_true", help="print one JSON object instead of tables")
    f.add_argument("--plot", metavar="FIT.png", help="plot data and fit, stress against stretch")
    f.set_defaults(func=run_fit)
    q = s.add_parser("predict", help="a fitted law's stress for each test's stretch history, scored")
    q.add_argument("params", metavar="PARAMS.toml", help="a law written by `softbot material fit --out`")
    q.add_argument("files", nargs="+", metavar="FILE",
                   help="tests to predict, in the formats `material fit` reads (their stretch history is used)")
    _unit_options(q)
    q.add_argument("--json", action="store_true", help="print one JSON object instead of tables")
    q.add_argument("--plot", metavar="PRED.png", help="plot data and prediction, stress against stretch")
    q.set_defaults(func=run_predict)


def _unit_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--stress-unit", help="stress unit of whitespace files (else their units.toml), e.g. kPa")
    p.add_argument("--time-unit", help="time unit of whitespace files (else their units.toml), e.g. s")


def _read(args: argparse.Namespace) -> list[Any]:
    from softbot.studies.materials.material_data import read_curve

    return [read_curve(f, args.stress_unit, args.time_unit) for f in args.files]


def _check_out(path: str | None) -> None:
    if path is not None and not path.lower().endswith(".toml"):
        raise InputError("--out", f"{path!r} must end in .toml")


def run_fit(args: argparse.Namespace) -> int:
    check_png_path(args.plot)
    _check_out(args.out)
    if args.starts < 1:
        raise InputError("--starts", f"must be at least 1, got {args.starts}")
    from softbot.laws.elastomer_models import SEARCH, parse_model

    models = list(SEARCH) if args.model.strip().lower() == "search" else [parse_model(args.model).name]
    curves = _read(args)
    from softbot.studies.materials import material_fit as mf

    ranked = []
    for m in models:
        ranked.append(mf.fit(curves, m, starts=args.starts))
    ranked.sort(key=lambda r: r.bic)
    best = ranked[0]
    if args.out:
        from softbot.interfaces.files import atomic_write_text

        atomic_write_text(args.out, mf.params_toml(best, args.name, curves))
    if args.plot:
        _plot(args.plot, curves, [c["stress_model"] for c in best.curves], f"fit: {best.model}")
    search = [{"model": r.model, "bic": r.bic, "aic": r.aic, "mean_r2": r.mean_r2, "n_parameters": r.k,
               "converged": r.converged} for r in ranked] if len(ranked) > 1 else None
    if args.json:
        print_result(best, as_json=True, **({"search": search} if search else {}), out=args.out)
        return 0
    _print_fit(best, ranked if search else [])
    if args.out:
        print(f"wrote {args.out}")
    return 0


def _display(value: float, unit: str) -> tuple[float, str]:
    return (value / 1e3, "kPa") if unit == "Pa" else (value, unit or "1")


def _print_fit(r: Any, ranked: list[Any]) -> None:
    """The fit as every command prints its answer (method, converged, flags; the parameters' table), the
    curves' table and the model search's (``ranked``, best BIC first; none for one model) under it."""
    rows = []
    for n, u, v, s in zip(r.names, r.units, r.values, r.stderr, strict=True):
        dv, du = _display(v, u)
        ds, _ = _display(s, u)
        rows.append([n, dv, ds, du])
    more = [(["file", "R2", "nRMSE"], [[c["file"], c["r2"], c["nrmse"]] for c in r.curves])]
    if ranked:
        more.append((["model (search, best BIC first)", "k", "mean R2", "AIC", "BIC"],
                     [[x.model, x.k, x.mean_r2, x.aic, x.bic] for x in ranked]))
    ident = r.identifiability
    cond = ident["condition"]
    notes = [f"identifiability: rank {ident['rank']} of {ident['n_parameters']}, condition "
             f"{'-' if cond is None else f'{cond:.3g}'}"]
    notes += [f"  correlated: {p['a']} ~ {p['b']} (rho = {p['rho']:.3f})" for p in ident["correlated_pairs"]]
    notes += [f"AIC {r.aic:.1f}, BIC {r.bic:.1f}; mean R2 {r.mean_r2:.4f}; {r.nfev} evaluations in {r.seconds:.1f} s "
              "(compile included)",
              "standard errors assume independent residuals; digitised curves are correlated row to row, so read "
              "them as lower bounds"]
    print_result(r, as_json=False, headers=["parameter", "value", "std. error", "unit"], rows=rows,
                 title=f"{r.model} ({r.n} points)", more=tuple(more), notes=tuple(notes))


def run_predict(args: argparse.Namespace) -> int:
    check_png_path(args.plot)
    from softbot.studies.materials import material_fit as mf

    law = mf.load_params(args.params)
    curves = _read(args)
    pr = mf.predict(law.spec, law.values, curves, law.envelope)
    if args.plot:
        import numpy as np

        _plot(args.plot, curves, [np.asarray(c["stress_predicted"]) * cv.stress_factor
                                  for c, cv in zip(pr.curves, curves, strict=True)], f"prediction: {law.spec.name}")
    if args.json:
        print_result(pr, as_json=True, curves=[{k: c[k] for k in ("file", "r2", "nrmse", "stress_unit",
                                                                  "stress_predicted")} for c in pr.curves])
        return 0
    print_result(pr, as_json=False, headers=["file", "R2", "nRMSE"],
                 rows=[[c["file"], c["r2"], c["nrmse"]] for c in pr.curves], title=f"{law.name}: {law.spec.name}")
    return 0


def _plot(path: str, curves: list[Any], model: list[Any], title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from softbot.interfaces.files import atomic_savefig

    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    for c, m in zip(curves, model, strict=True):
        f = c.stress_factor
        (line,) = ax.plot(c.lam, c.stress / f, ".", ms=3, label=f"{c.name} (data)")
        ax.plot(c.lam, m / f, "-", color=line.get_color(), label=f"{c.name} (model)")
    ax.set_xlabel("stretch λ")
    ax.set_ylabel(f"nominal stress ({curves[0].stress_unit})")
    ax.set_title(title)
    ax.legend(fontsize=7)
    atomic_savefig(fig, path)
    plt.close(fig)
