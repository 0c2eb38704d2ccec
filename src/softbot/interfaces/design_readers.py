"""What ``softbot design chain`` and ``softbot design gripper`` are asked, read once for the command line and
the explorer.

The CLI (``interfaces/cli/design.py``) and the explorer's design pages (``interfaces/serve/answers.py``) both
hand the fields as a person typed them (strings with units; a whole number may come already parsed, as argparse
gives it) to the reader here, so a bad field raises the same ``InputError`` line in both, and both run the same
search with the same values. Nothing here loads JAX: a refusal comes before any compile.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from softbot.errors import InputError

if TYPE_CHECKING:
    import numpy as np

# the commands' defaults (their --help states them); an explorer field left empty takes the same
CHAIN_DEFAULTS: dict[str, Any] = {
    "target": None, "blocks": 3, "from": None, "phi": None, "voltage": None, "custom": False, "dir_scale": "10mm",
    "top": 5, "max_chains": 2_000_000, "beam": 2000, "prove": False, "max_nodes": 200_000,
}
GRIPPER_DEFAULTS: dict[str, Any] = {
    "object_mass": "8g", "object_width": "20mm", "friction": "0.5", "safety": "1.1", "blocks": 2,
    "from": "29-42", "fingers": "2", "base_angle": "45deg", "base_gap": "auto", "voltage": "0:2.8:0.05kV",
    "top": 3, "verify": None,
}


def _given(given: Mapping[str, Any], name: str, defaults: Mapping[str, Any]) -> Any:
    v = given.get(name)
    return defaults[name] if v is None else v


def whole(value: Any, field: str) -> int:
    """A whole-number option: an int (argparse parsed it) or its text (an explorer field)."""
    if isinstance(value, int) and not isinstance(value, bool):
        return value
    try:
        return int(str(value).strip())
    except ValueError:
        raise InputError(field, f"must be a whole number, got {str(value)!r}") from None


def bounded(value: int, field: str, low: int = 1, high: int | None = None) -> int:
    if value < low or (high is not None and value > high):
        rng = f">= {low}" if high is None else f"{low} to {high}"
        raise InputError(field, f"must be {rng}, got {value}")
    return value


@dataclass(frozen=True)
class ChainDesignInputs:
    """``softbot design chain``'s inputs in SI: the targets, the blocks per chain, the candidate IDs, each
    block's angle choices (rad), the voltages tried for free targets (V), and the search's options."""

    targets: list[Any]  # studies.design_inputs.TipTarget
    blocks: int
    ids: list[int]
    phis: list[list[float]]
    voltages: np.ndarray
    custom: bool
    dir_scale: float
    top: int
    max_chains: int
    beam: int
    prove: bool
    max_nodes: int


def read_design_chain(given: Mapping[str, Any]) -> ChainDesignInputs:
    """The fields by ``CHAIN_DEFAULTS``' names (``target``: a list of target strings; ``from``: ``--from``);
    a missing one (None) takes the command's default. Refusals name the command's option (``--blocks``)."""
    from softbot.analyses.design.design_inputs import parse_id_set, parse_phi_choices, parse_targets
    from softbot.units import parse_quantity, voltage_ramp

    def get(name: str) -> Any:
        return _given(given, name, CHAIN_DEFAULTS)

    targets = parse_targets(get("target"))
    m = bounded(whole(get("blocks"), "--blocks"), "--blocks", 1, 8)
    top = bounded(whole(get("top"), "--top"), "--top", 1, 100)
    beam = bounded(whole(get("beam"), "--beam"), "--beam")
    max_chains = bounded(whole(get("max_chains"), "--max-chains"), "--max-chains")
    max_nodes = bounded(whole(get("max_nodes"), "--max-nodes"), "--max-nodes")
    ids = parse_id_set(get("from"))
    phis = parse_phi_choices(get("phi"), m)
    grid = voltage_ramp(get("voltage") or "0:2.8:0.1kV")
    if grid[-1] > 2.8e3:
        raise InputError("--voltage", "must stay within 0 to 2.8 kV (the calibrated range)")
    dir_text = get("dir_scale")
    dir_scale = parse_quantity(dir_text, "length", "--dir-scale")
    if dir_scale < 0:
        raise InputError("--dir-scale", f"must be >= 0, got {dir_text!r}")
    return ChainDesignInputs(targets=targets, blocks=m, ids=ids, phis=phis, voltages=grid, custom=bool(get("custom")),
                             dir_scale=dir_scale, top=top, max_chains=max_chains, beam=beam, prove=bool(get("prove")),
                             max_nodes=max_nodes)


def design_chain(i: ChainDesignInputs) -> Any:
    """The search (``studies.design_chain``: JAX, loaded only once the input is accepted)."""
    from softbot.analyses.design.design_chain import design_chain as search

    return search(i.targets, i.blocks, i.ids, i.phis, i.voltages, top_k=i.top, custom=i.custom,
                  dir_scale=i.dir_scale, max_chains=i.max_chains, beam=i.beam, prove=i.prove,
                  max_nodes=i.max_nodes)


@dataclass(frozen=True)
class GripperDesignInputs:
    """``softbot design gripper``'s inputs in SI (angles rad); ``base_gaps`` None entries mean auto."""

    object_mass: float
    object_width: float
    friction: float
    safety: float
    ids: list[int]
    blocks: int
    fingers: list[int]
    base_angles: list[float]
    base_gaps: list[float | None]
    voltages: np.ndarray
    top: int
    verify: int | None


def read_design_gripper(given: Mapping[str, Any]) -> GripperDesignInputs:
    """The fields by ``GRIPPER_DEFAULTS``' names (``from``: the candidate IDs, ``--from``); a missing one
    (None: the explorer sends an empty field so) takes the command's default. Refusals name the command's
    option (``--safety``)."""
    import numpy as np

    from softbot.analyses.design.design_inputs import parse_id_set
    from softbot.units import parse_quantity, parse_range, voltage_ramp

    def get(name: str) -> Any:
        return _given(given, name, GRIPPER_DEFAULTS)

    mass = parse_quantity(get("object_mass"), "mass", "--object-mass")
    width = parse_quantity(get("object_width"), "length", "--object-width")
    mu = parse_quantity(get("friction"), "dimensionless", "--friction")
    safety = parse_quantity(get("safety"), "dimensionless", "--safety")
    for v, f in ((mass, "--object-mass"), (width, "--object-width"), (mu, "--friction")):
        if not v > 0:
            raise InputError(f, f"must be > 0, got {v:g}")
    if not safety >= 1:
        raise InputError("--safety", f"must be >= 1, got {safety:g}")
    m = bounded(whole(get("blocks"), "--blocks"), "--blocks", 2, 4)
    top = bounded(whole(get("top"), "--top"), "--top", 1, 50)
    ids = parse_id_set(get("from"))
    text = str(get("fingers"))
    try:
        fingers = [int(x) for x in text.split(",")]
    except ValueError:
        raise InputError("--fingers", f"{text!r} must be finger counts, e.g. 2,3") from None
    for n in fingers:
        bounded(n, "--fingers", 1, 8)
    angle_text = get("base_angle")
    betas = parse_range(angle_text, "angle", "--base-angle")
    if np.any((betas < 0) | (betas >= np.pi / 2)):
        raise InputError("--base-angle", f"must be in [0, 90) deg, got {angle_text!r}")
    gap_text = get("base_gap")
    gaps: list[float | None]
    if str(gap_text).strip() == "auto":
        gaps = [None]
    else:
        gv = parse_range(gap_text, "length", "--base-gap")
        if np.any(gv <= 0):
            raise InputError("--base-gap", f"must be > 0, got {gap_text!r}")
        gaps = [float(x) for x in gv]
    volts = voltage_ramp(get("voltage"))
    verify = get("verify")
    if verify is not None:
        verify = bounded(whole(verify, "--verify"), "--verify")
    return GripperDesignInputs(object_mass=mass, object_width=width, friction=mu, safety=safety, ids=ids, blocks=m,
                               fingers=fingers, base_angles=[float(b) for b in betas], base_gaps=gaps,
                               voltages=volts, top=top, verify=verify)


def design_gripper(i: GripperDesignInputs) -> Any:
    """The search (``studies.design_gripper``: JAX, loaded only once the input is accepted)."""
    from softbot.analyses.design.design_gripper import design_gripper as search

    return search(i.object_mass, i.object_width, i.friction, i.safety, i.ids, i.blocks, i.fingers, i.base_angles,
                  i.base_gaps, i.voltages, top_k=i.top, verify=i.verify)
