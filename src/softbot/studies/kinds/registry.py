"""The one registry of robot kinds: each a ``Kind`` that reads its robot document into SI model
objects, lists its outputs once (``Output``: name, unit, description, compute) and names its
validity envelope.

A kind is decided once, when the document is read (``softbot.robotfile.document.kind_name``): a
frame file with a ``[walk]`` table is a ``walker``, a chain file with ``[gripper]``/``[object]``
tables a ``gripper``. ``sweep`` records a kind's ``default`` outputs, ``fit`` targets any of them
(converted to SI through the output's unit), ``design`` optimises one of them and the CLI names them
the same; an output's value is in its declared ``unit`` (a pint unit), which is never guessed from
its name. Names a user typed before the outputs were one list stay accepted (``aliases``: ``f1``
for ``f1_hz``, ``chain.tip_x`` for ``tip_x_mm``, ``walk.speed_mm_s`` for ``speed_mm_s``).

The kinds' compute modules (``frame_answers``, ``walking``, ``chain_outputs``) are imported when a
document is evaluated, not here: the CLI refuses an unknown kind, or an unknown output, through this
registry before JAX is imported. ``KINDS`` is read-only; a program adds a kind of its own with
``with_kind`` (a new registry), not by changing this one.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

from softbot import validity
from softbot.errors import InputError
from softbot.robotfile.document import kind_name

Value = float | bool


@dataclass(frozen=True)
class Output:
    """One output of a kind. ``compute(answers)`` gives its value in ``unit`` (a pint unit, "" for a
    plain number or a yes/no), or None where this robot has none (a frame without a ``[rayleigh]``
    table has no ``f_rayleigh_hz``). A name with ``{j}`` is a family (one per mode, one per block):
    ``compute`` gives the sequence, named j = 1, 2, ..."""

    name: str
    unit: str
    description: str
    compute: Callable[[Any], Any]
    default: bool = True  # recorded by a sweep point (the others are asked for by name: fit, design)
    aliases: tuple[str, ...] = ()

    def matches(self, name: str) -> bool:
        return any(_alias_pattern(n).match(name) for n in (self.name, *self.aliases))

    def canonical(self, name: str) -> str:
        """The output's own name for ``name`` (one of its names or aliases; a family member keeps its j)."""
        for n in (self.name, *self.aliases):
            m = _alias_pattern(n).match(name)
            if m:
                return self.name.replace("{j}", m.group(1)) if "{j}" in n else self.name
        raise KeyError(name)

    def si_factor(self) -> float:
        """The factor from ``unit`` to SI base units (1 for a plain number)."""
        from softbot.units import Q_

        return float(Q_(1.0, self.unit).to_base_units().magnitude) if self.unit else 1.0


def _alias_pattern(name: str) -> re.Pattern[str]:
    return re.compile("^" + re.escape(name).replace(r"\{j\}", r"([1-9]\d*)") + "$")


@dataclass(frozen=True)
class Kind:
    """A robot kind: ``read(doc)`` the SI model of a document (InputError on bad input),
    ``answers(doc)`` the object its outputs are computed from (analyses run when an output asks),
    ``outputs`` its outputs, ``envelope`` its validity family."""

    name: str
    read: Callable[[dict[str, Any]], Any]
    answers: Callable[[dict[str, Any], int], Any]  # (document, modes wanted) -> answers
    outputs: tuple[Output, ...]
    envelope: validity.Envelope
    description: str = ""
    inner: Any = None  # the batched inner-axis evaluator (walking robots): softbot.studies.kinds.walk_answers

    def output(self, name: str) -> Output:
        """The output ``name`` (or an alias) stands for; InputError naming the known ones."""
        for o in self.outputs:
            if o.matches(name):
                return o
        known = ", ".join(o.name for o in self.outputs)
        raise InputError("--target", f"the {self.name} robot has no output {name!r}; outputs: {known}")

    def evaluate(self, doc: dict[str, Any], names: Iterable[str] | None = None) -> dict[str, Value]:
        """The named outputs (default: the ``default`` ones), each in its own unit, keyed by the name
        asked for; an output this robot has none of is left out."""
        wanted = None if names is None else list(names)
        chosen = [o for o in self.outputs if o.default] if wanted is None else [self.output(n) for n in wanted]
        js = [int(m.group(1)) for n in (wanted or []) if (m := _first_j(self.output(n), n))]
        modes = max(js) if js else 2  # fit asks for the modes it targets; a sweep point records two
        a = self.answers(doc, modes)
        out: dict[str, Value] = {}
        for o in dict.fromkeys(chosen):
            v = o.compute(a)
            if v is None:
                continue
            if "{j}" in o.name:
                for j, x in enumerate(v, start=1):
                    out[o.name.format(j=j)] = _plain(x)
            else:
                out[o.name] = _plain(v)
        if wanted is None:
            return out
        res: dict[str, Value] = {}
        for n in wanted:
            key = self.output(n).canonical(n)
            if key not in out:
                raise InputError("--target", f"this {self.name} robot has no {key!r} (see the output's description: "
                                 f"{self.output(n).description})")
            res[n] = out[key]
        return res

    def units(self, names: Iterable[str]) -> dict[str, str]:
        """The unit of each recorded output name (family members included)."""
        out = {}
        for n in names:
            try:
                out[n] = self.output(n).unit
            except InputError:
                continue
        return out


def _first_j(o: Output, name: str) -> re.Match[str] | None:
    for n in (o.name, *o.aliases):
        if "{j}" in n and (m := _alias_pattern(n).match(name)):
            return m
    return None


def _plain(x: Any) -> Value:
    import numpy as np

    if isinstance(x, bool | np.bool_):
        return bool(x)
    return float(x)


# ------------------------------------------------------------------------------------ the kinds
def _frame_read(doc: dict[str, Any]) -> Any:
    from softbot.robotfile.frame_robot import load

    return load(doc)


def _frame_answers(doc: dict[str, Any], n_modes: int) -> Any:
    from softbot.studies.kinds.frame_answers import FrameAnswers

    return FrameAnswers(_frame_read(doc), n_modes)


def _walker_read(doc: dict[str, Any]) -> Any:
    from softbot.robotfile.walker import load_walking_robot

    return load_walking_robot(doc)


def _walker_answers(doc: dict[str, Any], n_modes: int) -> Any:
    from softbot.studies.kinds.walk_answers import WalkAnswers

    return WalkAnswers(doc, n_modes)


def _chain_read(doc: dict[str, Any]) -> Any:
    from softbot.robotfile.chain import read_chain

    return read_chain(doc)


def _chain_answers(doc: dict[str, Any], n_modes: int) -> Any:
    from softbot.studies.kinds.chain_outputs import ChainAnswers

    return ChainAnswers(_chain_read(doc))


def _gripper_read(doc: dict[str, Any]) -> Any:
    from softbot.robotfile.chain import read_gripper

    return read_gripper(doc, {})


def _gripper_answers(doc: dict[str, Any], n_modes: int) -> Any:
    from softbot.studies.kinds.chain_outputs import GripperAnswers

    return GripperAnswers(_gripper_read(doc))


def _walking_inner() -> Any:
    from softbot.studies.kinds import walk_answers as walking

    return walking


FRAME_OUTPUTS = (
    Output("f{j}_hz", "Hz", "natural frequency of mode j (frame FEM)", lambda a: a.frequencies_hz(),
           aliases=("f{j}",)),
    Output("mode1_symmetric", "", "mode 1 is symmetric about the mirror plane", lambda a: a.mode1_symmetric()),
    Output("f_rayleigh_hz", "Hz", "Rayleigh's quotient of the [rayleigh] reduced model, its own transverse",
           lambda a: a.f_rayleigh(), aliases=("f_rayleigh",)),
    Output("peak_freq_hz", "Hz", "drive frequency of the Eq. 17 speed peak on the file's sweep grid",
           lambda a: a.response("peak_freq_hz")),
    Output("peak_speed_m_s", "m/s", "peak of v = dx f on the file's sweep grid",
           lambda a: a.response("peak_speed_m_s")),
    Output("peak_at_edge", "", "the speed peak sits at an end of the file's sweep",
           lambda a: a.response("peak_at_edge")),
    Output("drive_force_n", "N", "drive amplitude that gives the file's static stroke", lambda a: a.drive_force(),
           aliases=("drive_force",)),
    Output("drive_stiffness", "N/m", "drive force per unit of the measured static stroke",
           lambda a: a.drive_stiffness(), default=False),
    Output("modal_mass", "kg", "drive_stiffness / (2 pi f1)^2: mode 1's mass referred to the drive's measure",
           lambda a: a.modal_mass(), default=False),
    Output("f_rayleigh_normal_hz", "Hz", "[rayleigh] model, transverse = normal", lambda a: a.f_rayleigh("normal"),
           default=False, aliases=("f_rayleigh_normal",)),
    Output("f_rayleigh_printed_hz", "Hz", "[rayleigh] model, Eq. 6 as printed", lambda a: a.f_rayleigh("printed"),
           default=False, aliases=("f_rayleigh_printed",)),
    Output("peak_freq_vertex_hz", "Hz", "frequency of the Eq. 17 speed peak: the vertex of the parabola through "
           "the grid's peak (varies smoothly: fit's target)", lambda a: a.vertex()[0], default=False,
           aliases=("peak_freq",)),
    Output("peak_speed_vertex_m_s", "m/s", "the speed at that vertex", lambda a: a.vertex()[1], default=False,
           aliases=("peak_speed",)),
)


def _gait(name: str, unit: str, description: str, default: bool = True) -> Output:
    return Output(name, unit, description, lambda a: a.gait_outputs()[name], default=default,
                  aliases=(f"walk.{name}",))


WALK_OUTPUTS = (
    _gait("speed_mm_s", "mm/s", "mean speed over the measured cycles"),
    _gait("speed_spread_mm_s", "mm/s", "cycle-to-cycle standard deviation of the speed"),
    _gait("speed_sem_mm_s", "mm/s", "standard error of the mean speed"),
    _gait("cycle_sensitivity", "", "relative change of the speed with the averaging length"),
    _gait("dt_sensitivity", "", "relative change of the speed with half the time step"),
    _gait("step_um", "um", "step per cycle, mean over the feet"),
    _gait("step_positive_um", "um", "forward part of the step per cycle, mean over the feet"),
    _gait("step_negative_um", "um", "backward part of the step per cycle, mean over the feet"),
    _gait("flight_fraction", "", "largest fraction of the time a foot is off the ground"),
    _gait("flight_height_um", "um", "highest lift of the body in flight"),
    _gait("jumping", "", "the robot leaves the ground with all feet"),
    _gait("steady", "", "the gait is periodic over the measured cycles"),
    _gait("above_coercive_field", "", "a piezo patch is driven past its coercive field (flag)"),
    _gait("deflection_not_small", "", "the frame's motion is past small deflection (flag)"),
    _gait("modes_unresolved", "", "the modal basis does not resolve the drive (flag)"),
    _gait("not_converged", "", "the speed moves by more than 10 % with the averaging length or time step"),
    _gait("steps_per_cycle", "", "time steps per drive cycle"),
    _gait("transient_cycles", "", "cycles simulated before the measured ones"),
)

CHAIN_OUTPUTS = (
    Output("theta{j}_deg", "deg", "bending angle of block j at the end of the ramp", lambda a: a.theta_deg(),
           aliases=("chain.theta{j}",)),
    Output("total_theta_deg", "deg", "the chain's total bending angle at the end of the ramp",
           lambda a: a.total_theta_deg(), aliases=("chain.total_theta",)),
    Output("tip_x_mm", "mm", "tip position x at the end of the ramp", lambda a: a.tip_mm(0), aliases=("chain.tip_x",)),
    Output("tip_y_mm", "mm", "tip position y at the end of the ramp", lambda a: a.tip_mm(1), aliases=("chain.tip_y",)),
    Output("tip_z_mm", "mm", "tip position z at the end of the ramp", lambda a: a.tip_mm(2), aliases=("chain.tip_z",)),
    Output("converged", "", "every equilibrium along the ramp converged", lambda a: a.converged()),
    Output("stable", "", "every equilibrium along the ramp is stable", lambda a: a.stable()),
    Output("above_breakdown", "", "a film is above its breakdown field at the end of the ramp",
           lambda a: a.above_breakdown()),
    Output("slack", "", "a film is slack at the end of the ramp", lambda a: a.slack()),
)

GRIPPER_OUTPUTS = (
    Output("grasp_force_n", "N", "grasp force per finger at the end of the ramp", lambda a: a.grasp.grasp_force,
           aliases=("chain.grasp_force", "grasp_force")),
    Output("required_force_n", "N", "grasp force per finger that holds the object", lambda a: a.grasp.required_force),
    Output("touch_voltage_kv", "kV", "voltage at which the fingers touch the object (NaN: never)",
           lambda a: a.touch_voltage_kv(), aliases=("chain.touch_voltage", "touch_voltage")),
    Output("reaches_required", "", "the grasp force reaches the required one", lambda a: a.grasp.reaches_required),
    Output("converged", "", "every grasp equilibrium converged", lambda a: a.grasp.converged),
)

_ALL: tuple[Kind, ...] = (
    Kind("frame", _frame_read, _frame_answers, FRAME_OUTPUTS, validity.FRAME,
         "a frame of beams, springs and masses with a drive (modes, response)"),
    Kind("walker", _walker_read, _walker_answers, WALK_OUTPUTS + FRAME_OUTPUTS, validity.FRAME,
         "a frame robot with feet and a [walk] table (the walking engine); with supports, the frame's outputs too",
         inner=_walking_inner),
    Kind("chain", _chain_read, _chain_answers, CHAIN_OUTPUTS, validity.BLOCKS, "a chain of DEA/NiTi blocks"),
    Kind("gripper", _gripper_read, _gripper_answers, GRIPPER_OUTPUTS, validity.BLOCKS,
         "identical chain fingers grasping an object ([gripper]/[object] tables)"),
)

KINDS: Mapping[str, Kind] = MappingProxyType({k.name: k for k in _ALL})


def with_kind(kind: Kind, registry: Mapping[str, Kind] = KINDS) -> Mapping[str, Kind]:
    """A new read-only registry with ``kind`` added (a program's own kind; ``KINDS`` stays as it is)."""
    return MappingProxyType({**registry, kind.name: kind})


def kind_of(doc: dict[str, Any], registry: Mapping[str, Kind] | None = None) -> Kind:
    """The document's kind (InputError naming the known ones for a kind no one computes)."""
    reg = KINDS if registry is None else registry
    name = kind_name(doc)
    if name not in reg:
        words = sorted({"frame", "chain"} | {k for k in reg if k not in ("walker", "gripper")})
        raise InputError("kind", f"unknown robot kind {doc.get('kind')!r}; known: {', '.join(words)}")
    return reg[name]


def check_kind(doc: dict[str, Any]) -> str:
    """The document's kind's name, refused (InputError) when no kind computes it."""
    return kind_of(doc).name


kind_module = kind_of  # the name design_robot and the walking benchmark know it by


def output_named(name: str, registry: Mapping[str, Kind] | None = None) -> tuple[Kind, Output]:
    """The first kind (in registry order) with an output of that name or alias: for a caller that has
    no robot file's kind (``fit.parse_target`` without one; with one, ``fit_inputs.check_output``)."""
    reg = KINDS if registry is None else registry
    for k in reg.values():
        for o in k.outputs:
            if o.matches(name):
                return k, o
    known = ", ".join(dict.fromkeys(o.name for k in reg.values() for o in k.outputs if k.name != "walker")) + \
        ", and the walking robot's: " + ", ".join(o.name for o in WALK_OUTPUTS)
    raise InputError("--target", f"unknown output {name!r}; known: {known}")


__all__ = ["KINDS", "Kind", "Output", "check_kind", "kind_module", "kind_of", "output_named", "with_kind"]
