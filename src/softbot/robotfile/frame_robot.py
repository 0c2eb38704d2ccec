"""A frame robot file's drive: the frame (``softbot.robotfile.frame``) plus its drive, analysis and
reduced-model tables, read into a ``softbot.models.frame_robot.FrameRobot`` of SI values.

Besides the frame itself a robot file has::

    [drive]
    between = ["D", "D2"]        # a force pair pushing the two nodes apart (an actuator such as a DEA)
    # node = "D", direction = "x"  # or a single nodal force
    static_stroke = "1 mm"       # drive amplitude chosen so the static displacement at `measure` is this
    measure = { between = ["D", "D2"] }   # change of length D–D2; or { node = "D", direction = "x" }
    waveform = "sine"            # or "square" (odd harmonics of the on/off drive)
    harmonics = 25

    [analysis]
    freq = "5:30:0.1 Hz"         # default sweep of `softbot response`
    n_modes = 20                 # modes in the harmonic solver's Ritz basis

What a sweep records for a frame robot is ``softbot.studies.engines.frame_outputs``; its response is
``softbot.analyses.frame_response``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict

from softbot import validity
from softbot.errors import InputError
from softbot.models.actuators import pair_vector
from softbot.models.frame import FrameModel
from softbot.models.frame_robot import FrameDrive, FrameRobot
from softbot.models.rayleigh_arch import RayleighArch
from softbot.robotfile.base import Q, Quantities, Strict, validate
from softbot.robotfile.document import FILE_KINDS, load_robot_file, with_values
from softbot.robotfile.frame import FrameSpec, builder_from_doc
from softbot.units import parse_range


class MeasureSpec(Strict):
    node: str | None = None
    direction: Literal["x", "y", "rotation"] | None = None
    between: list[str] | None = None


class DriveSpec(Strict):
    between: list[str] | None = None
    node: str | None = None
    direction: Literal["x", "y", "rotation"] | None = None
    static_stroke: Q | None = None
    force: Q | None = None
    measure: MeasureSpec
    waveform: Literal["sine", "square"] = "sine"
    harmonics: int = 25


class AnalysisSpec(Strict):
    freq: str = "5:30:0.1 Hz"
    n_modes: int = 20


class RayleighSpec(Strict):
    """Parameters of softbot.models.rayleigh_arch (the paper's six-sub-system quotient)."""

    model: Literal["six-subsystem arch"]
    Y: Q
    width: Q
    thickness: Q
    span: Q | None = None
    rise: Q | None = None
    c: Q
    L: Q
    mu1: Q
    mu2: Q
    mu3: Q
    mu4: Q
    mu5: Q
    k2: Q
    # these default to the [parameters] of the same name (span, rise, payload, L_AB, L_BD), so that
    # `--set payload=9g` changes the frame and the reduced model alike
    lumped_mass: Q | None = None
    L_AB: Q | None = None
    L_BD: Q | None = None
    transverse: Literal["normal", "printed", "paper"] = "normal"  # "paper": old name of "printed"
    AB: Literal["outward", "inward"] = "outward"  # direction of A from B (Eq. 10b: outward)


class RobotExtras(BaseModel):
    model_config = ConfigDict(extra="ignore")
    drive: DriveSpec | None = None
    analysis: AnalysisSpec = AnalysisSpec()
    rayleigh: RayleighSpec | None = None


_TOP_KEYS = set(FrameSpec.model_fields) | {"drive", "analysis", "rayleigh", "actuators", "feet", "walk"}


def load(doc: dict[str, Any]) -> FrameRobot:
    """Validate a ``kind = "frame"`` robot document and assemble its frame (InputError on bad input)."""
    unknown = sorted(k for k in doc if not k.startswith("__") and k not in _TOP_KEYS)
    if unknown:
        raise InputError(unknown[0], f"unknown top-level key; known: {', '.join(sorted(_TOP_KEYS))}")
    fb, spec, q = builder_from_doc(doc)
    extras: RobotExtras = validate(
        RobotExtras, {k: v for k, v in doc.items() if k in ("drive", "analysis", "rayleigh")}
    )
    if extras.analysis.n_modes < 1:
        raise InputError("analysis.n_modes", "must be at least 1")
    model = fb.build()
    return FrameRobot(
        name=spec.name,
        model=model,
        drive=None if extras.drive is None else _drive(extras.drive, model, q),
        freq=frequency_range(extras.analysis.freq, "analysis.freq"),
        n_modes=extras.analysis.n_modes,
        rayleigh=None if extras.rayleigh is None else _rayleigh(extras.rayleigh, q),
        q=q,
    )


def read_frame_file(path: str | Path, sets: dict[str, str]) -> FrameRobot:
    """The frame robot of the file at ``path`` with ``sets`` applied (``softbot modes``/``response`` and
    the explorer's); a file of another kind is refused, naming the kinds a file may be."""
    doc = with_values(load_robot_file(path), sets)
    if doc.get("kind") != "frame":
        if doc.get("kind") not in FILE_KINDS:
            raise InputError("kind", f"unknown robot kind {doc.get('kind')!r}; known: {', '.join(sorted(FILE_KINDS))}")
        raise InputError("kind", f'this command needs a frame robot (kind = "frame"), got {doc.get("kind")!r}')
    return load(doc)


def frequency_range(text: str, field: str = "--freq") -> np.ndarray:
    """A frequency sweep "start:stop:step unit" (or a list) in Hz, all positive."""
    freq = parse_range(text, "frequency", field)
    if freq.size == 0:
        raise InputError(field, "no frequencies")
    validity.FRAME.check({"drive_frequency": freq}, {"drive_frequency": field})
    return freq


def _drive(d: DriveSpec, m: FrameModel, q: Quantities) -> FrameDrive:
    if d.harmonics < 1:
        raise InputError("drive.harmonics", "must be at least 1")
    if d.static_stroke is None and d.force is None:
        raise InputError("drive", "give static_stroke (drive set from the static displacement) or force")
    if d.between is not None:
        pattern = pair_vector(m, d.between, "drive.between")
    elif d.node is None or d.direction is None:
        raise InputError("drive", "give between = [a, b] or node and direction")
    else:
        pattern = m.load({(d.node, d.direction): 1.0})
    g = d.measure
    measure: int | np.ndarray
    if g.between is not None:
        measure = pair_vector(m, g.between, "drive.measure.between")
    elif g.node is None or g.direction is None:
        raise InputError("drive.measure", "give node and direction, or between = [a, b]")
    else:
        measure = m.dof(g.node, g.direction)
    stroke = None
    if d.static_stroke is not None:
        stroke = q(d.static_stroke, "length", "drive.static_stroke")
        if not stroke > 0:
            raise InputError("drive.static_stroke", "must be positive")
    force = None if d.force is None else q(d.force, "force", "drive.force")
    return FrameDrive(pattern=pattern, measure=measure, static_stroke=stroke, force=force,
                      waveform=d.waveform, harmonics=d.harmonics)


def _rayleigh(r: RayleighSpec, q: Quantities) -> RayleighArch:
    """The ``[rayleigh]`` table's reduced model (softbot.models.rayleigh_arch), in SI."""

    def par(value: Q | None, name: str, dim: str, field: str) -> float:
        if value is None:
            if name not in q.parameters:
                raise InputError(f"rayleigh.{field}", f"missing: give it here or as [parameters] {name}")
            value = name
        return q(value, dim, f"rayleigh.{field}")

    mpl = "mass_per_length"
    vals = {
        "Y": q(r.Y, "pressure", "rayleigh.Y"),
        "width": q(r.width, "length", "rayleigh.width"),
        "thickness": q(r.thickness, "length", "rayleigh.thickness"),
        "l": par(r.span, "span", "length", "span"),
        "h": par(r.rise, "rise", "length", "rise"),
        "c": q(r.c, "dimensionless", "rayleigh.c"),
        "L": q(r.L, "length", "rayleigh.L"),
        **{f"mu{i}": q(getattr(r, f"mu{i}"), mpl, f"rayleigh.mu{i}") for i in range(1, 6)},
        "k2": q(r.k2, "stiffness", "rayleigh.k2"),
        "payload": par(r.lumped_mass, "payload", "mass", "lumped_mass"),
        "L_AB": par(r.L_AB, "L_AB", "length", "L_AB"),
        "L_BD": par(r.L_BD, "L_BD", "length", "L_BD"),
    }
    for k, v in vals.items():
        if v < 0 or (k not in ("payload",) and v == 0):
            raise InputError(f"rayleigh.{k}", f"must be positive, got {v:g}")
    if not 0 < vals["c"] < 0.5:
        raise InputError("rayleigh.c", "must lie in (0, 0.5): E sits between D and F")
    return RayleighArch(**vals, transverse=r.transverse, AB=r.AB)
