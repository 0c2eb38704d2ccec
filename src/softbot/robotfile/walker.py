"""Walking robots in a robot file: a frame robot file (``kind = "frame"``) with actuators, feet and a
drive, read into a ``softbot.models.walker.WalkingRobot``.

Besides the frame (softbot.robotfile.frame) a walking robot file has::

    [[actuators]]
    name = "patch"
    kind = "piezo_patch"              # a bonded piezo patch on a straight member run
    between = ["PL", "PR"]            # the patch ends (on one straight line of members)
    material = "PZT_RONGZHI"          # softbot/data/materials/piezo.toml
    width = "20 mm"
    thickness = "0.2 mm"
    adhesive_shear_modulus = "1 GPa"
    adhesive_thickness = "20 um"
    side = "top"                      # the patch is bonded on the member's +normal side ("bottom": -)
    substrate = "body"                # the section it is bonded to (for the composite and the arm)

    [[actuators]]
    name = "dea"
    kind = "force_pair"               # equal and opposite forces along a-b, amplitude in N
    between = ["D", "D2"]

    [sections.under_patch]            # a member section that carries the patch: composite
    material = "RESIN_8200"
    width = "20 mm"
    thickness = "2 mm"
    bonded_patch = "patch"

    [[feet]]
    node = "FL"
    friction = "spikes"               # an entry of softbot/data/friction (or a [parameters] name
                                      #   holding one: --set pads=...), or a family with
    spike_angle = "spike_angle"       #   spike_angle selecting spikes_30deg ... spikes_60deg
    kinetic_ratio = 1.0               # mu_kinetic / mu_static where only static values are measured

    [walk]
    actuator = "patch"
    amplitude = "voltage"             # V for a patch, N for a force pair
    frequency = "frequency"
    waveform = "sine"                 # "square" (+-1), "onoff" (0/1, a DEA switched) or "dea_sine"
                                      #   (((1 + sin)/2)^2: a DEA's force under a unipolar sine voltage)
    elastic_modes = 8
    contact = "impact"                # or "compliant" (with contact_stiffness)
    restitution = 0.0
    cycles = 130                      # the transient (30 cycles here) and the measured cycles
    measure_cycles = 100              # a gait number is a mean over these (softbot.analyses.gait_stats)
    steps_per_cycle = 400             # a floor: raised where the highest retained mode needs it

Models describe, analyses compute: ``load_walker(doc)`` returns a ``WalkingRobot`` of SI values (the
frame model, the actuator's load vector per unit amplitude, the feet and their friction, the drive
and the engine settings); ``softbot.analyses.gait`` makes it walk.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from softbot import validity
from softbot.components import piezo_patch as pp
from softbot.errors import InputError
from softbot.frictiondata import foot_coefficients
from softbot.laws.contact import contact_law_of
from softbot.laws.waveforms import waveform_of
from softbot.models.actuators import pair_vector, patch_load
from softbot.models.frame import FrameModel
from softbot.models.walker import Foot, WalkingRobot, WalkSettings
from softbot.robotfile.actuators import ActuatorSpec, patch_of
from softbot.robotfile.base import Q, Quantities, Strict, validate
from softbot.robotfile.document import kind_name, load_robot_file, with_values
from softbot.robotfile.frame import SectionSpec, builder_from_doc, section_from_spec
from softbot.robotfile.frame_robot import load as load_frame


class FootSpec(Strict):
    node: str
    friction: str
    spike_angle: Q | None = None
    kinetic_ratio: Q = 1.0


class WalkSpec(Strict):
    actuator: str
    amplitude: Q
    frequency: Q
    waveform: Literal["sine", "square", "onoff", "dea_sine"] = "sine"
    elastic_modes: int = 8
    contact: Literal["impact", "compliant"] = "impact"
    restitution: Q = 0.0
    contact_stiffness: Q | None = None
    cycles: int = 130
    measure_cycles: int = 100
    steps_per_cycle: int = 400
    jump_height: Q = "0.1 mm"


# ------------------------------------------------------------------------------------ the robot
def _friction_choice(i: int, f: FootSpec, q: Quantities) -> tuple[str, float, tuple[str, float] | None]:
    """A foot's friction entry name (a [parameters] name holding one resolved; a spike angle picks
    the family's ``_NNdeg`` entry), its kinetic ratio, and the angle that picked the entry."""
    where = f"feet[{i}]"
    ref = q.parameters.get(f.friction)  # friction = "pads" with [parameters] pads = "<entry>"
    name = ref if isinstance(ref, str) else f.friction
    angle = None
    if f.spike_angle is not None:
        deg = math.degrees(q(f.spike_angle, "angle", f"{where}.spike_angle"))
        if abs(deg - round(deg)) > 1e-6:
            raise InputError(f"{where}.spike_angle", f"measured only at whole angles, got {deg:g} deg")
        name, angle = f"{name}_{round(deg):d}deg", (f"{where}.spike_angle", deg)
    kr = q(f.kinetic_ratio, "dimensionless", f"{where}.kinetic_ratio")
    if not 0 < kr <= 1:
        raise InputError(f"{where}.kinetic_ratio", f"must lie in (0, 1], got {kr:g}")
    return name, kr, angle


def load_walker(doc: dict[str, Any], model: FrameModel, q: Quantities, name: str = "") -> WalkingRobot:
    """The walking robot of a validated frame document (``model`` assembled from it).

    The reading goes down the layers once: the file's tables and their units first (the feet's
    friction choices too), then what they mean on the model (the feet on their nodes, the actuator's
    load vector), the engine's values (contact law, waveform), the frequency's envelope, and last the
    feet's measured friction."""
    if kind_name(doc) != "walker":
        raise InputError("walk", "this robot file has no [walk] table (actuator, amplitude, frequency)")
    acts = [validate(ActuatorSpec, a, f"actuators[{i}]") for i, a in enumerate(doc.get("actuators", []))]
    feet_specs = [validate(FootSpec, f, f"feet[{i}]") for i, f in enumerate(doc.get("feet", []))]
    ws: WalkSpec = validate(WalkSpec, doc["walk"], "walk")
    if not feet_specs:
        raise InputError("feet", "a walking robot needs at least one [[feet]] entry")
    for label, v, lo in (("elastic_modes", ws.elastic_modes, 0), ("cycles", ws.cycles, 2),
                         ("measure_cycles", ws.measure_cycles, 1), ("steps_per_cycle", ws.steps_per_cycle, 20)):
        if v < lo:
            raise InputError(f"walk.{label}", f"must be at least {lo}, got {v}")
    if ws.measure_cycles >= ws.cycles:
        raise InputError("walk.measure_cycles", f"must be fewer than walk.cycles ({ws.cycles})")
    act = _actuator(acts, ws.actuator)
    patch = act.kind == "piezo_patch"
    amp = q(ws.amplitude, "voltage" if patch else "force", "walk.amplitude")
    freq = q(ws.frequency, "frequency", "walk.frequency")
    e = q(ws.restitution, "dimensionless", "walk.restitution")
    if not 0 <= e <= 1:
        raise InputError("walk.restitution", f"must lie in [0, 1], got {e:g}")
    kc = None
    if ws.contact == "compliant":
        kc = q(ws.contact_stiffness, "stiffness", "walk.contact_stiffness")
        if not kc > 0:
            raise InputError("walk.contact_stiffness", "must be positive")
    jh = q(ws.jump_height, "length", "walk.jump_height")
    if not jh > 0:
        raise InputError("walk.jump_height", "must be positive")
    bonded = _bonded(act, doc, q) if patch else None
    choices = [_friction_choice(i, f, q) for i, f in enumerate(feet_specs)]
    _stand(model, [f.node for f in feet_specs])
    where = f"actuators.{act.name}"
    patch_info = None
    if bonded is None:
        vec = pair_vector(model, act.between, f"{where}.between")
    else:
        pt, base, width, thickness = bonded
        vec = patch_load(model, act.between[0], act.between[1], pt, base, width, thickness, act.side,
                         2 * math.pi * freq, where)
        c = pp.piezo_constants(str(act.material))
        patch_info = {"thickness": float(pt.thickness), "coercive_field": c["coercive_field"],
                      "material": act.material, "d31": c["d31"], "Y": c["Y"]}
    settings = WalkSettings(elastic_modes=ws.elastic_modes, contact=contact_law_of(ws.contact, e, kc),
                            cycles=ws.cycles, measure_cycles=ws.measure_cycles, steps_per_cycle=ws.steps_per_cycle)
    waveform = waveform_of(ws.waveform)
    validity.FRAME.check({"drive_frequency": freq}, {"drive_frequency": "walk.frequency"})
    feet = []  # last: the measured friction data
    for i, (f, (fname, kr, angle)) in enumerate(zip(feet_specs, choices, strict=True)):
        mu, source = foot_coefficients(fname, kr, f"feet[{i}].friction", angle)
        feet.append(Foot(node=f.node, friction_name=fname, mu=mu, source=source))
    return WalkingRobot(
        name=name, model=model, drive_vector=vec, amplitude=amp, amplitude_unit=_unit_of(act),
        frequency=freq, waveform=waveform, feet=tuple(feet), settings=settings, jump_height=jh,
        patch=patch_info,
    )


def _actuator(acts: list[ActuatorSpec], name: str) -> ActuatorSpec:
    """The actuator ``walk.actuator`` names, with its two nodes."""
    by_name = {a.name: a for a in acts}
    if name not in by_name:
        raise InputError("walk.actuator", f"no actuator named {name!r}; actuators: {', '.join(by_name) or '(none)'}")
    act = by_name[name]
    if len(act.between) != 2:
        raise InputError(f"actuators.{act.name}.between", "must name two nodes")
    return act


def _bonded(act: ActuatorSpec, doc: dict[str, Any], q: Quantities) -> tuple[Any, Any, float, float]:
    """A piezo patch actuator's patch and the section it is bonded to (its beam section, width, thickness)."""
    where = f"actuators.{act.name}"
    sub_name = act.substrate
    sections = doc.get("sections", {})
    if sub_name is None or sub_name not in sections:
        raise InputError(f"{where}.substrate",
                         f"name the section the patch is bonded to; sections: {', '.join(sections)}")
    sspec: SectionSpec = validate(SectionSpec, sections[sub_name], f"sections.{sub_name}")
    base = section_from_spec(sub_name, sspec, q)
    width = q(sspec.width, "length", f"sections.{sub_name}.width")
    thickness = q(sspec.thickness, "length", f"sections.{sub_name}.thickness")
    return patch_of(act, q, where), base, width, thickness


def _stand(model: FrameModel, nodes: list[str]) -> None:
    """Every foot a node of the model, all on the ground (at the lowest foot's height)."""
    ys = []
    for i, node in enumerate(nodes):
        try:
            ys.append(float(model.xy[model.node_index(node), 1]))
        except InputError:
            raise InputError(f"feet[{i}].node", f"no node named {node!r}") from None
    low = min(ys)
    scale = float(np.ptp(model.xy[:, 0]) + np.ptp(model.xy[:, 1])) or 1.0
    for node, y in zip(nodes, ys, strict=True):
        if y - low > 1e-9 * scale:
            raise InputError("feet", f"every foot must touch the ground: {node} is "
                                     f"{1e3 * (y - low):.3g} mm above the lowest foot")


def free_document(doc: dict[str, Any]) -> dict[str, Any]:
    """The document of the free robot: a walking robot stands on its feet only, so the file's
    ``[[supports]]`` and an imposed symmetry (the boundary conditions of its static and modal
    analyses, e.g. the paper's half model) are dropped; the mirror plane stays for classification."""
    free = {k: v for k, v in doc.items() if k != "supports"}
    if isinstance(doc.get("symmetry"), dict):
        free["symmetry"] = {k: v for k, v in doc["symmetry"].items() if k != "impose"}
    return free


def load_walking_robot(doc: dict[str, Any]) -> WalkingRobot:
    """Validate a walking robot document and assemble its free frame (InputError on bad input)."""
    robot = load_frame(doc)  # validates the whole file as written, top-level keys included
    free = free_document(doc)
    if free == doc:  # nothing to drop: the frame just built is the free one
        model, q = robot.model, robot.q
    else:
        fb, _, q = builder_from_doc(free)
        model = fb.build()
    return load_walker(free, model, q, name=str(doc.get("name", "")))


@dataclass(frozen=True)
class WalkRequest:
    """What ``softbot walk`` asks beyond the file, as typed: drive frequency or range (``freq``), an
    amplitude (``voltage`` for a patch, or ``amplitude`` in the actuator's unit), cycles, time steps
    per cycle, whether the trajectories are kept."""

    freq: str | None = None
    voltage: str | None = None
    amplitude: str | None = None
    cycles: int | None = None
    steps_per_cycle: int | None = None
    trajectories: bool = False


@dataclass(frozen=True)
class WalkOptions:
    """A walk's drive and run, read (SI): frequencies (None: the file's), amplitude, cycles, steps."""

    frequencies: np.ndarray | None
    amplitude: float
    cycles: int | None = None
    steps_per_cycle: int | None = None
    trajectories: bool = False


MAX_FREQUENCIES = 2000


def read_walk(path: str, sets: dict[str, str], request: WalkRequest) -> tuple[WalkingRobot, WalkOptions]:
    """A walking robot file with ``sets`` applied and the request read against it; each refusal names
    its flag or field (the file must be a walking robot's: a frame with a ``[walk]`` table).

    The request is read before the robot is assembled (its amplitude's unit from the actuator the file
    names), so a mistyped flag is refused before the minute-long modal basis; the drive frequencies'
    envelope is the walk's own check (``softbot.studies.kinds.walk_answers.walk``)."""
    check_walk_counts(request.cycles, request.steps_per_cycle)
    doc = with_values(load_robot_file(path), sets)
    if kind_name(doc) != "walker":
        raise InputError("walk", f"{path} has no [walk] table: it is not a walking robot")
    freqs, amp = parse_drive(request.freq, request.voltage, request.amplitude, drive_unit(doc))
    robot = load_walking_robot(doc)
    return robot, WalkOptions(frequencies=freqs, amplitude=robot.amplitude if amp is None else amp,
                              cycles=request.cycles, steps_per_cycle=request.steps_per_cycle,
                              trajectories=request.trajectories)


def drive_unit(doc: dict[str, Any]) -> str:
    """The unit of the drive amplitude: "V" where ``walk.actuator`` names a piezo patch, else "N" (a
    force pair); the actuators and the ``[walk]`` table validated as ``load_walker`` validates them, so a
    file that names no actuator is refused with the same line before its drive is read."""
    acts = [validate(ActuatorSpec, a, f"actuators[{i}]") for i, a in enumerate(doc.get("actuators", []))]
    ws: WalkSpec = validate(WalkSpec, doc["walk"], "walk")
    return _unit_of(_actuator(acts, ws.actuator))


def _unit_of(act: ActuatorSpec) -> str:
    """The drive amplitude's unit of an actuator: V for a piezo patch, N for a force pair."""
    return "V" if act.kind == "piezo_patch" else "N"


def check_walk_counts(cycles: int | None, steps: int | None) -> None:
    """``--cycles`` and ``--steps`` of a walk, refused in one line before any work (the CLI and the explorer)."""
    if cycles is not None and not 2 <= cycles <= 100_000:
        raise InputError("--cycles", f"must be a whole number from 2 to 100000, got {cycles}")
    if steps is not None and not 20 <= steps <= 100_000:
        raise InputError("--steps", f"must be a whole number from 20 to 100000, got {steps}")


def check_frequencies(freqs: np.ndarray | None) -> None:
    """Drive frequencies (``--freq``) in the frame's envelope (``softbot.validity``), at most ``MAX_FREQUENCIES``."""
    if freqs is None:
        return
    validity.FRAME.check({"drive_frequency": freqs}, {"drive_frequency": "--freq"})
    if freqs.size > MAX_FREQUENCIES:
        raise InputError("--freq", f"{freqs.size} frequencies; at most {MAX_FREQUENCIES}")


def read_drive(freq: str | None, voltage: str | None, amplitude: str | None,
               unit: str) -> tuple[np.ndarray | None, float | None]:
    """``--freq`` and ``--voltage`` or ``--amplitude`` of ``softbot walk`` (and the explorer's) for an actuator
    driven in ``unit`` ("V" or "N"): the drive frequencies (one, or a range, each in the frame's envelope, at
    most ``MAX_FREQUENCIES``) and the amplitude, each None where not given (the file's)."""
    freqs, amp = parse_drive(freq, voltage, amplitude, unit)
    check_frequencies(freqs)
    return freqs, amp


def parse_drive(freq: str | None, voltage: str | None, amplitude: str | None,
                unit: str) -> tuple[np.ndarray | None, float | None]:
    """``read_drive`` without the frequencies' envelope (``check_frequencies``)."""
    from softbot.units import parse_quantity, parse_range

    if voltage is not None and amplitude is not None:
        raise InputError("--voltage", "give --voltage or --amplitude, not both")
    freqs = None
    if freq is not None:
        freqs = parse_range(freq, "frequency", "--freq")
        if freqs.size == 0:
            raise InputError("--freq", f"no frequencies in {freq!r}")
    text, field = (voltage, "--voltage") if voltage is not None else (amplitude, "--amplitude")
    if text is None:
        return freqs, None
    if field == "--voltage" and unit != "V":
        raise InputError("--voltage", f"this robot's actuator is driven in {unit}; use --amplitude")
    a = parse_quantity(text, "voltage" if unit == "V" else "force", field)
    if not a >= 0:
        raise InputError(field, f"is an amplitude and must be >= 0, got {text!r}")
    return freqs, float(a)
