"""The ``[[actuators]]`` table of a frame robot file, read into SI objects: a piezo patch's
constants (``patch_of``) and the composite section of a member that carries one
(``section_patch_override``); the loads they put on the frame are ``softbot.models.actuators``."""

from __future__ import annotations

from typing import Any, Literal

from softbot.components import piezo_patch as pp
from softbot.errors import InputError
from softbot.models.actuators import bonded_section
from softbot.models.frame import Section
from softbot.robotfile.base import Q, Quantities, Strict, validate


class ActuatorSpec(Strict):
    name: str
    kind: Literal["piezo_patch", "force_pair"]
    between: list[str]
    material: str | None = None
    width: Q | None = None
    thickness: Q | None = None
    adhesive_shear_modulus: Q | None = None
    adhesive_thickness: Q | None = None
    side: Literal["top", "bottom"] = "top"
    substrate: str | None = None


def patch_of(a: ActuatorSpec, q: Quantities, where: str) -> pp.PiezoPatch:
    if a.material is None:
        raise InputError(f"{where}.material", "a piezo_patch needs a material (e.g. PZT_RONGZHI)")
    try:
        c = pp.piezo_constants(a.material)
    except InputError as exc:
        raise InputError(f"{where}.material", exc.message) from None
    vals = {
        "length": None,
        "width": q(a.width, "length", f"{where}.width"),
        "thickness": q(a.thickness, "length", f"{where}.thickness"),
        "adhesive_shear_modulus": q(a.adhesive_shear_modulus, "pressure", f"{where}.adhesive_shear_modulus"),
        "adhesive_thickness": q(a.adhesive_thickness, "length", f"{where}.adhesive_thickness"),
    }
    for k, v in vals.items():
        if v is not None and not v > 0:
            raise InputError(f"{where}.{k}", f"must be positive, got {v:g}")
    return pp.PiezoPatch(
        length=0.0, width=vals["width"], thickness=vals["thickness"], density=c["density"], Y=c["Y"],
        d31=c["d31"], adhesive_shear_modulus=vals["adhesive_shear_modulus"],
        adhesive_thickness=vals["adhesive_thickness"],
    )


def section_patch_override(name: str, base: Section, spec: Any, doc: dict[str, Any], q: Quantities) -> Section:
    """For ``[sections.X] bonded_patch = "patch"``: the composite section of X with that patch."""
    acts = [validate(ActuatorSpec, a, f"actuators[{i}]") for i, a in enumerate(doc.get("actuators", []))]
    match = [a for a in acts if a.name == spec.bonded_patch]
    if not match or match[0].kind != "piezo_patch":
        raise InputError(f"sections.{name}.bonded_patch", f"no piezo_patch actuator named {spec.bonded_patch!r}")
    width = q(spec.width, "length", f"sections.{name}.width")
    thickness = q(spec.thickness, "length", f"sections.{name}.thickness")
    patch = patch_of(match[0], q, f"actuators.{match[0].name}")
    return bonded_section(base, width, thickness, patch, name)
