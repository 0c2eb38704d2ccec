"""A general planar frame: nodes, beam members (straight or curved), rigid members, springs, dashpots,
lumped masses and inertias, supports and symmetry constraints — assembled into global K and M.

Python API (what other models, e.g. the piezo crawler, build on)::

    from softbot.models.frame import FrameBuilder, Section
    fb = FrameBuilder()
    fb.node("A", 0.0, 0.0); fb.node("B", 0.1, 0.0)
    sec = Section.rectangle(width=0.02, thickness=1.5e-3, E=1.172e9, nu=0.32, rho=1050.0, loss_factor=0.04)
    fb.beam("A", "B", sec, elements=20)                      # theory="timoshenko" as an option
    fb.curve("arch", "sinusoidal arch", start=(0, 0), span=0.11, rise=0.025)
    fb.node_on("F", "arch", x=0.055); fb.beam("A", "F", sec, elements=10, along="arch")
    fb.rigid("B", "C", mass_per_length=0.1)                  # C moves rigidly with B; bar carries mass
    fb.spring("B", "C", k=59.7, damping=RateDependentTau(2.94, 1.12))  # axial; direction="x"|"y"|"rotation"
    fb.spring("B", None, k=10.0, direction="y")              # to ground
    fb.mass("B", 1e-3, inertia=0.0); fb.support("A", "x", "y", "rotation")
    fb.symmetry(x=0.05, impose=None)                         # mirror plane (classification / half models)
    model = fb.build()

``model.K``, ``model.M`` (scipy CSR, all DOFs), ``model.K_loss`` (Σ η_e K_e), ``model.dashpots``;
``model.T`` maps the independent DOFs q to all DOFs (u = T q: supports, rigid members, symmetry);
``model.Krs``, ``model.Mrs`` are the reduced matrices (sparse), ``model.Kr``, ``model.Mr``, ``model.Klr``,
``model.Pr`` their dense forms, computed on each access (small-model paths only: a build never makes a
dense copy); ``model.stiffness_factors`` holds K = Bᵀ D B (element deformations and their stiffness),
which the modes of large models solve with. Assembly is O(n) in the mesh: element matrices batched in
fixed sizes, identical elements evaluated once. DOFs per node are ``x, y, rotation``;
``model.dof("B", "x")`` is the global index, ``model.load({("B", "x"): 0.25})`` a force vector,
``model.value(u, "B", "x")`` reads a nodal displacement. Units are SI throughout.

The TOML robot-file form of the same frame (validated with pydantic) is ``FrameSpec``; see
``softbot.models.frame_spec.build_from_doc`` and examples/bristle_robot.toml.

This module holds the builder; the parts it builds with are ``frame_parts`` (``Section``, ``Dashpot``,
``StiffnessFactors``), the model it returns ``frame_model`` (``FrameModel``), and its assembly
``frame_assembly``; each name stays importable from here.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp

from softbot import validity
from softbot.components.curves import CURVE_KINDS, ArchCurve
from softbot.configuration import require_x64
from softbot.errors import InputError
from softbot.laws.damping import DampingLaw
from softbot.models.frame_assembly import _add_elements, _Assembly, _constraints, _depth, _mirror_map
from softbot.models.frame_model import FrameModel as FrameModel
from softbot.models.frame_parts import _COMP_INDEX
from softbot.models.frame_parts import COMPONENTS as COMPONENTS
from softbot.models.frame_parts import Dashpot as Dashpot
from softbot.models.frame_parts import Section as Section
from softbot.models.frame_parts import StiffnessFactors as StiffnessFactors


# --------------------------------------------------------------------------------------------- builder
@dataclass
class _Member:
    a: str
    b: str
    section: Section | None
    elements: int
    along: str | None
    theory: str
    rotary_inertia: bool
    rigid: bool
    mass_per_length: float
    name: str


@dataclass
class _Spring:
    a: str
    b: str | None
    k: float
    direction: str | None
    damping: DampingLaw | None
    mass: float
    mass_model: str
    name: str


class FrameBuilder:
    """Build a frame programmatically; ``build()`` validates and assembles (InputError on bad input)."""

    def __init__(self) -> None:
        self._nodes: dict[str, np.ndarray] = {}
        self._curves: dict[str, ArchCurve] = {}
        self._members: list[_Member] = []
        self._springs: list[_Spring] = []
        self._masses: list[tuple[str, float, float]] = []
        self._supports: list[tuple[str, tuple[str, ...]]] = []
        self._symmetry: tuple[float, str | None] | None = None

    # geometry
    def node(self, name: str, x: float, y: float) -> str:
        if name in self._nodes:
            raise InputError(f"nodes.{name}", "defined twice")
        if not (np.isfinite(x) and np.isfinite(y)):
            raise InputError(f"nodes.{name}", "coordinates must be finite")
        self._nodes[name] = np.array([float(x), float(y)])
        return name

    def coords(self, name: str) -> np.ndarray:
        if name not in self._nodes:
            raise InputError(f"nodes.{name}", f"no such node; nodes: {', '.join(self._nodes) or '(none)'}")
        return self._nodes[name].copy()

    def curve(self, name: str, kind: str, start: tuple[float, float], span: float, rise: float) -> ArchCurve:
        kind = kind.replace("_", " ")
        if kind not in CURVE_KINDS:
            raise InputError(
                f"curves.{name}.shape", f"unknown shape {kind!r}; known: {', '.join(CURVE_KINDS)}"
            )
        if not span > 0:
            raise InputError(f"curves.{name}.span", "must be positive")
        c = ArchCurve(kind, float(start[0]), float(start[1]), float(span), float(rise))
        self._curves[name] = c
        return c

    def get_curve(self, name: str) -> ArchCurve:
        if name not in self._curves:
            raise InputError(
                "curve", f"no curve named {name!r}; curves: {', '.join(self._curves) or '(none)'}"
            )
        return self._curves[name]

    def node_on(self, name: str, curve: str, x: float | None = None, s: float | None = None) -> str:
        """A node on a curve at abscissa x or at arc length s from the curve's foot."""
        c = self.get_curve(curve)
        if (x is None) == (s is None):
            raise InputError(f"nodes.{name}", "a node on a curve needs exactly one of x or s")
        if s is not None:
            if not 0 <= s <= c.length * (1 + 1e-12):
                raise InputError(f"nodes.{name}.s", f"must lie within the curve's length {c.length:.6g} m")
            x = float(c.x_at_arc(s))
        assert x is not None
        if not c.contains(x):
            raise InputError(f"nodes.{name}.x", f"x = {x:.6g} m is outside curve {curve!r}")
        return self.node(name, x, float(c.y(x)))

    # parts
    def beam(
        self,
        a: str,
        b: str,
        section: Section,
        elements: int = 1,
        along: str | None = None,
        theory: str = "euler_bernoulli",
        rotary_inertia: bool | None = None,
        name: str = "",
    ) -> None:
        if theory not in ("euler_bernoulli", "timoshenko"):
            raise InputError(f"members.{name or a + '-' + b}.theory", "must be euler_bernoulli or timoshenko")
        if elements < 1:
            raise InputError(f"members.{name or a + '-' + b}.elements", "must be at least 1")
        ri = (theory == "timoshenko") if rotary_inertia is None else bool(rotary_inertia)
        self._members.append(_Member(a, b, section, int(elements), along, theory, ri, False, 0.0, name))

    def rigid(self, a: str, b: str, mass_per_length: float = 0.0, name: str = "") -> None:
        """A rigid member: node b (and everything rigid with it) moves as a rigid body with node a."""
        if mass_per_length < 0:
            raise InputError(f"members.{name or a + '-' + b}.mass_per_length", "must not be negative")
        self._members.append(
            _Member(a, b, None, 1, None, "euler_bernoulli", False, True, float(mass_per_length), name)
        )

    def spring(
        self,
        a: str,
        b: str | None,
        k: float,
        direction: str | None = None,
        damping: DampingLaw | None = None,
        mass: float = 0.0,
        mass_model: str = "consistent",
        name: str = "",
    ) -> None:
        """A linear spring between nodes a and b (axial, along a→b, when ``direction`` is None) or, with
        ``b=None``, from node a to ground along ``direction``. Optional Kelvin–Voigt ``damping`` and mass
        (``consistent``: a uniform bar's mass; ``lumped``: half at each end)."""
        label = name or f"{a}-{b or 'ground'}"
        if not k > 0 or not np.isfinite(k):
            raise InputError(f"springs.{label}.k", f"must be positive and finite, got {k}")
        if mass < 0:
            raise InputError(f"springs.{label}.mass", "must not be negative")
        if direction is not None and direction not in _COMP_INDEX:
            raise InputError(
                f"springs.{label}.direction", f"{direction!r}; use x, y or rotation (or omit: axial)"
            )
        if b is None and direction is None:
            raise InputError(
                f"springs.{label}.direction", "a spring to ground needs a direction: x, y or rotation"
            )
        if mass_model not in ("consistent", "lumped"):
            raise InputError(f"springs.{label}.mass_model", "must be consistent or lumped")
        self._springs.append(_Spring(a, b, float(k), direction, damping, float(mass), mass_model, label))

    def mass(self, node: str, m: float, inertia: float = 0.0) -> None:
        if m < 0 or inertia < 0 or not np.isfinite(m) or not np.isfinite(inertia):
            raise InputError(f"masses.{node}", f"mass and inertia must be finite and not negative (m = {m})")
        self._masses.append((node, float(m), float(inertia)))

    def support(self, node: str, *dofs: str) -> None:
        for d in dofs:
            if d not in _COMP_INDEX:
                raise InputError(f"supports.{node}", f"{d!r} is not a DOF; use x, y, rotation")
        self._supports.append((node, tuple(dofs)))

    def symmetry(self, x: float, impose: str | None = None) -> None:
        """A mirror plane x = const. ``impose``: None (full model; modes are classified), "symmetric"
        (u = 0, θ = 0 on the plane) or "antisymmetric" (v = 0 on the plane) for half models."""
        if impose not in (None, "symmetric", "antisymmetric"):
            raise InputError("symmetry.impose", "must be symmetric, antisymmetric or omitted")
        self._symmetry = (float(x), impose)

    # assembly
    def build(self) -> FrameModel:
        """Assemble K, M (sparse, vectorised over elements) and the constraints; O(n) in the mesh.

        The steps: mesh the members (``_mesh``), the beam elements' matrices and deformations
        (``_add_elements``), springs, dashpots and masses (``_add_springs``, ``_add_masses``), the fixed
        DOFs (``_fixed_dofs``) and the mirror plane (``_apply_symmetry``), then u = T q and K = Bᵀ D B."""
        require_x64("assembling a frame")
        names = list(self._nodes)
        index = {n: i for i, n in enumerate(names)}

        def need(node: str, where: str) -> int:
            if node not in index:
                raise InputError(
                    where, f"node {node!r} does not exist; nodes: {', '.join(names) or '(none)'}"
                )
            return index[node]

        XY, E, el = self._mesh(names, need)
        n_dof = 3 * len(names)
        rigid_mask = el["rigid"]
        # refused before anything is assembled: the run would take gigabytes and minutes
        validity.FRAME.check({"mesh_size": float(len(rigid_mask)) * n_dof}, {"mesh_size": "members.elements"})
        asm = _Assembly()
        el_L, el_EA, el_R = _add_elements(asm, XY, E, el)
        dashpots, spring_nodes = self._add_springs(asm, XY, need, n_dof)
        self._add_masses(asm, need)
        K, M, KL = asm.matrices(n_dof)

        # ---- constraints: u = T q
        rigid_pairs = E[rigid_mask] if len(E) else np.zeros((0, 2), dtype=int)
        fixed, supported, touched = self._fixed_dofs(need, K, M, rigid_pairs, len(names))
        mirror, imposed = self._apply_symmetry(XY, names, touched, fixed)
        T = _constraints(XY, names, rigid_pairs, fixed, supported)
        Krs = sp.csc_matrix(T.T @ K @ T)
        Mrs = sp.csc_matrix(T.T @ M @ T)
        Krs, Mrs = sp.csc_matrix(0.5 * (Krs + Krs.T)), sp.csc_matrix(0.5 * (Mrs + Mrs.T))
        named = {n: index[n] for n in self._nodes}
        return FrameModel(
            node_names=tuple(names), xy=XY, named=named, spring_nodes=tuple(spring_nodes),
            elements=E, element_rigid=rigid_mask, element_member=el["member"],
            element_length=el_L, element_EA=el_EA, element_rotation=el_R,
            element_thickness=_depth(el, rigid_mask) if len(E) else np.zeros(0),
            K=K, M=M, K_loss=KL, dashpots=tuple(dashpots),
            T=T, mirror=mirror, symmetry_imposed=imposed, Krs=Krs, Mrs=Mrs,
            stiffness_factors=asm.stiffness_factors(T, n_dof, Krs),
        )

    def _add_springs(
        self, asm: _Assembly, XY: np.ndarray, need: Any, n_dof: int
    ) -> tuple[list[Dashpot], list[tuple[int, int]]]:
        """Each spring's stiffness (and its row of B), its dashpot and its mass (lumped or consistent)."""
        dashpots: list[Dashpot] = []
        spring_nodes: list[tuple[int, int]] = []
        for spr in self._springs:
            ia = need(spr.a, f"springs.{spr.name}")
            ib = need(spr.b, f"springs.{spr.name}") if spr.b is not None else -1
            spring_nodes.append((ia, ib))
            if spr.direction is None:
                dvec = XY[ib] - XY[ia]
                Lsp = float(np.linalg.norm(dvec))
                if Lsp <= 0:
                    raise InputError(
                        f"springs.{spr.name}", "an axial spring needs two nodes at different places"
                    )
                e2 = dvec / Lsp
                idx = [3 * ia, 3 * ia + 1, 3 * ib, 3 * ib + 1]
                gvec = np.array([-e2[0], -e2[1], e2[0], e2[1]])
            else:
                comp = _COMP_INDEX[spr.direction]
                if ib >= 0:
                    idx = [3 * ia + comp, 3 * ib + comp]
                    gvec = np.array([-1.0, 1.0])
                else:
                    idx = [3 * ia + comp]
                    gvec = np.array([1.0])
            P = np.outer(gvec, gvec)
            rmat, cmat = np.meshgrid(idx, idx, indexing="ij")
            asm.add(rmat.ravel(), cmat.ravel(), (spr.k * P).ravel(), np.zeros(P.size))
            asm.add_spring_deformation(idx, gvec, spr.k)
            if spr.damping is not None:
                pat = sp.csr_matrix((P.ravel(), (rmat.ravel(), cmat.ravel())), shape=(n_dof, n_dof))
                dashpots.append(Dashpot(pat, spr.k, spr.damping, spr.name))
            if spr.mass > 0:
                ends = [ia] if ib < 0 else [ia, ib]
                if len(ends) == 1 or spr.mass_model == "lumped":
                    for end in ends:
                        asm.add(
                            [3 * end, 3 * end + 1],
                            [3 * end, 3 * end + 1],
                            [0.0, 0.0],
                            [spr.mass / len(ends)] * 2,
                        )
                else:
                    for comp in (0, 1):
                        ii = [3 * ia + comp, 3 * ib + comp]
                        r2, c2 = np.meshgrid(ii, ii, indexing="ij")
                        asm.add(
                            r2.ravel(),
                            c2.ravel(),
                            [0.0] * 4,
                            (spr.mass / 6.0 * np.array([[2.0, 1.0], [1.0, 2.0]])).ravel(),
                        )
        return dashpots, spring_nodes

    def _add_masses(self, asm: _Assembly, need: Any) -> None:
        for mnode, mval, jval in self._masses:
            im = need(mnode, f"masses.{mnode}")
            asm.add(
                [3 * im, 3 * im + 1, 3 * im + 2],
                [3 * im, 3 * im + 1, 3 * im + 2],
                [0.0] * 3,
                [mval, mval, jval],
            )

    def _fixed_dofs(
        self, need: Any, K: sp.csr_matrix, M: sp.csr_matrix, rigid_pairs: np.ndarray, n_nodes: int
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(fixed, supported, touched) over all DOFs: the supports, plus every DOF nothing touches."""
        n_dof = 3 * n_nodes
        fixed = np.zeros(n_dof, dtype=bool)
        for snode, sdofs in self._supports:
            isup = need(snode, f"supports.{snode}")
            for dname in sdofs:
                fixed[3 * isup + _COMP_INDEX[dname]] = True
        # A DOF that nothing touches (no stiffness, no mass: e.g. the rotation of a node joined only
        # by springs) is not a degree of freedom of the structure; drop it rather than report a mechanism.
        touched = np.zeros(n_dof, dtype=bool)
        for mat in (K, M):
            coo = mat.tocoo()
            touched[coo.row[coo.data != 0]] = True
        in_rigid = np.zeros(n_nodes, dtype=bool)
        in_rigid[rigid_pairs.ravel()] = True
        supported = fixed.copy()
        fixed |= ~touched & ~np.repeat(in_rigid, 3)
        return fixed, supported, touched

    def _apply_symmetry(
        self, XY: np.ndarray, names: list[str], touched: np.ndarray, fixed: np.ndarray
    ) -> tuple[tuple[np.ndarray, np.ndarray] | None, str | None]:
        """The mirror plane: an imposed half-model condition (fixes DOFs on the plane, in ``fixed``) or,
        without one, the mirror map that classifies the full model's modes. (mirror, imposed)."""
        if self._symmetry is None:
            return None, None
        x0, imposed = self._symmetry
        scale = float(np.ptp(XY[:, 0]) + np.ptp(XY[:, 1])) or 1.0
        on_plane = np.abs(XY[:, 0] - x0) <= 1e-9 * scale
        used = touched.reshape(-1, 3).any(axis=1)
        left = used & (XY[:, 0] < x0 - 1e-9 * scale)
        right = used & (XY[:, 0] > x0 + 1e-9 * scale)
        if imposed is not None and left.any() and right.any():
            # a full model with the plane's condition is a frame clamped at its centre, not a half model
            raise InputError(
                "symmetry.impose",
                f"is for half models; this frame has parts on both sides of x = {x0:.6g} m "
                "(model one half, or leave impose out to classify the full model's modes)",
            )
        if imposed == "symmetric":
            fixed[3 * np.where(on_plane)[0]] = True
            fixed[3 * np.where(on_plane)[0] + 2] = True
        elif imposed == "antisymmetric":
            fixed[3 * np.where(on_plane)[0] + 1] = True
        else:
            return _mirror_map(XY, x0, scale, names), imposed
        return None, imposed

    def _mesh(self, names: list[str], need: Any) -> tuple[np.ndarray, np.ndarray, dict[str, Any]]:
        """Generate the interior nodes of every member (appended to ``names``) and the per-element
        properties, vectorised per member: coordinates, element node pairs and a dict of arrays."""
        xy: list[np.ndarray] = [np.array([self._nodes[n] for n in names], dtype=float).reshape(-1, 2)]
        n_nodes = len(names)
        pairs: list[np.ndarray] = []
        props: dict[str, list[np.ndarray]] = {
            k: [] for k in ("EA", "EI", "rhoA", "rhoI", "eta", "EI_over_kGA", "timoshenko", "rigid")
        }
        member: list[str] = []
        for m in self._members:
            label = m.name or f"{m.a}-{m.b}"
            ia, ib = need(m.a, f"members.{label}.from"), need(m.b, f"members.{label}.to")
            if ia == ib:
                raise InputError(f"members.{label}", "a member needs two different nodes")
            pa, pb = self._nodes[m.a], self._nodes[m.b]
            if m.along is not None:
                c = self._curves.get(m.along)
                if c is None:
                    raise InputError(f"members.{label}.along", f"no curve named {m.along!r}")
                for n_, p in ((m.a, pa), (m.b, pb)):
                    if (
                        not c.contains(p[0])
                        or abs(float(c.y(p[0])) - p[1]) > 1e-9 * max(c.span, 1e-12) + 1e-12
                    ):
                        raise InputError(
                            f"members.{label}.along", f"node {n_!r} does not lie on curve {m.along!r}"
                        )
                pts = c.points_between(pa[0], pb[0], m.elements)
            else:
                pts = pa + np.linspace(0.0, 1.0, m.elements + 1)[:, None] * (pb - pa)
            pieces = np.linalg.norm(np.diff(pts, axis=0), axis=1)
            validity.FRAME.check({"member_length": [float(np.min(pieces)), float(np.sum(pieces))]},
                           {"member_length": f"members.{label}"})
            k = m.elements
            names.extend(f"{label}#{i}" for i in range(1, k))
            xy.append(np.asarray(pts[1:k], dtype=float).reshape(-1, 2))
            chain = np.concatenate([[ia], n_nodes + np.arange(k - 1), [ib]]).astype(int)
            n_nodes += k - 1
            pairs.append(np.column_stack([chain[:-1], chain[1:]]))
            sec = m.section
            if m.rigid or sec is None:
                vals = (1.0, 1.0, m.mass_per_length, 0.0, 0.0, 0.0, False, True)
            else:
                vals = (
                    sec.E * sec.A,
                    sec.E * sec.I,
                    sec.rho * sec.A,
                    sec.rho * sec.I if m.rotary_inertia else 0.0,
                    sec.loss_factor,
                    sec.E * sec.I / (sec.shear_coefficient * sec.G * sec.A),
                    m.theory == "timoshenko",
                    False,
                )
            for key, v in zip(props, vals, strict=True):
                props[key].append(np.full(k, v))
            member.extend([label] * k)
        el: dict[str, Any] = {
            key: np.concatenate(v) if v else np.zeros(0, dtype=bool if key in ("timoshenko", "rigid") else float)
            for key, v in props.items()
        }
        el["member"] = tuple(member)
        XY = np.concatenate(xy).reshape(-1, 2)
        E = np.concatenate(pairs).reshape(-1, 2) if pairs else np.zeros((0, 2), dtype=int)
        return XY, E, el


