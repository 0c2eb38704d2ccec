"""The robot-file base every kind's schema shares: the strict model ``Strict``, the
quantity-or-parameter field type ``Q``, pydantic validation that turns the first problem into one
``InputError`` naming its place, and ``Quantities``, which reads a field as a unit string or the name
of a ``[parameters]`` entry."""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel, ConfigDict, ValidationError

from softbot.errors import InputError
from softbot.units import parse_quantity

Q = str | float | int


class Strict(BaseModel):
    """A table of a robot file: unknown keys are refused (typos), ``from`` may be written for ``from_``."""

    model_config = ConfigDict(extra="forbid", populate_by_name=True)


_SCALARS = ("str", "int", "float", "bool")


def _branch_fits(tag: str, value: Any) -> bool:
    """Whether a union branch (pydantic's tag in an error's location: ``int``, ``CustomBlockSpec``,
    ``list[...]``) is the one a value of this type was meant for."""
    if isinstance(value, dict):
        return tag not in _SCALARS and not tag.startswith(("list[", "dict["))
    if isinstance(value, list):
        return tag.startswith("list[")
    return tag in _SCALARS


def _model_names() -> set[str]:
    out: set[str] = set()
    todo = list(BaseModel.__subclasses__())
    while todo:
        c = todo.pop()
        out.add(c.__name__)
        todo.extend(c.__subclasses__())
    return out


def _is_tag(segment: Any, models: set[str]) -> bool:
    return isinstance(segment, str) and (segment in _SCALARS or segment.startswith(("list[", "dict["))
                                         or segment in models)


def _problem(errors: list[Any]) -> tuple[tuple[Any, ...], Any]:
    """The error to report, its location without union tags. Where a field is a union (a block is a
    design ID or a table), pydantic reports every branch, the scalar's first: a table with a key missing
    read as "blocks.1.int: Input should be a valid integer". The branch the value's type fits is taken
    instead (the table's "blocks.1.L: missing"), and the tag is dropped from the place."""
    models = _model_names()
    err = errors[0]
    i = 0
    while i < len(err["loc"]):
        loc = tuple(err["loc"])
        same = [e for e in errors if tuple(e["loc"][:i]) == loc[:i] and len(e["loc"]) > i]
        if _is_tag(loc[i], models) and len({e["loc"][i] for e in same if _is_tag(e["loc"][i], models)}) > 1:
            # the value itself is the input of an error that ends at a branch's tag (a scalar branch's);
            # without one, the first error's branch is kept rather than a guess from a missing value
            ends = [e for e in same if tuple(e["loc"]) == tuple(e["loc"][:i]) + (e["loc"][i],)]
            fit = [e for e in same if ends and _is_tag(e["loc"][i], models)
                   and _branch_fits(e["loc"][i], ends[0].get("input"))]
            tag = (fit[0] if fit else err)["loc"][i]
            errors = [{**e, "loc": tuple(e["loc"][:i]) + tuple(e["loc"][i + 1:])} for e in same
                      if e["loc"][i] == tag]
            err = errors[0]
            continue
        i += 1
    return tuple(err["loc"]), err


def input_error(exc: ValidationError, where: str = "") -> InputError:
    """The first problem of a pydantic validation as one InputError naming its place.

    ``where`` is the place of the validated table: dotted onto the field's location
    (``feet.0`` + ``friction``), or, ending in a space, a prefix (``"block 4: "`` + ``lambda1``)."""
    where_loc, err = _problem(list(exc.errors()))
    loc = ".".join(str(p) for p in where_loc)
    if where.endswith(" "):
        place = f"{where}{loc or 'input'}"
    else:
        place = ".".join(p for p in (where, loc) if p) or "file"
    msg = err.get("msg", "invalid")
    if err.get("type") == "extra_forbidden":
        msg = "unknown key (a typo?)"
    elif err.get("type") == "missing":
        msg = "missing"
    elif isinstance(got := err.get("input"), int | float | str) and not isinstance(got, bool):
        msg = f"{msg} (got {got!r})"
    return InputError(place, msg)


def validate(cls: type[BaseModel], data: Any, where: str = "") -> Any:
    """pydantic validation with the first problem as one InputError naming its place."""
    try:
        return cls.model_validate(data)
    except ValidationError as exc:
        raise input_error(exc, where) from None


class Quantities:
    """Reads quantities of a document: unit strings or names of ``[parameters]`` entries."""

    def __init__(self, parameters: dict[str, Q]):
        self.parameters = parameters

    def __call__(self, value: Q | None, dimension: str, field: str, default: float | None = None) -> float:
        if value is None:
            if default is None:
                raise InputError(field, f"missing (a {dimension})")
            return default
        if isinstance(value, str) and value.strip() in self.parameters:
            name = value.strip()
            return parse_quantity(self.parameters[name], dimension, f"parameters.{name}")
        return parse_quantity(value, dimension, field)
