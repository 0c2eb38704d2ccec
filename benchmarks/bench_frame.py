"""Frame benchmarks: modal analysis of a 200-element model, the cost of a cantilever's build + 5 modes
from 200 to 100 000 elements (with the fitted log-log slope, against the old dense path where it can
run), the 251-point frequency sweep of the bristle robot against a plain per-frequency NumPy solve loop,
and a scikit-fem plane-stress continuum model of the arch swept over the same frequencies.

Each case times softbot and its baseline in the same run (best of several repeats, after a warm-up
call whose extra time is reported as ``compile_s``). OpenBLAS is limited to one thread unless the
caller set it: on a shared 2-core machine its spinning threads made 100x100 LAPACK calls ~50x slower.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import time  # noqa: E402
from collections.abc import Callable  # noqa: E402
from typing import Any  # noqa: E402

import numpy as np  # noqa: E402
import scipy.linalg as sla  # noqa: E402


def _best(fn: Callable[[], Any], repeat: int = 7, number: int = 1) -> float:
    best = float("inf")
    for _ in range(repeat):
        t = time.perf_counter()
        for _ in range(number):
            fn()
        best = min(best, (time.perf_counter() - t) / number)
    return best


def _case(
    name: str, unit: str, soft_s: float, base_s: float, compile_s: float, target_s: float | None
) -> dict:
    out = {
        "name": name,
        "unit": unit,
        "softbot": 1.0 / soft_s,
        "baseline": 1.0 / base_s,
        "ratio": base_s / soft_s,
        "compile_s": compile_s,
        "softbot_ms": 1e3 * soft_s,
        "baseline_ms": 1e3 * base_s,
    }
    if target_s is not None:
        out["target_ms"] = 1e3 * target_s
        out["meets_target"] = bool(soft_s <= target_s)
    return out


def bench_modes() -> dict:
    import softbot  # noqa: F401
    from softbot.analyses.modes import modes
    from softbot.models.frame import FrameBuilder, Section

    t0 = time.perf_counter()
    fb = FrameBuilder()
    fb.curve("arch", "sinusoidal arch", (-0.055, 0.0), 0.11, 0.025)
    fb.node("D", -0.055, 0.0)
    fb.node("D2", 0.055, 0.0)
    sec = Section.rectangle(0.02, 1.5e-3, 1.172e9, 0.32, 1050.0)
    fb.beam("D", "D2", sec, elements=200, along="arch")
    fb.support("D", "x", "y", "rotation")
    fb.support("D2", "x", "y", "rotation")
    model = fb.build()
    build_s = time.perf_counter() - t0  # includes the one-off JAX compile of the element batch
    t1 = time.perf_counter()
    modes(model, n=5)
    first = time.perf_counter() - t1
    soft = _best(lambda: modes(model, n=5), repeat=15)
    base = _best(lambda: sla.eigh(model.Kr, model.Mr), repeat=5)
    c = _case(
        "modes of a 200-element arch (n=5)", "analyses/s", soft, base, build_s + max(first - soft, 0), 5e-3
    )
    c["method"] = modes(model, n=5).method
    c["baseline_method"] = "scipy.linalg.eigh, dense, all modes"
    return c


def bench_sweep() -> tuple[dict, Any]:
    import softbot  # noqa: F401
    from softbot.analyses.harmonic import frequency_response
    from softbot.robotfile.frame_robot import load as load_frame
    from softbot.studies.papers.reproduce.bristle_robot import load_doc

    robot = load_frame(load_doc())
    m = robot.model
    freq = np.linspace(5.0, 30.0, 251)
    F = 0.212 * robot.drive_pattern()
    t = time.perf_counter()
    frequency_response(m, freq, F)
    first = time.perf_counter() - t
    soft = _best(lambda: frequency_response(m, freq, F), repeat=7)
    Fr = m.reduce_load(F)
    K, KL, M = m.Kr, m.Klr, m.Mr

    def plain() -> np.ndarray:
        out = np.empty((freq.size, K.shape[0]), dtype=complex)
        for i, f in enumerate(freq):
            w = 2 * np.pi * f
            Z = K + 1j * KL - w**2 * M
            for dp, P in zip(m.dashpots, m.Pr, strict=True):
                Z = Z + 1j * w * float(dp.coefficient(np.array([f]))[0]) * P
            out[i] = np.linalg.solve(Z, Fr)
        return out

    base = _best(plain, repeat=3)
    # accuracy of the modal (Ritz) sweep against the plain solve, at the measured DOF
    a = frequency_response(m, freq, F).u[:, m.dof("D", "x")]
    b = m.expand(plain())[:, m.dof("D", "x")]
    err = float(np.max(np.abs(a - b) / np.abs(b)))
    c = _case(
        f"251-point sweep, bristle robot ({m.n_free} DOF)",
        "sweeps/s",
        soft,
        base,
        max(first - soft, 0),
        20e-3,
    )
    c["max_rel_error_vs_baseline"] = err
    return c, freq


def bench_continuum(freq: np.ndarray) -> dict:
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla
    from skfem import Basis, BilinearForm, ElementQuad2, ElementVector, MeshQuad, asm
    from skfem.helpers import dot
    from skfem.models.elasticity import lame_parameters, linear_elasticity

    import softbot  # noqa: F401
    from softbot.analyses.harmonic import frequency_response
    from softbot.components.curves import ArchCurve
    from softbot.models.frame import FrameBuilder, Section

    E, nu, rho, T, B, span, rise, eta = 1.172e9, 0.32, 1050.0, 1.5e-3, 0.02, 0.11, 0.025, 0.04
    c = ArchCurve("sinusoidal arch", -span / 2, 0.0, span, rise)
    m0 = MeshQuad.init_tensor(np.linspace(0, 1, 201), np.linspace(-0.5, 0.5, 4))
    xi, et = m0.p
    x = c.x_at_arc(xi * c.length)
    sl = c.slope(x)
    n_ = np.sqrt(1 + sl**2)
    mesh = MeshQuad(np.vstack([x - et * T * sl / n_, c.y(x) + et * T / n_]), m0.t)
    basis = Basis(mesh, ElementVector(ElementQuad2()))
    lam, mu = lame_parameters(E, nu)
    K = asm(linear_elasticity(2 * lam * mu / (lam + 2 * mu), mu), basis) * B
    M = asm(BilinearForm(lambda u, v, w: rho * dot(u, v)), basis) * B
    fixed = basis.get_dofs(lambda X: np.abs(X[0]) > span / 2 - 1e-4).all()
    free = np.setdiff1d(np.arange(basis.N), fixed)
    Kc, Mc = K[free][:, free].tocsc(), M[free][:, free].tocsc()
    crown = np.arange(1, basis.N, 2)
    top = crown[np.argmin((basis.doflocs[0, crown]) ** 2 + (basis.doflocs[1, crown] - rise) ** 2)]
    Fc = np.zeros(basis.N)
    Fc[top] = 0.1
    Fc = Fc[free]

    def skfem_sweep() -> None:
        for f in freq:
            w = 2 * np.pi * f
            spla.splu(sp.csc_matrix(Kc * (1 + 1j * eta) - w**2 * Mc)).solve(Fc.astype(complex))

    base = _best(skfem_sweep, repeat=1)
    fb = FrameBuilder()
    fb.curve("arch", "sinusoidal arch", (-span / 2, 0.0), span, rise)
    fb.node("D", -span / 2, 0.0)
    fb.node_on("F", "arch", x=0.0)
    fb.node("D2", span / 2, 0.0)
    sec = Section.rectangle(B, T, E, nu, rho, loss_factor=eta)
    fb.beam("D", "F", sec, elements=30, along="arch")
    fb.beam("F", "D2", sec, elements=30, along="arch")
    fb.support("D", "x", "y", "rotation")
    fb.support("D2", "x", "y", "rotation")
    model = fb.build()
    Ff = model.load({("F", "y"): 0.1})
    t = time.perf_counter()
    frequency_response(model, freq, Ff)
    first = time.perf_counter() - t
    soft = _best(lambda: frequency_response(model, freq, Ff), repeat=5)
    out = _case(
        f"251-point sweep, arch: frame (60 el.) vs scikit-fem plane stress ({basis.N} DOF)",
        "sweeps/s",
        soft,
        base,
        max(first - soft, 0),
        None,
    )
    return out


SCALING_SIZES = (200, 2_000, 20_000, 100_000)
BASELINE_UP_TO = 2_000  # the old path's dense copies are O(n²) in memory: 5000 elements took 31 s


def _cantilever(frame_module: Any, n: int) -> Any:
    """A 100 mm cantilever strip (20 × 1.5 mm, E = 1.172 GPa) of n Euler–Bernoulli elements."""
    fb = frame_module.FrameBuilder()
    fb.node("A", 0.0, 0.0)
    fb.node("B", 0.1, 0.0)
    fb.beam("A", "B", frame_module.Section.rectangle(0.02, 1.5e-3, 1.172e9, 0.32, 1050.0), elements=n)
    fb.support("A", "x", "y", "rotation")
    return fb.build()


def _cantilever_hz() -> np.ndarray:
    """Euler–Bernoulli closed form of the cantilever's first five frequencies."""
    beta_l = np.array([1.875104069, 4.694091133, 7.854757438, 10.99554073, 14.13716839])
    EI, rhoA = 1.172e9 * 0.02 * 1.5e-3**3 / 12, 1050.0 * 0.02 * 1.5e-3
    return beta_l**2 / (2 * np.pi * 0.1**2) * np.sqrt(EI / rhoA)


def _time_path(frame_module: Any, modes_fn: Any, n: int) -> dict:
    t = time.perf_counter()
    model = _cantilever(frame_module, n)
    build_s = time.perf_counter() - t
    t = time.perf_counter()
    try:
        f = modes_fn(model, n=5).frequencies_hz
        err: float | str = float(np.max(np.abs(f / _cantilever_hz() - 1)))
    except Exception as exc:  # noqa: BLE001 - the old path refuses fine meshes as mechanisms
        err = f"refused: {type(exc).__name__}"
    return {"build_s": build_s, "modes_s": time.perf_counter() - t, "max_rel_error": err}


def _err(e: float | str) -> str:
    return e if isinstance(e, str) else f"{e:.1e}"


def _slope(n: list[int], t: list[float]) -> float:
    """Exponent p of t ~ n^p, least squares on log-log."""
    return float(np.polyfit(np.log(n), np.log(t), 1)[0])


def bench_scaling() -> dict:
    """Build + 5 modes of a cantilever at 200 ... 100 000 elements, new path and (to 2000) the old one."""
    import baseline_frame
    import softbot.models.frame as frame
    from softbot.analyses.modes import modes

    _cantilever(frame, 10)  # compile the element batches once, outside the timings
    modes(_cantilever(frame, 100), n=5)
    new = {n: _time_path(frame, modes, n) for n in SCALING_SIZES}
    old_mods = baseline_frame.load()
    old: dict[int, dict] = {}
    if old_mods is not None:
        _cantilever(old_mods[0], 10)
        old = {n: _time_path(old_mods[0], old_mods[1].modes, n) for n in SCALING_SIZES if n <= BASELINE_UP_TO}
    ns = list(SCALING_SIZES)
    slope_build = _slope(ns, [new[n]["build_s"] for n in ns])
    slope_modes = _slope(ns, [new[n]["modes_s"] for n in ns])
    big = new[SCALING_SIZES[-1]]
    print(f"[frame] scaling: 100 mm cantilever, build + 5 modes (old = {baseline_frame.BASELINE_COMMIT})")
    print(
        f"[frame]   {'elements':>9} {'build s':>9} {'modes s':>9} {'max f err':>10} |"
        f" {'old build':>9} {'old modes':>9} old f err (vs Euler-Bernoulli)"
    )
    for n in ns:
        r = new[n]
        row = f"[frame]   {n:>9} {r['build_s']:>9.3f} {r['modes_s']:>9.3f} {_err(r['max_rel_error']):>10} |"
        if n in old:
            o = old[n]
            row += f" {o['build_s']:>9.3f} {o['modes_s']:>9.3f} {_err(o['max_rel_error'])}"
        else:
            row += f" {'-':>9} {'-':>9} -"
        print(row)
    line = f"[frame]   fitted slope (log-log): build {slope_build:.2f}, modes {slope_modes:.2f}"
    if len(old) >= 2:
        on = sorted(old)
        line += f"; old build {_slope(on, [old[n]['build_s'] for n in on]):.2f} ({on[0]}-{on[-1]})"
    print(line)
    base_n = max(old) if old else SCALING_SIZES[1]
    soft_s = new[base_n]["build_s"] + new[base_n]["modes_s"]
    base_s = old[base_n]["build_s"] + old[base_n]["modes_s"] if old else float("nan")
    out = _case(
        f"cantilever of {base_n} elements, build + 5 modes (old path: dense build, then refused as a mechanism)",
        "models/s",
        soft_s,
        base_s,
        0.0,
        None,
    )
    out.update(
        {
            "targets": "at 100 000 elements build <= 2 s and 5 modes <= 3 s; build slope ~1 (log-log)",
            "meets_target": bool(big["build_s"] <= 2.0 and big["modes_s"] <= 3.0 and slope_build <= 1.15),
            "build_s_100k": big["build_s"],
            "modes_s_100k": big["modes_s"],
            "sizes": ns,
            "new": {str(n): new[n] for n in ns},
            "old": {str(n): old[n] for n in old},
            "slope_build": slope_build,
            "slope_modes": slope_modes,
        }
    )
    print(
        f"[frame]   100 000 elements: build {big['build_s']:.2f} s (target 2 s), 5 modes {big['modes_s']:.2f} s"
        f" (target 3 s): {'met' if out['meets_target'] else 'MISSED'}"
    )
    return out


def run() -> dict:
    cases = [bench_modes(), bench_scaling()]
    sweep, freq = bench_sweep()
    cases.append(sweep)
    try:
        cases.append(bench_continuum(freq))
    except ImportError as exc:  # scikit-fem is a dev dependency
        cases.append(
            {
                "name": "scikit-fem continuum",
                "unit": "sweeps/s",
                "softbot": float("nan"),
                "baseline": float("nan"),
                "ratio": float("nan"),
                "compile_s": 0.0,
                "skipped": str(exc),
            }
        )
    for c in cases:
        extra = (
            f" (target {c['target_ms']:.0f} ms: {'met' if c['meets_target'] else 'MISSED'})"
            if "target_ms" in c
            else ""
        )
        print(
            f"[frame] {c['name']}: softbot {c.get('softbot_ms', float('nan')):.3g} ms, baseline "
            f"{c.get('baseline_ms', float('nan')):.3g} ms{extra}"
        )
    return {"benchmark": "frame", "cases": cases}
