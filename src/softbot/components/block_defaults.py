"""The building block's default parameters and the names a user may set, without JAX: the CLI and
the input checks read them before any computation (``softbot.components.dea_block`` re-exports
them; its docstring gives the reasoning behind each value)."""

from __future__ import annotations

import numpy as np

from softbot import validity
from softbot.units import G  # noqa: F401  (block modules and the CLI read it from here)


def _material_defaults() -> dict[str, float]:
    """E_NiTi, eps_r and E_breakdown from the materials data files (each entry cites its source)."""
    from softbot.materials import get_material

    niti, film = get_material("NiTi"), get_material("ELASTOSIL_2030")
    return {
        "E_NiTi": niti.q("E", "pressure"),
        "eps_r": film.q("eps_r", "dimensionless"),
        "E_breakdown": film.q("breakdown_field", "field"),
    }


# Identified from the stated range of the look-up table, 3°–30° at 0 V, no load (module docstring;
# ``softbot.studies.papers.identify`` re-derives them and the tests check that it still does).
T0_IDENTIFIED = 43.13e-6
H_C_IDENTIFIED = 14.40e-3

# The paper's values (Tables 2 and 3) and softbot's documented inferences (module docstring), SI.
PAPER_DEFAULTS: dict[str, float] = {
    **_material_defaults(),
    "A_lambda1": 0.9552307,
    "A_lambda2": 0.910246,
    "t0": T0_IDENTIFIED,
    "h_c": H_C_IDENTIFIED,
    "h": 8e-3,
    "L_rigid": 2.5e-3,
    "d_cap": 25e-3,
    "block_mass": 3e-3,
    "stretch_product": 2.5,
}

# name -> (dimension for parsing, description); the set of names a user may override.
BLOCK_PARAMETERS: dict[str, tuple[str, str]] = {
    "D": ("length", "NiTi rod diameter"),
    "L": ("length", "free NiTi rod length between the caps"),
    "lambda1": ("dimensionless", "design pre-stretch, longitudinal"),
    "lambda2": ("dimensionless", "design pre-stretch, circumferential (default stretch_product/lambda1)"),
    "stretch_product": ("dimensionless", "lambda1*lambda2 when lambda2 is not given (paper: 2.5)"),
    "E_NiTi": ("pressure", "NiTi Young's modulus"),
    "A_lambda1": ("dimensionless", "stretch accuracy factor, longitudinal"),
    "A_lambda2": ("dimensionless", "stretch accuracy factor, circumferential"),
    "t0": ("length", "unstretched film thickness"),
    "w0": ("length", "unstretched film width (default: the arc of the caps whose centroid is h_c off the rods)"),
    "h_c": ("length", "DE centroid offset from the rods"),
    "h": ("length", "rod offset from the block centreline (kinematics, Eq. 30)"),
    "L_rigid": ("length", "linking-cap width"),
    "d_cap": ("length", "linking-cap outer diameter"),
    "block_mass": ("mass", "mass of one block"),
    "eps_r": ("dimensionless", "film dielectric constant"),
    "E_breakdown": ("field", "film breakdown field (flag only)"),
}


def envelope_inputs(values: dict[str, float]) -> dict[str, float]:
    """A block's input quantities of its validity envelope (``data/validity/blocks.toml``), SI: its values
    (``values`` over the paper's defaults) as the envelope names them (what a read checks, and an answer's flags)."""
    v = {**PAPER_DEFAULTS, **values}
    lam2 = v["lambda2"] if v.get("lambda2") is not None else v["stretch_product"] / v["lambda1"]
    return {
        "rod_diameter": v["D"], "cap_bore": validity.cap_bore(v["d_cap"], v["h"]), "free_length": v["L"],
        "film_thickness": v["t0"], "block_mass": v["block_mass"], "lambda1": v["lambda1"], "lambda2": lam2,
        "slenderness": validity.slenderness(v["L"], v["D"]),
        "cap_fraction": validity.cap_fraction(v["L"], v["L_rigid"]),
    }


def bend_quantities(values: dict[str, float], theta: np.ndarray) -> dict[str, np.ndarray]:
    """A block's envelope quantities at its angles ``theta`` (rad, (K,)): the rods' bending strain and
    |θ| over the bend at which the caps' inner faces touch. Those faces are L apart at the rods, and meet
    on the film side (θ > 0) at d_cap/2 + h from the rods, on the rod side at d_cap/2 − h."""
    v = {**PAPER_DEFAULTS, **values}
    theta = np.asarray(theta, dtype=float)
    arm = np.where(theta >= 0, 0.5 * v["d_cap"] + v["h"], max(0.5 * v["d_cap"] - v["h"], 1e-12))
    return {"niti_strain": np.atleast_1d(validity.niti_bending_strain(v["D"], theta, v["L"])),
            "cap_contact": np.atleast_1d(np.abs(theta) * arm / v["L"])}
