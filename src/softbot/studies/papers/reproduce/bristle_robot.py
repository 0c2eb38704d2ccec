"""The bristle-robot paper (Calabrese et al. 2019): each number it states beside softbot's.

Identification facts and predictions are kept apart (examples/bristle_robot.md): the FEM's 22.79 Hz is
the one fact the reconstruction is identified from (L_BD, the one length no stated number fixes, is
fitted to it with ``softbot fit``), so its row is marked "fitted" and never judged. Everything else is
a prediction of the stated values plus that identification.

Tolerances and their reasons:
* Castigliano ratio δF/δx = 1.772: 0.5 % (the Appendix procedure, computed from Eq. 1; the printed
  value matches integrating over the whole half arch to 4 digits, see the note).
* Rayleigh f_n = 24.29 Hz: 2 % (issue; covers the reduced model's approximations), reported for the
  normal component (the reference reading) and for Eq. 6 as printed.
* Speed peak at 23 Hz: ±2 Hz (issue; 5 runs per frequency in the paper, 1 Hz-ish spacing in Fig. 16).
* Peak speed 47 mm/s (the paper: 4.7 cm/s): a factor 2 (softbot's own choice: v = δx f with δx from a linear frequency
  response is the paper's own crude kinematic model of stick–slip, which ignores slip losses and
  friction; it can at best give the order of magnitude).
* Drive force 0.25 N for a static 1 mm: 20 % (the paper rounds to 0.25 N; δx read as the change of
  length D–D′, [I7]).
The stiffness at D and the modal mass beside the paper's implied values are reported, not judged: they
restate the drive-force row and the identification (m = k / (2π f1)²).

Walking rows (softbot.studies.papers.bristle_walk: the robot on its pads through the walking engine, the DEA's
on/off force 0–0.25 N, the REPRESENTATIVE steel friction pair of bristle_pads.toml — not measured, so
these rows are conditional predictions, never tuned): the speed peak at ±2 Hz and the peak speed within a
factor 2, as the Eq. 17 rows; the resin pads "barely move": below 20 % of the steel pads' speed at every
frequency (softbot's reading of "no net displacement" for a model with a representative pair).
"""

from __future__ import annotations

import copy
import math
from collections.abc import Mapping
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from softbot.analyses.frame_response import response as frame_response
from softbot.analyses.harmonic import static
from softbot.analyses.modes import modes
from softbot.analyses.prestress import axial_forces, with_prestress
from softbot.models.rayleigh_arch import castigliano_ratio, rayleigh
from softbot.robotfile.frame_robot import load as load_frame
from softbot.studies.engines import fit as fitting
from softbot.studies.engines.memo import Memo, once
from softbot.studies.papers import bristle_walk as bw
from softbot.studies.papers import examples
from softbot.studies.papers.reproduce import Row

EXAMPLE = "bristle_robot.toml"


def example_path() -> Path:
    """examples/bristle_robot.toml of the source tree (the robot is data, not code)."""
    return examples.example_path(EXAMPLE)


def load_doc(payload: str | None = None) -> dict[str, Any]:
    return examples.load_example(EXAMPLE, **({"payload": payload} if payload is not None else {}))


PAPER_K_D = 0.25 / 0.5e-3  # N/m per end: 0.25 N at D and D' for a 1 mm change of length D-D' [I7]
PAPER_F1 = 22.79  # Hz, COMSOL


def paper_modal_mass_per_half() -> float:
    """The modal mass referred to D that the paper's 500 N/m and 22.79 Hz imply (kg)."""
    import math

    return PAPER_K_D / (2 * math.pi * PAPER_F1) ** 2


def with_rate(doc: dict[str, Any], rate: str) -> dict[str, Any]:
    """The robot document with the DEA dashpot's rate reading set ("f" as printed, "omega")."""
    import copy

    d = copy.deepcopy(doc)
    for spring in d.get("springs", []):
        if "kelvin_voigt" in spring:
            spring["kelvin_voigt"]["rate"] = rate
    return d


def computed(payload: str = "0 g", memo: Memo | None = None) -> Mapping[str, Any]:
    """The frame's numbers at ``payload`` (modes, Rayleigh, the harmonic response, the rates, the
    identification); frozen, kept in ``memo`` (softbot.studies.engines.memo) where one is given."""
    return once(memo, ("bristle_robot computed", payload, repr(load_doc(payload))), lambda: _computed(payload))


def _computed(payload: str) -> dict[str, Any]:
    doc = load_doc(payload)
    robot = load_frame(doc)
    ms = modes(robot.model, n=4)
    ray_normal = rayleigh(robot.rayleigh_model(transverse="normal"))
    ray_printed = rayleigh(robot.rayleigh_model(transverse="printed"))
    loc = frame_response(robot, robot.frequencies())
    loc_sq = frame_response(robot, robot.frequencies(), waveform="square")
    alt = {}
    for rate in ("f", "omega"):
        r_alt = load_frame(with_rate(doc, rate))
        dp = r_alt.model.dashpots[0]

        def loss(f: float, dp: Any = dp) -> float:  # Kelvin-Voigt loss factor ω c(f) / k
            return float(2 * math.pi * f * float(dp.coefficient(np.array([f]))[0]) / dp.k)

        alt[rate] = {
            "loc": frame_response(r_alt, r_alt.frequencies()),
            "loc_square": frame_response(r_alt, r_alt.frequencies(), waveform="square"),
            "loss_factor_23hz": loss(23.0),
            "loss_factor_5_30hz": [loss(5.0), loss(30.0)],
        }
    p = robot.rayleigh_model()
    static = fitting.evaluate(doc, ["drive_stiffness", "modal_mass"])
    ident = None
    if payload == "0 g":  # the identification: L_BD from the FEM's 22.79 Hz (softbot fit)
        ident = fitting.fit(doc, ["L_BD"], [fitting.parse_target(f"f1={PAPER_F1} Hz")])
    return {
        "robot": robot,
        "modes": ms,
        "rayleigh": ray_normal,
        "rayleigh_normal": ray_normal,
        "rayleigh_printed": ray_printed,
        "ratio": castigliano_ratio(p)["ratio"],
        "ratio_whole_half": castigliano_ratio(p, rigid_DE=False)["ratio"],
        "arch_stiffness": castigliano_ratio(p)["stiffness"],
        # per end (the drive pair's stiffness times 2: the stroke is the change of length D-D')
        "stiffness_D": 2.0 * static["drive_stiffness"],
        "modal_mass_half": 2.0 * static["modal_mass"],
        "loc": loc,
        "loc_square": loc_sq,
        "rates": alt,
        "identification": ident,
        "prestressed": prestressed_fundamental(robot),
    }


def implied(memo: Memo | None = None) -> Mapping[str, Any]:
    """What each stated number would need of the one open length L_BD (softbot fit on the example with
    everything else as it is), and the stiffness at D with the plane-strain modulus in the strip."""
    return once(memo, ("bristle_robot implied", repr(load_doc())), _implied)


def _implied() -> dict[str, Any]:
    doc = load_doc()
    out: dict[str, Any] = {}
    for key, target in (
        ("f1", f"f1={PAPER_F1} Hz"),
        ("modal_mass", f"modal_mass={paper_modal_mass_per_half() / 2 * 1e3:.4f} g"),  # per pair = half / 2
        ("rayleigh_printed", "f_rayleigh_printed=24.29 Hz"),
        ("rayleigh_normal", "f_rayleigh_normal=24.29 Hz"),
    ):
        r = fitting.fit(doc, ["L_BD"], [fitting.parse_target(target)])
        y = fitting.evaluate(
            fitting.with_parameters(doc, [fitting.parameter(doc, "L_BD")], [r.fitted["L_BD"]]), ["f1"]
        )
        out[key] = {"L_BD": r.fitted["L_BD"], "stderr": r.stderr["L_BD"], "f1": y["f1"]}
    d = copy.deepcopy(doc)
    nu = 0.32
    d["sections"]["central"]["E"] = f"{1.172e9 / (1 - nu**2)!r} Pa"
    out["stiffness_D_plane_strain"] = 2.0 * fitting.evaluate(d, ["drive_stiffness"])["drive_stiffness"]
    return out


def prestressed_fundamental(robot: Any) -> tuple[float, float]:
    """(T0, f1) with the DEA's pretension: the thrust T0 = EI(π/l)² that holds the flat strip in the
    sinusoid of Eq. 1, applied to the arch (its axial part only, via K + K_G) — an indicator (docs)."""
    p = robot.rayleigh_model()
    T0 = p.Y * p.I * (math.pi / p.l) ** 2
    m = robot.model
    N = axial_forces(m, static(m, -robot.drive_pattern()).u)
    N *= T0 / float(np.max(np.abs(N)))  # the arch (not the DEA spring in parallel) carries T0 at its crown
    return T0, float(modes(with_prestress(m, N), n=1).frequencies_hz[0])


LIMITS = MappingProxyType({"deflection_not_small": 0.5, "modes_unresolved": 0.5})  # frame.toml's bounds (for the notes)


def outside(flags: dict[str, float]) -> str:
    """'' for a run inside the engine's validity, else 'OUTSIDE THE MODEL: name value (limit ...); ...'."""
    if not flags:
        return ""
    parts = [k if not math.isfinite(v) else f"{k} {v:.2f}" + (f" (limit {LIMITS[k]:g})" if k in LIMITS else "")
             for k, v in sorted(flags.items())]
    return "OUTSIDE THE MODEL: " + "; ".join(parts) + ". "


def _judged(flags: dict[str, float], ok: bool) -> tuple[str, bool | None]:
    """(tolerance suffix, within): a row whose run raises a validity flag gives no verdict."""
    return ("", ok) if not flags else (" (not judged)", None)


def walking_rows(memo: Memo | None = None) -> list[Row]:
    """The walking engine's rows (softbot.studies.papers.bristle_walk.computed), each with its runs' validity."""
    w = bw.computed(memo)
    on, si, ed = w["onoff"], w["sine"], w["pad_edges"]
    lay = w["layout"]
    sens = w["sensitivity"]
    k23 = int(np.argmin(np.abs(on["freq_hz"] - 23.0)))
    j23 = int(np.argmin(np.abs(sens["freq_hz"] - 23.0)))
    modes_on_pads = w["modes"]
    f_pads = modes_on_pads[bw.ON_PADS]
    f_flat = modes_on_pads[bw.FLAT_PADS]
    sens_txt = ", ".join(f"{r:g}: {abs(1e3 * v) if abs(v) < 5e-5 else 1e3 * v:.1f}"
                         for r, v in zip(sens["ratio"], sens["speed_m_s"][:, j23], strict=True))
    pp = w["pad_position"]
    i0 = int(np.argmin(np.abs(pp["pad_offset_m"])))
    far = int(np.argmin(pp["pad_offset_m"]))
    ipk = int(np.argmax(on["speed_m_s"]))
    t_f, ok_f = _judged(on["peak_flags"], abs(on["peak_freq_hz"] - 23.0) <= 2.0 and not on["peak_at_edge"])
    t_v, ok_v = _judged(on["peak_flags"], 0.5 <= on["peak_speed_m_s"] / 0.047 <= 2.0)
    return [
        Row(
            "layout: on-pads fundamental, m = 0 (identification: = rollers at D)",
            PAPER_F1,
            f_pads,
            "Hz",
            "identified",
            None,
            f"not a reproduction: the pads' centre P under D ({1e3 * lay.pad_offset:+.2f} mm) and B-D at "
            f"{lay.phi_deg:.2f} ± {lay.stderr[1]:.3f} deg, L_BD = {1e3 * lay.L_BD:.2f} ± {1e3 * lay.stderr[0]:.3f} mm "
            f"(B {1e3 * lay.depth:.1f} mm below D) are identified from two conditions: rollers at D give 22.79 Hz "
            f"({lay.f_rollers:.3f} Hz) and the robot on its pads has the same fundamental ({lay.f_pads:.3f} Hz); "
            f"the pads {-1e3 * pp['pad_offset_m'][far]:.0f} mm outboard of D (depth re-identified) would stand "
            f"at {pp['f_pads_hz'][far]:.2f} Hz; pads held flat on A-B: {f_flat:.1f} Hz",
        ),
        Row(
            "walking: speed peak frequency, m = 0 (measured)",
            23.0,
            on["peak_freq_hz"],
            "Hz",
            "±2 Hz" + t_f,
            ok_f,
            outside(on["peak_flags"])
            + f"walking engine, on/off 0-0.25 N (square-wave voltage, force ~ V^2), representative steel pair, "
            f"{on['steps_per_cycle']} steps per cycle; would be within ±2 Hz: "
            f"{'yes' if abs(on['peak_freq_hz'] - 23.0) <= 2.0 else 'no'}; sine 0.125 N (1 + sin): "
            f"{si['peak_freq_hz']:g} Hz; on the pads the symmetric fundamental is {f_pads:.2f} Hz; pads as two "
            f"contacts A, B: peak {ed['peak_freq_hz']:g} Hz; pads {-1e3 * pp['pad_offset_m'][far]:.0f} mm outboard: "
            f"peak {pp['peak_freq_hz'][far]:g} Hz",
        ),
        Row(
            "walking: peak speed, m = 0 (measured)",
            47.0,
            1e3 * on["peak_speed_m_s"],
            "mm/s",
            "factor 2" + t_v,
            ok_v,
            outside(on["peak_flags"])
            + f"would be within a factor 2: {'yes' if 0.5 <= on['peak_speed_m_s'] / 0.047 <= 2.0 else 'no'}; "
            f"mean of {on['measured_cycles']} cycles, standard error {1e3 * on['speed_sem_m_s'][ipk]:.2f} mm/s, "
            f"half time step {100 * on['dt_sensitivity'][ipk]:+.2f} %; "
            f"at 23 Hz {1e3 * on['speed_m_s'][k23]:.1f} mm/s; sine 0.125 N: {1e3 * si['peak_speed_m_s']:.1f} mm/s; "
            f"on/off at the 1 mm-stroke force {w['stroke_force_n']:.3f} N: "
            f"{1e3 * w['onoff_stroke']['peak_speed_m_s']:.1f} mm/s at {w['onoff_stroke']['peak_freq_hz']:g} Hz; "
            f"pads under D vs {-1e3 * pp['pad_offset_m'][far]:.0f} mm outboard: "
            f"{1e3 * pp['peak_speed_m_s'][i0]:.1f} vs "
            f"{1e3 * pp['peak_speed_m_s'][far]:.1f} mm/s. Speed at 23 Hz [mm/s] vs mu_b/mu_f (mu_b = 0.90 held): "
            f"{sens_txt}",
        ),
        *_pad_variant_rows(w),
    ]


def _pad_variant_rows(w: dict[str, Any]) -> list[Row]:
    """The walking rows of the robot carrying 9 g, on resin pads and on reversed pads."""
    on, rs, rv, pl = w["onoff"], w["resin"], w["reversed"], w["payload"]
    share = np.abs(rs["speed_m_s"]) / np.maximum(np.abs(on["speed_m_s"]), 1e-12)
    back = rv["freq_hz"][rv["speed_m_s"] > 0]
    t_r, ok_r = _judged(rs["flags"], bool(np.all(share < 0.2)))
    return [
        Row(
            "walking: on-pads fundamental and speed peak at m = 9 g",
            None,
            float(np.interp(9e-3, pl["payload_kg"], pl["peak_freq_hz"])),
            "Hz",
            "-",
            None,
            outside(pl["flags"][int(np.argmin(np.abs(pl["payload_kg"] - 9e-3)))])
            + "a prediction (the paper's 9 g values are withheld): on-pads fundamental "
            f"{float(np.interp(9e-3, pl['payload_kg'], pl['f_pads_hz'])):.2f} Hz; 0-20 g curve in the docs",
        ),
        Row(
            "walking: resin pads, largest speed 5-30 Hz (measured: no net motion)",
            0.0,
            1e3 * float(np.max(np.abs(rs["speed_m_s"]))),
            "mm/s",
            "< 20 % of steel" + t_r,
            ok_r,
            outside(rs["flags"])
            + f"representative resin pair (ratio 1.1); at most {float(np.max(share)):.0%} of the steel pads' speed "
            f"(at {rs['freq_hz'][int(np.argmax(share))]:g} Hz)",
        ),
        Row(
            "walking: reversed pads (> 35 deg, conjectured), peak speed",
            None,
            1e3 * rv["peak_speed_m_s"],
            "mm/s",
            "-",
            None,
            outside(rv["flags"])
            + "forward > backward (representative, ratio 1/1.1): the robot walks backwards (-x)"
            + (f" except at {', '.join(f'{f:g}' for f in back)} Hz" if len(back) else "")
            + "; the resin pair mirrored",
        ),
    ]


def _rel(a: float, b: float) -> float:
    return abs(a - b) / abs(b)


def run(memo: Memo | None = None) -> list[Row]:
    """The rows; ``memo`` (softbot.studies.engines.memo) shares the studies with the report's bristle section."""
    memo = memo or Memo()
    c = computed(memo=memo)
    imp = implied(memo)
    return [*_frequency_rows(c, imp), *_static_rows(c, imp), *_speed_rows(c), *_stated_rows(c),
            *walking_rows(memo)]


def _frequency_rows(c: dict[str, Any], imp: dict[str, Any]) -> list[Row]:
    """Castigliano's ratio, the identified FEM frequency, the two Rayleigh readings and the FEM's gap."""
    f_fem = float(c["modes"].frequencies_hz[0])
    rn, rp = c["rayleigh_normal"], c["rayleigh_printed"]
    ident = c["identification"]
    return [
        Row(
            "delta_F / delta_x (Castigliano, Appendix)",
            1.772,
            c["ratio"],
            "-",
            "0.5 %",
            _rel(c["ratio"], 1.772) <= 0.005,
            f"DE rigid (integrals from x = -cl) as the Appendix says; over the whole half arch the same "
            f"procedure gives {c['ratio_whole_half']:.4f}, the printed value to 4 digits",
        ),
        Row(
            "f_n FEM, m = 0 (identification: L_BD fitted)",
            PAPER_F1,
            f_fem,
            "Hz",
            "fitted",
            None,
            f"not a reproduction: L_BD = {1e3 * ident.fitted['L_BD']:.2f} ± {1e3 * ident.stderr['L_BD']:.3f} mm "
            "is identified from this number (softbot fit with B-D's angle held at the layout's; the error "
            "propagates the 0.005 Hz of its last digit), together with the pad layout (the layout row); mode 1 "
            f"{c['modes'].symmetry[0]}",
        ),
        Row(
            "f_n Rayleigh, m = 0, transverse = normal (reference)",
            24.29,
            rn.frequency_hz,
            "Hz",
            "2 %",
            _rel(rn.frequency_hz, 24.29) <= 0.02,
            f"w.n; an upper bound of the FEM ({f_fem:.2f} Hz): EF strain energy {rn.strain['EF']:.1f} J/m^2 "
            f"per dx^2 >= Castigliano minimum {rn.castigliano_min:.1f}",
        ),
        Row(
            "f_n Rayleigh, m = 0, Eq. 6 as printed",
            24.29,
            rp.frequency_hz,
            "Hz",
            "2 %",
            _rel(rp.frequency_hz, 24.29) <= 0.02,
            "w_y sin a - w_x cos a: not a bound (below the FEM): EF 'strain energy' "
            f"{rp.strain['EF']:.1f} J/m^2 per dx^2 < Castigliano minimum {rp.castigliano_min:.1f}; the paper's "
            f"24.29 Hz needs L_BD = {1e3 * imp['rayleigh_printed']['L_BD']:.1f} mm (printed, FEM then "
            f"{imp['rayleigh_printed']['f1']:.1f} Hz) or {1e3 * imp['rayleigh_normal']['L_BD']:.1f} mm (normal, "
            f"FEM {imp['rayleigh_normal']['f1']:.1f} Hz)",
        ),
        Row(
            "f_n FEM below Rayleigh",
            6.5,
            100 * (rn.frequency_hz - f_fem) / rn.frequency_hz,
            "%",
            "-",
            None,
            f"normal reading; with Eq. 6 as printed the FEM is {100 * (f_fem - rp.frequency_hz) / rp.frequency_hz:.1f} "
            "% above the quotient",
        ),
    ]


def _static_rows(c: dict[str, Any], imp: dict[str, Any]) -> list[Row]:
    """The drive force for a static 1 mm, the stiffness at D and the modal mass it implies."""
    loc = c["loc"]
    m_paper = paper_modal_mass_per_half()
    return [
        Row(
            "drive force for a static 1 mm",
            0.25,
            loc.force_n,
            "N",
            "20 %",
            _rel(loc.force_n, 0.25) <= 0.2,
            "prediction from the stated Y, section, arch and 2k (independent of L_BD); delta_x read as the "
            f"change of length D-D' [I7]; read as D's own displacement it is {2 * loc.force_n:.3f} N",
        ),
        Row(
            "stiffness at D (per end)",
            PAPER_K_D,
            c["stiffness_D"],
            "N/m",
            "-",
            None,
            f"the drive-force row restated; = Castigliano YI/Gamma {c['arch_stiffness']:.0f} N/m + 2k 59.7 N/m; "
            f"plane strain Y/(1-nu^2) in the strip would give {imp['stiffness_D_plane_strain']:.0f} N/m",
        ),
        Row(
            "modal mass referred to D (per half)",
            1e3 * m_paper,
            1e3 * c["modal_mass_half"],
            "g",
            "-",
            None,
            "k_D / (2 pi f1)^2: the paper's 500 N/m and 22.79 Hz imply the first; softbot's follows from its "
            f"{c['stiffness_D']:.0f} N/m and the identified f1; L_BD = {1e3 * imp['modal_mass']['L_BD']:.1f} mm "
            f"would carry {1e3 * m_paper:.1f} g, at f1 = {imp['modal_mass']['f1']:.2f} Hz",
        ),
    ]


def _speed_rows(c: dict[str, Any]) -> list[Row]:
    """The measured speed peak, frequency and speed (the rate-as-printed and square-wave variants noted)."""
    loc, sq = c["loc"], c["loc_square"]
    rf = c["rates"]["f"]
    return [
        Row(
            "speed peak frequency, m = 0 (measured)",
            23.0,
            loc.peak_freq_hz,
            "Hz",
            "±2 Hz",
            abs(loc.peak_freq_hz - 23.0) <= 2.0 and not loc.peak_at_edge,
            f"prediction (DEA rate = omega, loss factor {c['rates']['omega']['loss_factor_23hz']:.2f} at 23 Hz); "
            f"square wave {sq.peak_freq_hz:.1f} Hz; rate = f as printed (loss factor "
            f"{rf['loss_factor_23hz']:.1f}): {rf['loc'].peak_freq_hz:.1f} Hz"
            + (" (edge of the range)" if rf["loc"].peak_at_edge else ""),
        ),
        Row(
            "peak speed, m = 0 (measured)",
            47.0,
            1e3 * loc.peak_speed_m_s,
            "mm/s",
            "factor 2",
            0.5 <= loc.peak_speed_m_s / 0.047 <= 2.0,
            f"Eq. 17 v = dx f, sine; square wave: {1e3 * sq.peak_speed_m_s:.1f} mm/s; rate = f: "
            f"{1e3 * rf['loc'].peak_speed_m_s:.1f} mm/s",
        ),
    ]


def _stated_rows(c: dict[str, Any]) -> list[Row]:
    """The pretensioned FEM (not in the paper) and the stated masses per length."""
    return [
        Row(
            "f_n FEM with the DEA pretension (axial K_G)",
            None,
            c["prestressed"][1],
            "Hz",
            "-",
            None,
            f"not in the paper: the thrust T0 = EI(pi/l)^2 = {c['prestressed'][0]:.2f} N holds the flat "
            "strip in Eq. 1's shape; axial geometric stiffness only, an indicator (docs, item 8)",
        ),
        Row(
            "mass per length mu1 (EF)",
            0.0315,
            1050 * 0.020 * 1.5e-3,
            "kg/m",
            "0.1 %",
            True,
            "rho b t of the central beam",
        ),
        Row(
            "mass per length mu5 (DEA)",
            0.0227,
            2.5e-3 / 0.110,
            "kg/m",
            "0.5 %",
            _rel(2.5e-3 / 0.110, 0.0227) <= 0.005,
            "2.5 g over the 110 mm DEA",
        ),
        Row(
            "mass per length mu4 (BD)",
            0.1181,
            1050 * 0.075 * 1.5e-3,
            "kg/m",
            "0.1 %",
            True,
            "rho t x 75 mm: the inferred width of BD [I4]",
        ),
    ]
