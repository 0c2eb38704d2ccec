"""The robot kind ``chain``: a chain of DEA/NiTi building blocks (Atia et al. 2024), and, with
``[gripper]`` and ``[object]`` tables, a gripper of identical such fingers holding an object::

    kind = "chain"
    name = "finger"
    blocks = [63, 35, 4]              # base to tip: look-up-table design IDs, or custom blocks
                                      #   { D = "0.44 mm", L = "12.5 mm", lambda1 = 2.1 }
    phi = ["0 deg", "30 deg", "0 deg"]  # direction angle per block, or one for all (default 0)
    voltage = "0:2.8:0.1 kV"          # the ramp (a value or a list also; sweep points set one value)

    [block]                           # block parameters for every block (the names --set takes)
    t0 = "43.13 um"

    [tip]
    load = "3 g"                      # a tip mass (its weight) or a force along gravity ("0.03 N")
    force = "0, 0, -0.05 N"           # a tip force vector Fx, Fy, Fz in the base frame

    [gripper]                         # fingers hanging from a palm (softbot.models.gripper)
    fingers = 2
    base_angle = "45 deg"             # inward tilt of the finger bases
    base_gap = "auto"                 # distance between the bases, or auto: object face at mid-stroke

    [object]
    mass = "8 g"
    width = "20 mm"
    friction = 0.5

The command line builds the same things from its flags (``softbot chain --ids``, ``softbot grasp``):
each input is a (value, field) pair, so a refusal names the flag or the file's field it came from, and
a flag given beside a file overrides that field. ``read_chain`` / ``read_gripper`` need pydantic and
pint only (a bad file is refused before JAX is imported); ``build_chain`` / ``make_finger`` assemble
the JAX model (``softbot.models.chain.Chain``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from softbot.errors import InputError
from softbot.models.designs import design, parse_ids
from softbot.robotfile.base import Q, Strict, validate
from softbot.robotfile.block_inputs import check_values, parse_overrides
from softbot.units import parse_quantity, parse_range
from softbot.units import tip_loads as tip_loads  # the block readers: softbot.units
from softbot.units import voltage_ramp as voltage_ramp

if TYPE_CHECKING:
    import numpy as np

    from softbot.models.chain import Chain

DEFAULT_VOLTAGE = "0:2.8:0.1kV"  # softbot chain's ramp
GRASP_VOLTAGE = "0:2.8:0.05kV"  # softbot grasp's ramp
# softbot grasp's defaults: the paper's demonstration (Section 4.3; the inferred ones in models/gripper.py)
GRASP_DEFAULTS: dict[str, Any] = {
    "ids": "36,36", "fingers": 2, "object_mass": "8g", "object_width": "20mm", "friction": "0.5",
    "base_angle": "45deg", "base_gap": "auto",
}


class CustomBlockSpec(Strict):
    D: Q
    L: Q
    lambda1: Q


class TipSpec(Strict):
    load: Q = "0 g"
    force: Q | list[Q] | None = None


class GripperSpec(Strict):
    fingers: int = GRASP_DEFAULTS["fingers"]
    base_angle: Q = GRASP_DEFAULTS["base_angle"]
    base_gap: Q = GRASP_DEFAULTS["base_gap"]


class ObjectSpec(Strict):
    mass: Q = GRASP_DEFAULTS["object_mass"]
    width: Q = GRASP_DEFAULTS["object_width"]
    friction: Q = GRASP_DEFAULTS["friction"]


class ChainSpec(Strict):
    kind: str = "chain"
    name: str = ""
    blocks: list[int | CustomBlockSpec] = []
    phi: Q | list[Q] | None = None
    voltage: Q | list[Q] | None = None
    block: dict[str, Q] = {}
    tip: TipSpec = TipSpec()
    gripper: GripperSpec | None = None
    object: ObjectSpec | None = None


@dataclass(frozen=True)
class VoltageHistory:
    """A creeping block's voltage history (``softbot block --film``): a step to, a ramp to, or a
    square wave 0/``amplitude`` (V) over ``duration`` (s), in ``steps`` time steps."""

    kind: str  # step, ramp or square
    amplitude: float
    duration: float
    period: float | None
    steps: int


@dataclass(frozen=True)
class ChainInputs:
    """A chain of blocks and its loading, in SI, read from a file or from flags (nothing built yet)."""

    name: str
    ids: list[int] | None  # the blocks' design IDs (None where a block is a custom one)
    values: list[dict[str, float]]  # per block: checked block parameters (given ones; defaults filled later)
    parameters: dict[str, float]  # the block parameters set for every block
    phi: np.ndarray  # (m,) rad
    voltages: np.ndarray  # V, increasing
    load: float  # N, tip weight
    force: np.ndarray | None  # (3,) N, tip force in the base frame
    history: VoltageHistory | None = None  # --film: the voltage history the chain answers in time

    @property
    def label(self) -> str:
        """How a table or plot names the chain: its design IDs, else its file's name, else "custom"."""
        return ",".join(map(str, self.ids)) if self.ids is not None else (self.name or "custom")


@dataclass(frozen=True)
class GripperInputs:
    """A gripper's fingers and object in SI; ``base_x`` None means auto (found by the analysis)."""

    finger: ChainInputs
    n_fingers: int
    base_angle: float  # rad
    base_x: float | None  # m, |X| of a finger base
    base_gap_field: str  # where the base gap was given (a refusal of "auto" names it)
    object_half_width: float  # m
    object_mass: float  # kg
    friction: float


# ----------------------------------------------------------------------------------- the pieces
def tip_force(text: Any, field: str = "--force") -> np.ndarray:
    force = parse_range(_text(text), "force", field)
    if force.size != 3:
        raise InputError(field, f"needs three components Fx,Fy,Fz, got {force.size}")
    return force


def block_angles(text: Any, m: int, field: str = "--phi") -> np.ndarray:
    """Direction angles (rad) of m blocks from one angle for all or one per block (None: all 0)."""
    import numpy as np

    if text is None:
        return np.zeros(m)
    phi = parse_range(_text(text), "angle", field)
    if phi.size == 1:
        phi = np.full(m, phi[0])
    if phi.size != m:
        raise InputError(field, f"needs one angle or {m} (one per block), got {phi.size}")
    return phi


def design_blocks(ids: list[int]) -> list[dict[str, float]]:
    """(D, L, λ1) of look-up-table designs as block parameters."""
    return [dict(zip(("D", "L", "lambda1"), design(i), strict=True)) for i in ids]


def checked_blocks(bases: list[dict[str, float]], labels: list[str], sets: dict[str, float]) -> list[dict[str, float]]:
    """Each block's own parameters with the common ones, range-checked; a refusal names the block."""
    return [check_values({**b, **sets}, where=f"{label}: ") for b, label in zip(bases, labels, strict=True)]


def _text(value: Any) -> str:
    """A file's value as the text the flags take: "0.31 mm", 2.1 -> "2.1", a list -> "a, b, c"."""
    if isinstance(value, list):
        return ", ".join(_text(v) for v in value)
    return str(value)


def _read_blocks(spec: ChainSpec) -> tuple[list[dict[str, float]], list[str]]:
    bases, labels = [], []
    for k, b in enumerate(spec.blocks):
        where = f"blocks.{k}"
        if isinstance(b, int):
            try:
                bases.append(design_blocks([b])[0])
            except InputError as exc:
                raise InputError(where, exc.message) from None
            labels.append(f"{where} (ID {b})")
        else:
            bases.append({
                "D": parse_quantity(b.D, "length", f"{where}.D"),
                "L": parse_quantity(b.L, "length", f"{where}.L"),
                "lambda1": parse_quantity(b.lambda1, "dimensionless", f"{where}.lambda1"),
            })
            labels.append(where)
    return bases, labels


# ------------------------------------------------------------------------------------- readers
# The longest chain solved: its energy's derivatives are compiled (XLA) for the chain's length, and the
# compile grows faster than linearly: 64 blocks converged in under a minute, 200 ran past 170 s compiling
# (issue 19, on the 2-core CPU the project is tested on). Refused beyond, in one line, before any compile.
MAX_CHAIN_BLOCKS = 64


def read_chain(doc: dict[str, Any] | None, flags: dict[str, Any] | None = None) -> ChainInputs:
    """The chain of a ``kind = "chain"`` document (None: flags only); ``flags`` (the given command-line
    values ids, phi, voltage, load, force, and sets, the ``--set`` texts by name) override the file's
    fields; every text is parsed here, each refusal naming its flag or field."""
    flags = {k: v for k, v in (flags or {}).items() if v is not None}
    given_sets = parse_overrides(flags.get("sets", {}))  # first: a bad --set is refused before the file is read
    spec = _spec(doc)
    common = parse_overrides({k: _text(v) for k, v in spec.block.items()}, prefix="block.")
    ids: list[int] | None
    if "ids" in flags:
        ids = parse_ids(flags["ids"])
        bases, labels = design_blocks(ids), [f"block {i}" for i in ids]
    elif not spec.blocks:
        raise InputError("blocks", "give the blocks, base to tip: design IDs such as [63, 35, 4] or "
                                   "{ D = ..., L = ..., lambda1 = ... }")
    else:
        bases, labels = _read_blocks(spec)
        ids = [b for b in spec.blocks if isinstance(b, int)]
        ids = ids if len(ids) == len(spec.blocks) else None
    if len(bases) > MAX_CHAIN_BLOCKS:
        raise InputError("--ids" if "ids" in flags else "blocks",
                         f"{len(bases)} blocks; at most {MAX_CHAIN_BLOCKS}: the chain's equilibrium is compiled for "
                         "its length and the compile time grows faster than the length (64 blocks: about a minute "
                         "on 2 CPU cores; 200: past three minutes)")
    sets = {**common, **given_sets}
    values = checked_blocks(bases, labels, sets)
    phi_text, phi_field = _pick(flags, "phi", spec.phi, "phi")
    phi = block_angles(phi_text, len(values), phi_field)
    voltages = voltage_ramp(*_pick(flags, "voltage", spec.voltage or DEFAULT_VOLTAGE, "voltage"))
    load_text, load_field = _pick(flags, "load", spec.tip.load, "tip.load")
    loads = tip_loads(load_text, load_field)
    if loads.size != 1:
        raise InputError(load_field, "chain takes one load")
    force_text, force_field = _pick(flags, "force", spec.tip.force, "tip.force")
    force = None if force_text is None else tip_force(force_text, force_field)
    history = flags.get("history")  # --film's voltage history, read last (as softbot block reads it)
    return ChainInputs(name=spec.name, ids=ids, values=values, parameters=sets, phi=phi,
                       voltages=voltages, load=float(loads[0]), force=force,
                       history=None if history is None else read_voltage_history(**history))


def _spec(doc: dict[str, Any] | None) -> ChainSpec:
    if doc is None:
        return ChainSpec()
    spec: ChainSpec = validate(ChainSpec, {k: v for k, v in doc.items() if not k.startswith("__")})
    if spec.kind != "chain":
        raise InputError("kind", f'expected "chain", got {spec.kind!r}')
    return spec


def read_gripper(doc: dict[str, Any] | None, flags: dict[str, Any]) -> GripperInputs:
    """A gripper from a ``kind = "chain"`` document with ``[gripper]``/``[object]`` tables, or (``doc``
    None) from the flags of ``softbot grasp`` alone; given flags override the file's fields."""
    import numpy as np

    given = {k: v for k, v in flags.items() if v is not None}
    spec = _spec(doc)
    if doc is None:
        given.setdefault("ids", GRASP_DEFAULTS["ids"])
    if spec.voltage is None:
        given.setdefault("voltage", GRASP_VOLTAGE)
    finger = read_chain(doc, {k: given.get(k) for k in ("ids", "sets", "voltage")})
    g, o = spec.gripper or GripperSpec(), spec.object or ObjectSpec()
    prefix = {"gripper": "gripper.", "object": "object."}
    if len(finger.values) < 2:
        raise InputError("--ids" if "ids" in given else "blocks",
                         "a finger needs at least two blocks (its tip sticks to the object)")

    def pick(key: str, table: str, attr: str, value: Any) -> tuple[Any, str]:
        if key in given:
            return given[key], "--" + key.replace("_", "-")
        return value, (f"{prefix[table]}{attr}" if doc is not None else "--" + key.replace("_", "-"))

    n, n_field = pick("fingers", "gripper", "fingers", g.fingers)
    if int(n) < 1:
        raise InputError(n_field, f"must be >= 1, got {n}")
    beta_text, f_beta = pick("base_angle", "gripper", "base_angle", g.base_angle)
    beta = parse_quantity(_text(beta_text), "angle", f_beta)
    if not 0 <= beta < np.pi / 2:
        raise InputError(f_beta, f"must be in [0, 90) deg, got {beta_text!r}")
    mass_text, f_mass = pick("object_mass", "object", "mass", o.mass)
    width_text, f_width = pick("object_width", "object", "width", o.width)
    mu_text, f_mu = pick("friction", "object", "friction", o.friction)
    mass = parse_quantity(_text(mass_text), "mass", f_mass)
    width = parse_quantity(_text(width_text), "length", f_width)
    mu = parse_quantity(_text(mu_text), "dimensionless", f_mu)
    if mass <= 0:
        raise InputError(f_mass, f"must be > 0, got {mass_text!r}")
    if width <= 0:
        raise InputError(f_width, f"must be > 0, got {width_text!r}")
    if mu <= 0:
        raise InputError(f_mu, f"must be > 0, got {mu_text!r}")
    gap_text, f_gap = pick("base_gap", "gripper", "base_gap", g.base_gap)
    base_x = None
    if _text(gap_text) != "auto":
        base_x = parse_quantity(_text(gap_text), "length", f_gap) / 2
        if base_x <= 0:
            raise InputError(f_gap, f"must be > 0, got {gap_text!r}")
    else:
        f_gap = f"{f_gap} auto"
    return GripperInputs(finger=finger, n_fingers=int(n), base_angle=beta, base_x=base_x, base_gap_field=f_gap,
                         object_half_width=width / 2, object_mass=mass, friction=mu)


def _pick(flags: dict[str, Any], key: str, file_value: Any, field: str) -> tuple[Any, str]:
    """A flag's value (named by the flag) where given, else the file's (named by its field)."""
    if key in flags:
        return flags[key], f"--{key}"
    return file_value, field


# ------------------------------------------------------------------------------------ the models
def build_chain(c: ChainInputs) -> Chain:
    """The chain model (JAX) of checked inputs: the one place a chain is assembled from its blocks."""
    from softbot.components.dea_block import make_block  # JAX: loaded once the input is accepted
    from softbot.models.chain import make_chain

    return make_chain([make_block(v) for v in c.values], phi=c.phi)


def make_finger(c: ChainInputs, beta: float) -> Chain:
    """A hanging finger of the gripper: the chain with gravity along the tilted base's axis."""
    from softbot.components.dea_block import make_block
    from softbot.models.gripper import make_finger as finger

    return finger([make_block(v) for v in c.values], beta)


@dataclass(frozen=True)
class BlockInputs:
    """One block up a voltage ramp under one tip load (``softbot block``): checked SI values."""

    values: dict[str, float]  # the block's parameters as given (D, L, lambda1 and the --set ones)
    voltages: np.ndarray  # V, increasing
    load: float  # N, hanging from the tip
    history: VoltageHistory | None = None  # --film: the voltage history the block answers in time


def read_block(given: dict[str, str], sets: dict[str, str], voltage: str, load: str,
               history: dict[str, Any] | None = None) -> BlockInputs:
    """``softbot block``'s inputs read in one place: ``given`` the rod and stretch (``--D``, ``--L``,
    ``--lambda1`` as typed), ``sets`` the ``--set`` overrides, the ramp and one tip load (a mass or a
    force), and for a creeping film (``--film``) its voltage history's flags as typed (``history``: the
    arguments of ``read_voltage_history``), read last; each refusal names its flag."""
    overrides = parse_overrides(sets)
    values = {
        "D": parse_quantity(given["D"], "length", "--D"),
        "L": parse_quantity(given["L"], "length", "--L"),
        "lambda1": parse_quantity(given["lambda1"], "dimensionless", "--lambda1"),
        **overrides,
    }
    voltages = voltage_ramp(voltage)
    loads = tip_loads(load)
    if loads.size != 1:
        raise InputError("--load", "block takes one load; use `softbot table` for several")
    check_values(values)  # the block against its envelope, once every flag is read
    return BlockInputs(values=values, voltages=voltages, load=float(loads[0]),
                       history=None if history is None else read_voltage_history(**history))


def read_voltage_history(texts: dict[str, str | None], duration: str | None, period: str | None,
                         steps: int) -> VoltageHistory:
    """The history from its flags as typed: ``texts`` maps step/ramp/square to ``--voltage-<kind>``'s
    text (exactly one given); each refusal names its flag."""
    given = [(k, t) for k, t in texts.items() if t]
    if len(given) != 1:
        raise InputError("--film", "needs exactly one of --voltage-step, --voltage-ramp, --voltage-square")
    kind, text = given[0]
    amp = parse_quantity(text, "voltage", f"--voltage-{kind}")
    if amp < 0:
        raise InputError(f"--voltage-{kind}", f"must be >= 0, got {text!r}")
    if duration is None:
        raise InputError("--duration", "a creeping film needs the history's duration, e.g. --duration 60s")
    t_end = parse_quantity(duration, "time", "--duration")
    if t_end <= 0:
        raise InputError("--duration", f"must be > 0, got {duration!r}")
    t_period = None
    if kind == "square":
        if period is None:
            raise InputError("--period", "a square wave needs its period, e.g. --period 20s")
        t_period = parse_quantity(period, "time", "--period")
        if not 0 < t_period <= 2 * t_end:
            raise InputError("--period", f"must be > 0 and at most twice --duration, got {period!r}")
    if not 2 <= steps <= 100_000:
        raise InputError("--steps", f"must be between 2 and 100000, got {steps}")
    return VoltageHistory(kind=kind, amplitude=amp, duration=t_end, period=t_period, steps=steps)
