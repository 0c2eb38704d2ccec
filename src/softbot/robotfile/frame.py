"""The robot kind ``frame``: the TOML form of a frame (pydantic), turned into a ``FrameBuilder``.

The drive, analysis and reduced-model tables are read by ``softbot.robotfile.frame_robot``, a
walking robot's actuators, feet and ``[walk]`` by ``softbot.robotfile.walker``.

Every quantity is a string with its unit ("20 mm", "2.5 g") or the name of an entry of
``[parameters]`` (so ``--set payload=9g`` changes every field that says ``m = "payload"``)::

    [parameters]
    payload = "0 g"

    [sections.central]                # material from softbot/data/materials, overrides optional
    material = "polystyrene"          # E, nu, density, loss_factor; or give E, nu, rho, A, I
    width = "20 mm"
    thickness = "1.5 mm"

    [curves.arch]                     # shapes: "sinusoidal arch", "parabolic arch"
    shape = "sinusoidal arch"
    start = "D"                       # node at the left foot
    span = "110 mm"
    rise = "25 mm"

    [nodes]
    D = { x = "-55 mm", y = "0 mm" }
    E = { on = "arch", s = "10 mm" }                      # or x = ...
    E2 = { mirror_of = "E" }                              # about the [symmetry] plane
    B = { from = "D", length = "10 mm", tangent_of = "arch", sense = -1 }
    A = { from = "B", dx = "10 mm", dy = "0 mm" }         # or length + angle = "30 deg" (sense = -1: reversed)

    [[members]]
    from = "D"
    to = "E"
    section = "central"
    along = "arch"                    # omit for a straight member
    elements = 4
    theory = "euler_bernoulli"        # or "timoshenko"
    # rigid = true, mass_per_length = "0.1 kg/m"   for a rigid member

    [[springs]]
    between = ["D", "D2"]             # axial; or node = "D" with direction = "x" (to ground)
    k = "29.85 N/m"
    mass = "2.5 g"
    mass_model = "lumped"             # or "consistent"
    kelvin_voigt = { tau_A = "2.94 s**-0.12", tau_B = 1.12, rate = "omega" }   # rate: "f" (default) or
                                      # "omega" = 2 pi f; or { tau = "10 ms" } or { c = "0.1 N*s/m" }

    [[masses]]
    node = "F"
    m = "payload"

    [[supports]]
    node = "D"
    fix = ["y"]

    [symmetry]
    x = "0 mm"                        # impose = "symmetric" | "antisymmetric" for half models
"""

from __future__ import annotations

import math
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from softbot import validity
from softbot.errors import InputError
from softbot.laws.damping import ConstantTau, DampingLaw, RateDependentTau, ViscousDashpot
from softbot.materials import get_material
from softbot.models.frame import FrameBuilder, FrameModel, Section
from softbot.robotfile.actuators import section_patch_override
from softbot.robotfile.base import Q, Quantities, Strict, validate
from softbot.units import ureg


class SectionSpec(Strict):
    material: str | None = None
    width: Q | None = None
    thickness: Q | None = None
    A: Q | None = None
    I: Q | None = None
    E: Q | None = None
    nu: Q | None = None
    rho: Q | None = None
    loss_factor: Q | None = None
    kappa: Q | None = None
    bonded_patch: str | None = None  # a piezo_patch actuator bonded on this section (composite)


class CurveSpec(Strict):
    shape: str
    start: str
    span: Q
    rise: Q


class NodeSpec(Strict):
    x: Q | None = None
    y: Q | None = None
    on: str | None = None
    s: Q | None = None
    from_: str | None = Field(default=None, alias="from")
    dx: Q | None = None
    dy: Q | None = None
    length: Q | None = None
    angle: Q | None = None
    tangent_of: str | None = None
    sense: Literal[-1, 1] = 1
    mirror_of: str | None = None


class MemberSpec(Strict):
    from_: str = Field(alias="from")
    to: str
    section: str | None = None
    along: str | None = None
    elements: int = 1
    theory: Literal["euler_bernoulli", "timoshenko"] = "euler_bernoulli"
    rotary_inertia: bool | None = None
    rigid: bool = False
    mass_per_length: Q | None = None
    name: str = ""


class KelvinVoigtSpec(Strict):
    tau_A: Q | None = None
    tau_B: Q | None = None
    rate: Literal["f", "omega"] = "f"
    tau: Q | None = None
    c: Q | None = None


class SpringSpec(Strict):
    between: list[str] | None = None
    node: str | None = None
    direction: Literal["x", "y", "rotation"] | None = None
    k: Q
    mass: Q | None = None
    mass_model: Literal["consistent", "lumped"] = "consistent"
    kelvin_voigt: KelvinVoigtSpec | None = None
    name: str = ""


class MassSpec(Strict):
    node: str
    m: Q
    inertia: Q | None = None


class SupportSpec(Strict):
    node: str
    fix: list[Literal["x", "y", "rotation"]]


class SymmetrySpec(Strict):
    x: Q
    impose: Literal["symmetric", "antisymmetric"] | None = None


class FrameSpec(BaseModel):
    """A frame robot file; keys other than the frame's own are left to the robot kind."""

    model_config = ConfigDict(extra="allow", populate_by_name=True)
    kind: str = "frame"
    name: str = ""
    parameters: dict[str, Q] = {}
    sections: dict[str, SectionSpec] = {}
    curves: dict[str, CurveSpec] = {}
    nodes: dict[str, NodeSpec]
    members: list[MemberSpec] = []
    springs: list[SpringSpec] = []
    masses: list[MassSpec] = []
    supports: list[SupportSpec] = []
    symmetry: SymmetrySpec | None = None


def _tau_A(value: Q, B: float, field: str) -> float:
    """A in s^(1−B): a number (taken in s^(1−B)) or a unit string such as "2.94 s**-0.12"."""
    if isinstance(value, int | float) and not isinstance(value, bool):
        return float(value)
    want = 1.0 - B
    try:
        qa: Any = ureg.Quantity(str(value)).to_base_units()
        dims = {str(k): float(v) for k, v in dict(qa.dimensionality).items()}
        magnitude = float(qa.magnitude)
    except Exception:
        dims, magnitude = {"?": 1.0}, float("nan")
    other = {k: v for k, v in dims.items() if k != "[time]"}
    if other or abs(dims.get("[time]", 0.0) - want) > 1e-9:
        raise InputError(
            field, f"cannot read {value!r} as a quantity in s^(1-B) = s^{want:g} (e.g. '2.94 s**{want:g}')"
        )
    return magnitude


def section_from_spec(name: str, s: SectionSpec, q: Quantities) -> Section:
    where = f"sections.{name}"
    E = nu = rho = eta = None
    if s.material is not None:
        try:
            mat = get_material(s.material)
        except InputError as exc:
            raise InputError(f"{where}.material", exc.message) from None
        E = mat.q("E", "pressure")
        nu = mat.q("nu", "dimensionless") if mat.has("nu") else None
        rho = mat.q("density", "density")
        eta = mat.q("loss_factor", "dimensionless") if mat.has("loss_factor") else 0.0
    E = q(s.E, "pressure", f"{where}.E", E)
    nu = q(s.nu, "dimensionless", f"{where}.nu", 0.3 if nu is None else nu)
    rho = q(s.rho, "density", f"{where}.rho", rho)
    eta = q(s.loss_factor, "dimensionless", f"{where}.loss_factor", 0.0 if eta is None else eta)
    if s.width is not None or s.thickness is not None:
        b = q(s.width, "length", f"{where}.width")
        t = q(s.thickness, "length", f"{where}.thickness")
        validity.FRAME.check({"section_width": b, "section_thickness": t},
                       {"section_width": f"{where}.width", "section_thickness": f"{where}.thickness"})
        A, I = b * t, b * t**3 / 12.0
    else:
        A = _area(s, q, where)
        I = _second_moment(s, q, where)
    for label, v in (("E", E), ("rho", rho), ("A", A), ("I", I)):
        if not v > 0:
            raise InputError(f"{where}.{label}", f"must be positive, got {v}")
    if not -1.0 < nu < 0.5:
        raise InputError(f"{where}.nu", f"must lie in (-1, 0.5), got {nu}")
    if eta < 0:
        raise InputError(f"{where}.loss_factor", "must not be negative")
    kappa = q(s.kappa, "dimensionless", f"{where}.kappa") if s.kappa is not None else None
    return Section(E=E, A=A, I=I, rho=rho, nu=nu, loss_factor=eta, kappa=kappa, name=name)


def _area(s: SectionSpec, q: Quantities, where: str) -> float:
    return _given_section_quantity(s.A, "m**2", where, "A")


def _second_moment(s: SectionSpec, q: Quantities, where: str) -> float:
    return _given_section_quantity(s.I, "m**4", where, "I")


def _given_section_quantity(value: object, unit: str, where: str, name: str) -> float:
    """A or I typed directly (with a unit) instead of width and thickness."""
    if value is None:
        raise InputError(where, "give width and thickness, or A and I")
    if isinstance(value, str):
        return float(ureg.Quantity(str(value)).to(unit).magnitude)
    return _no_bare(f"{where}.{name}")


def _no_bare(field: str) -> float:
    raise InputError(field, "needs a unit (e.g. '30 mm^2', '5.6 mm^4')")


def damping_from_spec(kv: KelvinVoigtSpec, q: Quantities, where: str) -> DampingLaw:
    given = [n for n in ("tau_A", "tau", "c") if getattr(kv, n) is not None]
    if len(given) != 1:
        raise InputError(where, "give exactly one of tau_A (with tau_B), tau, or c")
    if kv.tau_A is not None:
        B = q(kv.tau_B, "dimensionless", f"{where}.tau_B")
        a_val, a_field = kv.tau_A, f"{where}.tau_A"
        if isinstance(a_val, str) and a_val.strip() in q.parameters:
            name = a_val.strip()
            a_val, a_field = q.parameters[name], f"parameters.{name}"
        A = _tau_A(a_val, B, a_field)
        if not A > 0:
            raise InputError(f"{where}.tau_A", "must be positive")
        return RateDependentTau(A=A, B=B, rate_per_hz=1.0 if kv.rate == "f" else 2.0 * math.pi)
    if kv.tau is not None:
        tau = q(kv.tau, "time", f"{where}.tau")
        if tau < 0:
            raise InputError(f"{where}.tau", "must not be negative")
        return ConstantTau(tau=tau)
    try:
        c = float(ureg.Quantity(str(kv.c)).to("N*s/m").magnitude)
    except Exception:
        raise InputError(
            f"{where}.c", f"cannot read {kv.c!r} as a damping coefficient such as '0.5 N*s/m'"
        ) from None
    if c < 0:
        raise InputError(f"{where}.c", "must not be negative")
    return ViscousDashpot(c=c)


def builder_from_doc(doc: dict[str, Any]) -> tuple[FrameBuilder, FrameSpec, Quantities]:
    """Validate a frame document and return the filled ``FrameBuilder`` (not yet built)."""
    spec: FrameSpec = validate(FrameSpec, {k: v for k, v in doc.items() if not k.startswith("__")})
    q = Quantities(spec.parameters)
    fb = FrameBuilder()
    sections = {n: section_from_spec(n, s, q) for n, s in spec.sections.items()}
    for n, sec_spec in spec.sections.items():
        if sec_spec.bonded_patch is not None:
            sections[n] = section_patch_override(n, sections[n], sec_spec, doc, q)

    _nodes_and_curves(fb, spec, q)
    _members(fb, spec, sections, q)
    _springs(fb, spec, q)
    for i, ms in enumerate(spec.masses):
        m_ = q(ms.m, "mass", f"masses[{i}].m")
        J = q(ms.inertia, "inertia", f"masses[{i}].inertia", 0.0)
        validity.FRAME.check({"mass": m_}, {"mass": f"masses[{i}].m"})
        if J < 0:
            raise InputError(f"masses[{i}].inertia", f"must not be negative, got {J:g} kg m^2")
        fb.mass(ms.node, m_, J)
    for sup in spec.supports:
        fb.support(sup.node, *sup.fix)
    if spec.symmetry is not None:
        fb.symmetry(q(spec.symmetry.x, "length", "symmetry.x"), spec.symmetry.impose)
    return fb, spec, q


def _nodes_and_curves(fb: FrameBuilder, spec: FrameSpec, q: Quantities) -> None:
    """The nodes and curves, in the order their references allow (a curve starts at a node, a node sits on a
    curve), or the first reference that cannot be met."""
    pending = dict(spec.nodes)
    curves_left = dict(spec.curves)
    progress = True
    while (pending or curves_left) and progress:
        progress = False
        for cname, c in list(curves_left.items()):
            if c.start in fb._nodes:
                p0 = fb.coords(c.start)
                fb.curve(
                    cname,
                    c.shape,
                    (p0[0], p0[1]),
                    q(c.span, "length", f"curves.{cname}.span"),
                    q(c.rise, "length", f"curves.{cname}.rise"),
                )
                del curves_left[cname]
                progress = True
        for name, nd in list(pending.items()):
            if _try_node(fb, name, nd, q, spec):
                del pending[name]
                progress = True
    if curves_left:
        cname, c = next(iter(curves_left.items()))
        raise InputError(f"curves.{cname}.start", f"node {c.start!r} does not exist")
    if pending:
        name, nd = next(iter(pending.items()))
        ref = nd.on or nd.from_ or nd.tangent_of or nd.mirror_of
        raise InputError(
            f"nodes.{name}", f"refers to {ref!r}, which is not a node or curve (or the references loop)"
        )


def _members(fb: FrameBuilder, spec: FrameSpec, sections: dict[str, Any], q: Quantities) -> None:
    """The beams (of the named sections) and rigid members."""
    for i, m in enumerate(spec.members):
        where = f"members[{i}]"
        if m.rigid:
            mu = q(m.mass_per_length, "mass_per_length", f"{where}.mass_per_length", 0.0)
            fb.rigid(m.from_, m.to, mass_per_length=mu, name=m.name or f"{m.from_}-{m.to}")
            continue
        if m.section is None or m.section not in sections:
            raise InputError(
                f"{where}.section",
                f"unknown section {m.section!r}; sections: {', '.join(sections) or '(none)'}",
            )
        fb.beam(
            m.from_,
            m.to,
            sections[m.section],
            elements=m.elements,
            along=m.along,
            theory=m.theory,
            rotary_inertia=m.rotary_inertia,
            name=m.name or f"{m.from_}-{m.to}",
        )


def _springs(fb: FrameBuilder, spec: FrameSpec, q: Quantities) -> None:
    """The springs between two nodes or from a node to ground, with their damping and mass."""
    for i, s in enumerate(spec.springs):
        where = f"springs[{i}]"
        if (s.between is None) == (s.node is None):
            raise InputError(where, "give either between = [a, b] or node = a (a spring to ground)")
        if s.between is not None and len(s.between) != 2:
            raise InputError(f"{where}.between", "must name two nodes")
        a, b = (s.between[0], s.between[1]) if s.between is not None else (s.node, None)
        k = _stiffness(s.k, s.direction, q, f"{where}.k")
        damp = damping_from_spec(s.kelvin_voigt, q, f"{where}.kelvin_voigt") if s.kelvin_voigt else None
        fb.spring(
            str(a),
            b,
            k=k,
            direction=s.direction,
            damping=damp,
            mass=q(s.mass, "mass", f"{where}.mass", 0.0),
            mass_model=s.mass_model,
            name=s.name or where,
        )


def build_from_doc(doc: dict[str, Any]) -> FrameModel:
    """Validate a frame TOML document and assemble it."""
    return builder_from_doc(doc)[0].build()


def _stiffness(value: Q, direction: str | None, q: Quantities, field: str) -> float:
    if direction == "rotation":
        try:
            return float(ureg.Quantity(str(value)).to("N*m/rad").magnitude)
        except Exception:
            raise InputError(
                field, f"cannot read {value!r} as a rotational stiffness such as '0.1 N*m/rad'"
            ) from None
    return q(value, "stiffness", field)


def _later(ref: str, built: Any, declared: Any, field: str, what: str) -> bool:
    """True while ``ref`` is declared but not built yet (its turn comes in a later pass); a name
    that is not declared at all is refused."""
    if ref in built:
        return False
    if ref not in declared:
        raise InputError(field, f"no {what} named {ref!r}")
    return True


def _try_node(fb: FrameBuilder, name: str, nd: NodeSpec, q: Quantities, spec: FrameSpec) -> bool:
    where = f"nodes.{name}"
    if nd.mirror_of is not None:
        if spec.symmetry is None:
            raise InputError(f"{where}.mirror_of", "needs a [symmetry] plane x = ...")
        if _later(nd.mirror_of, fb._nodes, spec.nodes, f"{where}.mirror_of", "node"):
            return False
        x0 = q(spec.symmetry.x, "length", "symmetry.x")
        p0 = fb.coords(nd.mirror_of)
        fb.node(name, 2.0 * x0 - p0[0], p0[1])
        return True
    if nd.on is not None:
        if _later(nd.on, fb._curves, spec.curves, f"{where}.on", "curve"):
            return False
        x = q(nd.x, "length", f"{where}.x") if nd.x is not None else None
        s = q(nd.s, "length", f"{where}.s") if nd.s is not None else None
        fb.node_on(name, nd.on, x=x, s=s)
        return True
    if nd.from_ is not None:
        if _later(nd.from_, fb._nodes, spec.nodes, f"{where}.from", "node"):
            return False
        p0 = fb.coords(nd.from_)
        if nd.dx is not None or nd.dy is not None:
            d = np.array([q(nd.dx, "length", f"{where}.dx", 0.0), q(nd.dy, "length", f"{where}.dy", 0.0)])
        else:
            L = q(nd.length, "length", f"{where}.length")
            if nd.tangent_of is not None:
                if _later(nd.tangent_of, fb._curves, spec.curves, f"{where}.tangent_of", "curve"):
                    return False
                d = nd.sense * L * fb.get_curve(nd.tangent_of).tangent(float(p0[0]))
            else:
                ang = q(nd.angle, "angle", f"{where}.angle")
                d = nd.sense * L * np.array([math.cos(ang), math.sin(ang)])  # sense = -1: the opposite way
        fb.node(name, *(p0 + d))
        return True
    if nd.x is None or nd.y is None:
        raise InputError(
            where, "give x and y, or on = curve (with x or s), or from = node (with dx, dy or length)"
        )
    fb.node(name, q(nd.x, "length", f"{where}.x"), q(nd.y, "length", f"{where}.y"))
    return True
