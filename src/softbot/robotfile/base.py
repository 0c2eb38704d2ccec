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


def input_error(exc: ValidationError, where: str = "") -> InputError:
    """The first problem of a pydantic validation as one InputError naming its place.

    ``where`` is the place of the validated table: dotted onto the field's location
    (``feet.0`` + ``friction``), or, ending in a space, a prefix (``"block 4: "`` + ``lambda1``)."""
    err = exc.errors()[0]
    loc = ".".join(str(p) for p in err.get("loc", ()))
    if where.endswith(" "):
        place = f"{where}{loc or 'input'}"
    else:
        place = ".".join(p for p in (where, loc) if p) or "file"
    msg = err.get("msg", "invalid")
    if err.get("type") == "extra_forbidden":
        msg = "unknown key (a typo?)"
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
