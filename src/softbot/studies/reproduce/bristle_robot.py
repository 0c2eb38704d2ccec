"""The bristle-robot paper (Calabrese et al. 2019): each number it states beside softbot's.

Tolerances and their reasons:
* Castigliano ratio δF/δx = 1.772: 0.5 % (the Appendix procedure, computed from Eq. 1; the printed
  value matches integrating over the whole half arch to 4 digits, see the note).
* Rayleigh f_n = 24.29 Hz: 2 % (issue; covers the unstated lengths of AB and BD, [I2]/[I3]).
* FEM f_n = 22.79 Hz: 5 % (issue; a 2-D frame against a 3-D COMSOL solid model).
* Speed peak at 23 Hz: ±2 Hz (issue; 5 runs per frequency in the paper, 1 Hz-ish spacing in Fig. 16).
* Peak speed 4.7 cm/s: a factor 2 (softbot's own choice: v = δx f with δx from a linear frequency
  response is the paper's own crude kinematic model of stick–slip, which ignores slip losses and
  friction; it can at best give the order of magnitude).
* Drive force 0.25 N for a static 1 mm: 20 % (the paper rounds to 0.25 N; which displacement "δx"
  denotes is not stated, see [I7]).
"""

from __future__ import annotations

from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from softbot.studies.reproduce import Row

EXAMPLE = "bristle_robot.toml"


def example_path() -> Path:
    """examples/bristle_robot.toml of the source tree (the robot is data, not code)."""
    here = Path(__file__).resolve()
    for parent in here.parents:
        cand = parent / "examples" / EXAMPLE
        if cand.is_file():
            return cand
    cand = Path(str(resources.files("softbot"))).parent.parent / "examples" / EXAMPLE
    return cand


def load_doc(payload: str | None = None) -> dict[str, Any]:
    from softbot.robots import load_robot_file, with_values

    doc = load_robot_file(example_path())
    return with_values(doc, {"payload": payload}) if payload is not None else doc


@lru_cache(maxsize=4)
def computed(payload: str = "0 g") -> dict[str, Any]:
    from softbot.analyses.modes import modes
    from softbot.models import frame_robot
    from softbot.models.rayleigh_arch import castigliano_ratio, rayleigh

    robot = frame_robot.load(load_doc(payload))
    ms = modes(robot.model, n=4)
    ray = rayleigh(robot.rayleigh_model())
    ray_normal = rayleigh(robot.rayleigh_model(transverse="normal"))
    loc = frame_robot.response(robot, robot.frequencies())
    loc_sq = frame_robot.response(robot, robot.frequencies(), waveform="square")
    p = robot.rayleigh_model()
    return {
        "robot": robot,
        "modes": ms,
        "rayleigh": ray,
        "rayleigh_normal": ray_normal,
        "ratio": castigliano_ratio(p)["ratio"],
        "ratio_whole_half": castigliano_ratio(p, rigid_DE=False)["ratio"],
        "arch_stiffness": castigliano_ratio(p)["stiffness"],
        "loc": loc,
        "loc_square": loc_sq,
        "prestressed": prestressed_fundamental(robot),
    }


def prestressed_fundamental(robot: Any) -> tuple[float, float]:
    """(T0, f1) with the DEA's pretension: the thrust T0 = EI(π/l)² that holds the flat strip in the
    sinusoid of Eq. 1, applied to the arch (its axial part only, via K + K_G) — an indicator (docs)."""
    import math

    from softbot.analyses.harmonic import static
    from softbot.analyses.modes import modes
    from softbot.analyses.prestress import axial_forces, with_prestress

    p = robot.rayleigh_model()
    T0 = p.Y * p.I * (math.pi / p.l) ** 2
    m = robot.model
    N = axial_forces(m, static(m, -robot.drive_pattern()).u)
    N *= T0 / float(np.max(np.abs(N)))  # the arch (not the DEA spring in parallel) carries T0 at its crown
    return T0, float(modes(with_prestress(m, N), n=1).frequencies_hz[0])


def _rel(a: float, b: float) -> float:
    return abs(a - b) / abs(b)


def run() -> list[Row]:
    c = computed()
    f_fem = float(c["modes"].frequencies_hz[0])
    f_ray = c["rayleigh"].frequency_hz
    loc, sq = c["loc"], c["loc_square"]
    rows = [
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
            "f_n Rayleigh, m = 0",
            24.29,
            f_ray,
            "Hz",
            "2 %",
            _rel(f_ray, 24.29) <= 0.02,
            "six sub-systems, Eq. 6 as printed (a tangential, not transverse, component; see docs); "
            f"with the transverse component it is {c['rayleigh_normal'].frequency_hz:.2f} Hz",
        ),
        Row(
            "f_n FEM, m = 0",
            22.79,
            f_fem,
            "Hz",
            "5 %",
            _rel(f_fem, 22.79) <= 0.05,
            f"2-D frame, mode 1 {c['modes'].symmetry[0]}; its static stiffness equals the Appendix's "
            f"Castigliano value YI/Gamma = {c['arch_stiffness']:.0f} N/m (+2k); no stated value explains the "
            "paper's lower frequency (docs/bristle_robot.md)",
        ),
        Row(
            "f_n FEM below Rayleigh",
            6.5,
            100 * (f_ray - f_fem) / f_ray,
            "%",
            "-",
            None,
            "paper: FEM 6.5 % below Rayleigh; softbot's FEM is above the printed-Eq.-6 Rayleigh value and "
            f"{100 * (1 - f_fem / c['rayleigh_normal'].frequency_hz):.0f} % below the transverse one",
        ),
        Row(
            "drive force for a static 1 mm",
            0.25,
            loc.force_n,
            "N",
            "20 %",
            _rel(loc.force_n, 0.25) <= 0.2,
            "delta_x read as the change of length D-D' [I7]; read as D's own displacement it is "
            f"{2 * loc.force_n:.3f} N",
        ),
        Row(
            "speed peak frequency, m = 0 (measured)",
            23.0,
            loc.peak_freq_hz,
            "Hz",
            "±2 Hz",
            abs(loc.peak_freq_hz - 23.0) <= 2.0,
            ("at the 30 Hz edge: " if loc.peak_at_edge else "")
            + "Eqs. 18-20 as stated make the DEA dashpot (omega C_d ~ 750 N/m at 23 Hz) stiffer than the "
            "structure, so the resonance is overdamped; square wave: "
            f"{sq.peak_freq_hz:.1f} Hz",
        ),
        Row(
            "peak speed, m = 0 (measured)",
            4.7,
            100 * loc.peak_speed_m_s,
            "cm/s",
            "factor 2",
            0.5 <= loc.peak_speed_m_s / 0.047 <= 2.0,
            f"square wave: {100 * sq.peak_speed_m_s:.2f} cm/s",
        ),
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
    return rows
