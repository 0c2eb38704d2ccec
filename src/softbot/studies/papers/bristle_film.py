"""The bristle robot with its DEA's stiffness and loss from a fitted elastomer law (issue 22).

The example file's DEA is a Kelvin–Voigt spring: k = 29.85 N/m measured (Calabrese et al. 2019, sec.
2.2.1: a slow tensile test at 0.043 s⁻¹) and a loss read from Eq. 19 ([I10] in bristle_robot.md). Here
both come instead from a viscohyperelastic law fitted to VHB 4910 cycles (``studies.material_fit``): the
law's small-amplitude dynamic modulus about the DEA's pre-stretch, at the drive frequency.

The DEA's geometry (paper sec. 2.2.1, 2.3), and what softbot reads from it:

* two VHB 4910 layers, each 1 mm × 12.5 mm × 17.5 mm at rest: the reference cross-section
  A0 = 12.5 mm × 2 mm and length L0 = 17.5 mm;
* equibiaxially pre-stretched by 300 % (λ = 4: 70 mm × 50 mm, 0.125 mm thick, as stated); the transverse
  stiffeners hold the width, so λ2 = 4 throughout (plane stress, pure-shear-like loading);
* on the robot the film crept over 24 h to 110 mm (sec. 2.3): λ1 = 110 / 17.5 = 6.29 in operation. After
  24 h every fitted relaxation time (seconds to a minute) has passed: the branches are relaxed at that
  stretch, and the drive is a small oscillation about it.
* The stiffening sticks (1.5 mm of every 10 mm pitch) and the electrodes are left out: the film is taken
  as uniform over its width (an inference; the sticks would stiffen it by ~15 % at most).

Small-amplitude dynamics about a relaxed state x0 (every branch's viscous stretch equal to the film's):
with the viscous state linearised, δẋ = A δx + b δλ1 (A = ∂f/∂x, b = ∂f/∂λ1), and the nominal stress
δP1 = K δλ1 + g·δx (K the tangent at the frozen state, the instantaneous one; g = ∂P1/∂x), so at
angular frequency ω

    E*(ω) = dP1/dλ1 = K + g·(iω I − A)⁻¹ b,

the relaxed tangent (equilibrium network alone) at ω = 0 and K as ω → ∞ (the tests check both). The
DEA's spring: k = (A0 / L0) Re E*(ω), its Kelvin–Voigt dashpot c = (A0 / L0) Im E*(ω) / ω (the same loss
at the drive frequency; a dashpot of constant c is what the frame's spring takes, so away from the drive
frequency the loss is the dashpot's, not the law's).

Validity flags: ``outside_fitted_rate`` (value: how many times faster — or slower — the drive's stretch
rate (stroke / L0)·2πf is than the rates the law was fitted on; limit 1) and ``outside_fitted_stretch``
(the DEA's λ1 beyond the largest fitted stretch, and the fit was uniaxial while the DEA is held in width).
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from softbot.laws import viscoelastic as ve
from softbot.results import Flag

# the DEA as built (paper sec. 2.2.1, 2.3)
LAYERS = 2
LAYER_THICKNESS = 1e-3  # m, at rest
WIDTH0 = 12.5e-3  # m, at rest
LENGTH0 = 17.5e-3  # m, at rest
PRESTRETCH = 4.0  # 300 % equibiaxial; the width is held there by the stiffeners
LENGTH_OPERATING = 110e-3  # m, after 24 h on the robot (the arch's span)
K_MEASURED = 29.85  # N/m at λ1 = 4 and 0.043 s⁻¹ (sec. 2.2.1): the number the law has never seen


def area_over_length() -> float:
    """A0 / L0 of the DEA (m): force per nominal stress over stretch per displacement."""
    return LAYERS * LAYER_THICKNESS * WIDTH0 / LENGTH0


def _stress(law: ve.ViscoHyperelastic, l1: Any, l2: Any, x: Any) -> Any:
    return jax.grad(law.free_energy, argnums=0)(l1, l2, x)


def dynamic_modulus(law: ve.ViscoHyperelastic, l1: float, l2: float, omega: float | np.ndarray) -> np.ndarray:
    """E*(ω) = dP1/dλ1 (Pa) of small oscillations of λ1 about the relaxed state at (λ1, λ2), λ2 held."""
    a, b_ = jnp.asarray(float(l1)), jnp.asarray(float(l2))
    x0 = relaxed_state_at(law, a, b_)
    K = float(jax.grad(_stress, argnums=1)(law, a, b_, x0))
    n = 2 * law.n_branches
    g = np.asarray(jax.grad(_stress, argnums=3)(law, a, b_, x0)).ravel()
    A = np.asarray(jax.jacfwd(lambda x: law.flow(a, b_, x))(x0)).reshape(n, n)
    bv = np.asarray(jax.jacfwd(lambda s: law.flow(s, b_, x0))(a)).ravel()
    w = np.atleast_1d(np.asarray(omega, dtype=float))
    out = np.array([K + g @ np.linalg.solve(1j * wi * np.eye(n) - A, bv) for wi in w])
    return out if np.ndim(omega) else out[0]


def relaxed_state_at(law: ve.ViscoHyperelastic, l1: Any, l2: Any) -> Any:
    """Each branch's viscous stretch equal to the film's (λ1, λ2): no overstress."""
    return jnp.tile(jnp.stack([jnp.log(l1), jnp.log(l2)]), (law.n_branches, 1))


def relaxed_tangent(law: ve.ViscoHyperelastic, l1: float, l2: float) -> float:
    """d²W_eq/dλ1² at (λ1, λ2): the equilibrium network's tangent, what is left after every branch relaxes."""
    f = jax.grad(jax.grad(law.relaxed().density, argnums=0), argnums=0)
    return float(f(jnp.asarray(float(l1)), jnp.asarray(float(l2))))


def rate_flag(rate: float, fitted: dict[str, float]) -> Flag | None:
    """``outside_fitted_rate`` when ``rate`` (stretch per s) lies outside [rate_min, rate_max] of the fit."""
    lo, hi = fitted["rate_min_per_s"], fitted["rate_max_per_s"]
    if rate > hi:
        return Flag("outside_fitted_rate", rate / hi, 1.0,
                    f"the drive's stretch rate {rate:.3g}/s is {rate / hi:.3g} times the fastest the law was fitted on "
                    f"({hi:.3g}/s): its loss and stiffness there are an extrapolation")
    if rate < lo:
        return Flag("outside_fitted_rate", lo / rate, 1.0,
                    f"the drive's stretch rate {rate:.3g}/s is {lo / rate:.3g} times slower than the slowest the law "
                    f"was fitted on ({lo:.3g}/s)")
    return None


@dataclass(frozen=True)
class FilmDEA:
    """The DEA spring the fitted law gives at one drive frequency, and how far outside the fit it lies."""

    frequency_hz: float
    stretch: tuple[float, float]  # (λ1, λ2) about which it oscillates
    k: float  # N/m, storage
    c: float  # N·s/m, the Kelvin–Voigt dashpot of the same loss at this frequency
    loss_factor: float  # Im E* / Re E*
    k_relaxed: float  # N/m, ω → 0
    k_instantaneous: float  # N/m, ω → ∞
    drive_rate: float  # 1/s, amplitude of dλ1/dt
    flags: tuple[Flag, ...]


def film_dea(law: ve.ViscoHyperelastic, fitted: dict[str, float], frequency_hz: float, stroke: float,
             length: float = LENGTH_OPERATING) -> FilmDEA:
    """The DEA at ``length`` (m) driven at ``frequency_hz`` with displacement amplitude ``stroke`` (m)."""
    l1, l2 = length / LENGTH0, PRESTRETCH
    w = 2.0 * math.pi * frequency_hz
    E = complex(dynamic_modulus(law, l1, l2, w))
    s = area_over_length()
    rate = stroke / LENGTH0 * w
    flags = [f for f in (rate_flag(rate, fitted),) if f is not None]
    if l1 > fitted["stretch_max"]:
        flags.append(Flag("outside_fitted_stretch", l1, fitted["stretch_max"],
                          f"the DEA's stretch {l1:.3g} (λ2 = {l2:g} held) lies beyond the largest fitted uniaxial "
                          f"stretch {fitted['stretch_max']:.3g}: its tangent there is an extrapolation"))
    K_inst = float(dynamic_modulus(law, l1, l2, 1e12 * max(w, 1.0)).real)
    K_rel = relaxed_tangent(law, l1, l2)
    if K_rel <= 0 or E.real <= 0:
        flags.append(Flag("unstable_tangent", s * min(K_rel, E.real), 0.0,
                          "the law's relaxed (or dynamic) tangent at the DEA's stretch is <= 0 (N/m): the fitted "
                          "network softens into instability there, a law extrapolated past what it was fitted on"))
    return FilmDEA(frequency_hz, (l1, l2), s * E.real, s * E.imag / w, E.imag / E.real, s * K_rel, s * K_inst, rate,
                   tuple(flags))


def tensile_test_k(law: ve.ViscoHyperelastic, elongation: float = 10e-3, speed: float = 3e-3, steps: int = 200
                   ) -> float:
    """The paper's stiffness test (sec. 2.2.1) through the law: the DEA, relaxed at λ1 = λ2 = 4, pulled at
    ``speed`` (3 mm/s as stated) by ``elongation`` (10 mm: an inference, the text gives no range), its
    secant stiffness (N/m). The law never saw this number: it is the check of the DEA's k."""
    l0 = PRESTRETCH
    t = jnp.linspace(0.0, elongation / speed, steps + 1)
    l1 = l0 + speed * t / LENGTH0
    l2 = jnp.full_like(l1, PRESTRETCH)
    x0 = relaxed_state_at(law, jnp.asarray(l0), jnp.asarray(l0))
    xs, _ = ve.integrate(law, t, l1, l2, x0=x0)
    P = jax.vmap(lambda a, b, x: _stress(law, a, b, x))(l1, l2, xs)
    return float(area_over_length() * (P[-1] - P[0]) / (l1[-1] - l1[0]))


def film_doc(dea: FilmDEA, doc: dict[str, Any] | None = None) -> dict[str, Any]:
    """The example bristle robot's document with its DEA spring's k and dashpot from ``dea``."""
    from softbot.studies.papers.examples import load_example

    d = copy.deepcopy(load_example("bristle_robot.toml") if doc is None else doc)
    d["parameters"]["k_DEA"] = f"{dea.k!r} N/m"
    for s in d["springs"]:
        if s.get("name") == "DEA":
            s["kelvin_voigt"] = {"c": f"{dea.c!r} N*s/m"}
    return d


def fitted_vhb(model: str = "ogden1+2maxwell", starts: int = 4) -> tuple[ve.ViscoHyperelastic, dict[str, float]]:
    """The shipped VHB 4910 curves fitted with ``model``: its law and the stretches and rates it saw."""
    from softbot.studies.materials import material_fit as mf
    from softbot.studies.materials.material_data import read_curve

    curves = [read_curve(p) for p in shipped_curves()]
    from softbot.laws.elastomer_models import parse_model

    r = mf.fit(curves, model, starts=starts)
    return parse_model(r.model).build(jnp.asarray(r.values)), mf.fitted_range(curves)


def shipped_curves() -> list[Any]:
    from importlib.resources import files

    root = files("softbot") / "data" / "elastomer_tests" / "vhb4910_hossain2012"
    return sorted(str(p) for p in root.iterdir() if str(p).endswith(".txt"))


def compare(law: ve.ViscoHyperelastic, fitted: dict[str, float], freqs: Any = None) -> dict[str, Any]:
    """The file's robot beside the film-law robot: the DEA's k and c, the first natural frequency under the
    paper's scheme (rollers at D, D'), and the speed peak of each (one vmap of the walking engine)."""
    from softbot.studies.papers import bristle_walk as bw
    from softbot.studies.papers.examples import load_example
    from softbot.units import parse_quantity

    base = load_example("bristle_robot.toml")
    q = parse_quantity(base["parameters"]["frequency"], "frequency", "parameters.frequency")
    stroke = parse_quantity(base["drive"]["static_stroke"], "length", "drive.static_stroke")
    dea = film_dea(law, fitted, q, stroke)
    test = tensile_test_k(law)
    doc = film_doc(dea, base)
    modes_base, modes_film = bw.on_pads_modes(base), bw.on_pads_modes(doc)
    pk = bw.peaks([bw.robot(doc=base), bw.robot(doc=doc)], **({} if freqs is None else {"freqs": freqs}))
    return {"dea": dea, "test_k": test, "f1_file_hz": modes_base[bw.ROLLERS_D], "f1_film_hz": modes_film[bw.ROLLERS_D],
            "peak_file": pk[0], "peak_film": pk[1]}

