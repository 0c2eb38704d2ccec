"""What ``softbot fit`` reads (softbot.studies.engines.fit): the outputs it can target (``output_info``,
``evaluate``: the robot kind's outputs in SI), the parameters it frees (``Parameter``: a field of the robot file
by name) and the targets (``parse_target``: ``name=value unit [± sigma unit]``).
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from softbot.errors import InputError
from softbot.robotfile.document import resolve_name, with_values
from softbot.robotfile.frame_robot import load as load_frame_robot
from softbot.studies.kinds.registry import Kind, kind_of, output_named
from softbot.units import Q_, SI_UNITS, parse_quantity


# ------------------------------------------------------------------------------------------ outputs
@dataclass(frozen=True)
class OutputInfo:
    group: str  # the robot kind whose output it is
    unit: str  # the output's own unit (softbot.studies.kinds.registry); the fit works in SI
    description: str
    name: str = ""  # the kind's name for it (a target may be written with an alias: f1 for f1_hz)

    @property
    def dimension(self) -> str:
        """The dimension ``parse_quantity`` reads a target of this output in ("" where none fits)."""
        if not self.unit:
            return "dimensionless"
        for dim, si in SI_UNITS.items():
            if si and Q_(1.0, si).dimensionality == Q_(1.0, self.unit).dimensionality:
                return dim
        return ""


def output_info(name: str, kind: Kind | None = None) -> OutputInfo:
    """What an output name (or alias) means, from the registry of kinds, or from the robot file's
    ``kind`` where it is known (InputError for an unknown one, naming that kind's outputs)."""
    if kind is None:
        kind, o = output_named(name)
    else:
        check_output(kind, name)
        o = kind.output(name)
    return OutputInfo(kind.name, o.unit, o.description, o.canonical(name))


def check_output(kind: Kind, name: str) -> None:
    """``name`` an output of the robot file's ``kind``; else InputError naming ``--target``: the kind
    that has it, or (none has) this kind's outputs."""
    if any(o.matches(name) for o in kind.outputs):
        return
    try:
        other, _ = output_named(name)
    except InputError:
        kind.output(name)  # raises, listing this kind's outputs
        raise
    raise InputError("--target", f"{name!r} is an output of a {other.name} robot ({other.description}); "
                     f"this robot file is a {kind.name} robot")


# the outputs with exact derivatives (jacobian_implicit): the modes and the static drive
_MODE = re.compile(r"^f(\d+)_hz$")
_STATIC = ("drive_force_n", "drive_stiffness", "modal_mass")


def _implicit(name: str) -> bool:
    info = output_info(name)
    return info.group in ("frame", "walker") and (_MODE.match(info.name) is not None or info.name in _STATIC)


def _frame_robot(doc: dict[str, Any]) -> Any:
    return load_frame_robot(doc)


def _n_modes(names: Sequence[str]) -> int:
    canon = [output_info(n).name for n in names]
    ks = [int(m.group(1)) for n in canon if (m := _MODE.match(n))]
    if "modal_mass" in canon:
        ks.append(1)
    return max(ks) if ks else 0


def evaluate(doc: dict[str, Any], names: Sequence[str]) -> dict[str, float]:
    """The named outputs (SI) of one robot document: its kind's outputs, each converted from its own
    unit (``theta1_deg`` in rad, ``speed_mm_s`` in m/s)."""
    kind = kind_of(doc)
    for n in names:
        check_output(kind, n)
    out = kind.evaluate(doc, names)
    res: dict[str, float] = {}
    for n in names:
        v = float(out[n])
        if not math.isfinite(v):
            raise InputError("--target", f"{n}: this robot has no finite value of it ({kind.output(n).description})")
        res[n] = v * kind.output(n).si_factor()
    return res


# --------------------------------------------------------------------------------------- parameters
@dataclass(frozen=True)
class Parameter:
    name: str  # as given
    path: str  # dotted path in the document
    value: float  # SI (base units), as in the file
    unit: str  # pint base-unit string ("" for a plain number)


def parameter(doc: dict[str, Any], name: str) -> Parameter:
    try:
        path = resolve_name(doc, name)
    except InputError as exc:
        raise InputError(f"--free {name}", exc.message) from None
    node: Any = doc
    for key in path.split("."):
        node = node[key]
    if isinstance(node, bool):
        raise InputError(f"--free {name}", f"field {path} is not numeric")
    if isinstance(node, int | float):
        return Parameter(name, path, float(node), "")
    try:
        q: Any = Q_(str(node)).to_base_units()
    except Exception:
        raise InputError(f"--free {name}", f"field {path} = {node!r} is not a quantity") from None
    return Parameter(name, path, float(q.magnitude), str(q.units) if not q.dimensionless else "")


def _text(p: Parameter, v: float) -> Any:
    return float(v) if not p.unit else f"{float(v)!r} {p.unit}"


def with_parameters(doc: dict[str, Any], params: Sequence[Parameter], values: Sequence[float]) -> dict[str, Any]:
    return with_values(doc, {p.path: _text(p, v) for p, v in zip(params, values, strict=True)})


# ------------------------------------------------------------------------------------------ targets
@dataclass(frozen=True)
class Target:
    name: str
    value: float  # SI
    sigma: float  # SI
    text: str


_SPLIT = re.compile(r"\s*(?:±|\+-|\+/-)\s*")


def _default_sigma(text: str, value_si: float) -> float:
    """Half a unit of the last written digit, converted like the value."""
    m = re.match(r"^\s*[-+]?(\d*)(?:\.(\d*))?(?:[eE]([-+]?\d+))?", text)
    if not m:
        return abs(value_si) * 1e-3
    decimals = len(m.group(2) or "")
    exp = int(m.group(3) or 0)
    number = float(m.group(0))
    if number == 0:
        return 0.5 * 10.0 ** (exp - decimals)
    return abs(value_si) * 0.5 * 10.0 ** (exp - decimals) / abs(number)


def parse_target(text: str, kind: Kind | None = None) -> Target:
    """A ``--target`` text, ``name=value unit [± sigma unit]``; with the robot file's ``kind``, a name
    that kind has no output of is refused naming its own outputs (without it, every kind's)."""
    field_ = f"--target {text}"
    if "=" not in text:
        raise InputError("--target", f"{text!r} must be NAME=VALUE with a unit, e.g. 'f1=22.79 Hz'")
    name, rhs = (s.strip() for s in text.split("=", 1))
    info = output_info(name, kind)
    parts = _SPLIT.split(rhs)
    if len(parts) > 2:
        raise InputError(field_, "give at most one uncertainty: 'VALUE unit ± SIGMA unit'")
    dim = info.dimension

    def q(s: str) -> float:
        if not dim:  # a unit no dimension of softbot.units names (a speed): read with pint
            try:
                return float(Q_(s).to(info.unit).to_base_units().magnitude)
            except Exception:
                raise InputError(field_, f"{s!r} is not a quantity in {info.unit} (e.g. '4.7 {info.unit}')") from None
        return parse_quantity(s, dim, field_)

    value = q(parts[0])
    if len(parts) == 2:
        sig_text = parts[1]
        if re.match(r"^\s*[-+]?(\d+(\.\d*)?|\.\d+)([eE][-+]?\d+)?\s*$", sig_text) and dim != "dimensionless":
            unit = re.sub(r"^\s*[-+]?(\d+(\.\d*)?|\.\d+)([eE][-+]?\d+)?", "", parts[0]).strip()
            sig_text = f"{sig_text} {unit}"
        sigma = abs(q(sig_text))
    else:
        sigma = _default_sigma(parts[0], value)
    if not sigma > 0:
        raise InputError(field_, "the uncertainty must be positive")
    return Target(name, value, sigma, text)
