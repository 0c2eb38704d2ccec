"""The explorer's answers: for each page, the same object the CLI's ``--json`` prints for the same input.

Each function takes the fields as a person types them (strings with units, as on the command line), reads
them with the CLI's own readers (so a bad field raises the same ``InputError`` line) and calls the same
robot-level analysis. What it returns is ``{"answer": ..., "view": ...}``: ``answer`` is the CLI's JSON object,
number for number (``tests/test_serve.py`` holds the two side by side); ``view`` is what the page draws with and
the CLI does not print (a frame's nodes and mode shapes). The objects are built here, beside the CLI's ``run``
functions, because those print; both call the same readers and analyses, and the test keeps the two equal.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from softbot.errors import InputError
from softbot.robotfile.document import parse_sets

Fields = Mapping[str, Any]

# frequencies of a speed curve walked at once between two progress reports (and chances to cancel)
WALK_CHUNK = 8


def _json_ready(obj: Any) -> Any:
    """Arrays as lists, non-finite numbers as null: what ``softbot ... --json`` prints, parsed back."""
    from softbot.results import dumps

    return json.loads(dumps(obj))


def _flags_in(obj: Any) -> list[dict[str, Any]]:
    """Every flag object (name, value, limit, reason) anywhere in an answer (a grasp's fingers carry theirs)."""
    if isinstance(obj, dict):
        if {"name", "value", "limit", "reason"} <= obj.keys():
            return [obj]
        return [f for v in obj.values() for f in _flags_in(v)]
    if isinstance(obj, list):
        return [f for v in obj for f in _flags_in(v)]
    return []


def flag_units(answer: Any) -> dict[str, dict[str, Any]]:
    """``{flag name: {"unit", "factor"}}``: the unit each flag of ``answer`` is shown in and its factor from
    SI, the ones the CLI's flag lines use (``softbot.validity.display_unit``: the unit of the bound's limit
    in the validity file, else its dimension's). A flag no envelope file defines (a count, a ratio) has none
    and is shown as it is."""
    import re

    from softbot.validity import display_unit

    out: dict[str, dict[str, Any]] = {}
    for f in _flags_in(answer):
        shown = display_unit(str(f["name"]))
        if shown is not None and shown[0]:
            out[f["name"]] = {"unit": re.sub(r"\bum\b", "µm", shown[0]), "factor": shown[1]}
    return out


def _reply(answer: Any, view: dict[str, Any] | None = None) -> dict[str, Any]:
    """What a page gets: the CLI's JSON as ``answer``, and in ``view`` what it draws with and the units its
    flags are shown in (the answer's flags stay SI, as the CLI's JSON has them)."""
    a = _json_ready(answer)
    return {"answer": a, "view": {**_json_ready(view or {}), "flag_units": flag_units(a)}}


def _text(fields: Fields, name: str, default: str | None = None) -> str | None:
    """A field as the CLI would get it: a string, or None when empty (the CLI's default then applies)."""
    v = fields.get(name, default)
    if v is None:
        return None
    v = str(v).strip()
    return v or None


def _sets(fields: Fields) -> list[str]:
    raw = fields.get("set") or []
    items = [raw] if isinstance(raw, str) else list(raw)
    return [str(s) for s in items if str(s).strip()]


def _int(fields: Fields, name: str, field: str, default: int | None) -> int | None:
    from softbot.interfaces.design_readers import whole

    v = _text(fields, name)
    return default if v is None else whole(v, field)


def block(fields: Fields) -> dict[str, Any]:
    """``softbot block --D .. --L .. --lambda1 .. --voltage .. --load .. [--set ..] --json`` (the command's entry)."""
    from softbot.robotfile.chain import read_block
    from softbot.studies.kinds.block import block as block_answer

    given: dict[str, str] = {}
    for name in ("D", "L", "lambda1"):
        text = _text(fields, name)
        if text is None:
            raise InputError(f"--{name}", "required")
        given[name] = text
    inputs = read_block(given, parse_sets(_sets(fields)), _text(fields, "voltage") or "0:2.8:0.1kV",
                        _text(fields, "load") or "0g")
    return _reply(block_answer(inputs).to_json())


def chain_document(fields: Fields) -> dict[str, Any] | None:
    """A chain given block by block (``blocks``: design IDs or {D, L, lambda1}) as the robot document a
    ``kind = "chain"`` file holds; None when the chain is given by ``ids`` (the CLI's ``--ids``)."""
    blocks = fields.get("blocks")
    if not blocks:
        return None
    if not isinstance(blocks, list):
        raise InputError("blocks", "give a list of blocks, base to tip")
    items: list[Any] = []
    for k, b in enumerate(blocks):
        if isinstance(b, int) or (isinstance(b, str) and b.strip().isdigit()):
            items.append(int(b))
        elif isinstance(b, dict):
            items.append({n: str(b[n]).strip() for n in ("D", "L", "lambda1") if str(b.get(n, "")).strip()})
        else:
            raise InputError(f"blocks.{k}", "a design ID or {D, L, lambda1}")
    return {"kind": "chain", "name": "explorer chain", "blocks": items}


# Chain models already built, by their blocks' values and angles: a voltage slider or a new load asks the same
# chain again, and its JAX assembly (eager, block by block) would cost more than its warm solve. Models are
# immutable pytrees, so one may serve several threads at once.
_CHAINS: dict[tuple[Any, ...], Any] = {}


def _chain_model(c: Any, build: Callable[[Any], Any]) -> Any:
    import numpy as np

    key = (tuple(tuple(sorted(v.items())) for v in c.values), tuple(np.asarray(c.phi, dtype=float).ravel()))
    model = _CHAINS.get(key)
    if model is None:
        model = build(c)
        if len(_CHAINS) > 256:
            _CHAINS.clear()
        _CHAINS[key] = model
    return model


def chain(fields: Fields) -> dict[str, Any]:
    """``softbot chain [ROBOT.toml] --ids .. --phi .. --voltage .. --load .. [--force ..] --json``."""

    from softbot.robotfile.chain import build_chain, read_chain
    from softbot.studies.kinds.chain import chain as chain_answer

    doc = chain_document(fields)
    ids = _text(fields, "ids")
    if doc is None and ids is None:
        raise InputError("--ids", "required (design IDs from base to tip, e.g. 63,35,4) without a robot file")
    flags = {"ids": ids if doc is None else None, "phi": _text(fields, "phi"), "voltage": _text(fields, "voltage"),
             "load": _text(fields, "load"), "force": _text(fields, "force"), "sets": parse_sets(_sets(fields))}
    c = read_chain(doc, flags)
    out = chain_answer(c, _chain_model(c, build_chain)).to_json()  # the command's own Result
    return _reply(out)


def grasp(fields: Fields) -> dict[str, Any]:
    """``softbot grasp --ids .. --fingers .. --object-mass .. --object-width .. --friction .. --base-angle ..
    --base-gap .. --voltage .. --json`` (no robot file: the paper's demonstration where a field is empty)."""
    from softbot.robotfile.chain import read_gripper
    from softbot.studies.kinds.gripper import grasp as grasp_answer

    names = ("ids", "object_mass", "object_width", "friction", "base_angle", "base_gap", "voltage")
    given: dict[str, Any] = {n: _text(fields, n) for n in names}
    given["fingers"] = _int(fields, "fingers", "--fingers", None)
    given["sets"] = parse_sets(_sets(fields))
    gi = read_gripper(None, given)
    out = grasp_answer(gi).to_json()  # the command's own Result
    return _reply(out)


def _frame_robot(path: Path, fields: Fields) -> Any:
    """A frame robot file with ``--set`` applied (the reader ``softbot modes`` and ``response`` use)."""
    from softbot.robotfile.frame_robot import read_frame_file

    return read_frame_file(path, parse_sets(_sets(fields)))


def _frame_view(model: Any) -> dict[str, Any]:
    """The frame's drawing in mm: nodes, elements (rigid ones marked) and springs."""
    import numpy as np

    return {
        "xy_mm": np.asarray(model.xy) * 1e3,
        "elements": [[int(i), int(j)] for i, j in model.elements],
        "rigid": [bool(x) for x in model.element_rigid],
        "springs": [[int(i), int(j)] for i, j in model.spring_nodes if j >= 0],
    }


def modes(path: Path, fields: Fields) -> dict[str, Any]:
    """``softbot modes ROBOT.toml --n .. [--set ..] --json`` (the FEM modes: the command's entry)."""
    import numpy as np

    from softbot.studies.kinds.frame_dynamics import modes as modes_of

    n = _int(fields, "n", "--n", 5)
    assert n is not None
    if n < 1:
        raise InputError("--n", "must be at least 1")
    robot = _frame_robot(path, fields)
    res = modes_of(robot, n=n)
    shapes = [np.column_stack([s[0::3], s[1::3]]) for s in np.asarray(res.shapes)]
    view = {**_frame_view(robot.model), "shapes": shapes, "name": robot.name}
    return _reply(res.to_json(), view)


def response(path: Path, fields: Fields) -> dict[str, Any]:
    """``softbot response ROBOT.toml [--freq ..] [--drive ..] [--set ..] --json`` (the command's entry)."""
    from softbot.robotfile.frame_robot import frequency_range
    from softbot.studies.kinds.frame_dynamics import response as response_of

    drive = _text(fields, "drive")
    if drive not in (None, "sine", "square"):
        raise InputError("--drive", f"must be sine or square, got {drive!r}")
    robot = _frame_robot(path, fields)
    text = _text(fields, "freq")
    answer = response_of(robot, None if text is None else frequency_range(text), waveform=drive, method="modal")
    return _reply(answer.to_json(), {"name": robot.name})


def walk(path: Path, fields: Fields, progress: Callable[[float, str], None] | None = None,
         cancelled: Callable[[], bool] | None = None) -> dict[str, Any]:
    """``softbot walk ROBOT.toml [--freq F|RANGE] [--voltage U | --amplitude A] [--cycles N] [--steps N] --json``.

    A speed curve is computed in chunks of frequencies with the curve's one solver and cycle count (those
    the CLI's single batch uses): ``progress(fraction, text)`` after each chunk, and ``cancelled()`` asked
    between chunks (a chunk under way runs to its end; then ``Cancelled`` is raised)."""
    import numpy as np

    from softbot.analyses import gait
    from softbot.robotfile.document import kind_name, load_robot_file, with_values
    from softbot.robotfile.walker import check_walk_counts, read_drive
    from softbot.studies.kinds.walk_answers import load

    tell = progress or (lambda f, t: None)
    cycles = _int(fields, "cycles", "--cycles", None)
    steps = _int(fields, "steps", "--steps", None)
    check_walk_counts(cycles, steps)
    doc = with_values(load_robot_file(path), parse_sets(_sets(fields)))
    if kind_name(doc) != "walker":  # decided where the file is read (robotfile.document.kind_name)
        raise InputError("walk", f"{path.name} has no [walk] table: it is not a walking robot")
    tell(0.0, "preparing the modal basis")
    robot = load(doc)
    freqs, amp = read_drive(_text(fields, "freq"), _text(fields, "voltage"), _text(fields, "amplitude"),
                            robot.amplitude_unit)  # the reader softbot walk uses (robotfile.walker)
    amp = robot.amplitude if amp is None else amp
    p = gait.prepare(robot)
    measure = gait.measured_cycles(robot, cycles)
    name = str(doc.get("name", path))
    f_list = np.array([robot.frequency]) if freqs is None else freqs
    if len(f_list) == 1:
        tell(0.1, f"walking at {f_list[0]:.4g} Hz (and again at half the time step)")
        g = _one_gait(p, f_list, amp, steps, cycles, measure)
        out = g.to_json()
        out["robot"] = name
        out["mass_g"] = robot.model.total_mass * 1e3
        out["free_modes_hz"] = [float(f) for f in gait.natural_frequencies_hz(p)]
        out.pop("trajectories", None)  # the CLI prints them only with --trajectories
        return _reply(out, {"name": name, "gait": gait_frames(gait.drawing(p, g), float(f_list[0]))})
    # the curve's one solver and cycle count, as walk_batch chooses them for the whole range
    solver = gait._solver([p], f_list, steps)
    n_meas = robot.settings.measure_cycles if measure is None else measure
    n_cyc = gait.settle_cycles(p, f_list) + n_meas if cycles is None else cycles
    gaits: list[Any] = []
    chunk = WALK_CHUNK
    for k in range(0, len(f_list), chunk):
        if cancelled is not None and cancelled():
            raise Cancelled()
        tell(k / len(f_list), f"frequencies {k + 1}-{min(k + chunk, len(f_list))} of {len(f_list)}")
        part = f_list[k:k + chunk]
        gaits += gait.walk_batch(p, part, np.full(len(part), amp), cycles=n_cyc, measure_cycles=n_meas,
                                 solver=solver)
    if cancelled is not None and cancelled():
        raise Cancelled()
    tell(0.95, "checking the peak at half the time step")
    curve = gait.peak_checked(gait.SpeedCurve(tuple(gaits)), p, cycles, measure)
    return _reply({**curve.to_json(), "robot": name}, {"name": name})


def _one_gait(p: Any, f_list: Any, amp: float, steps: int | None, cycles: int | None, measure: int | None) -> Any:
    import numpy as np

    from softbot.analyses import gait

    # with its trajectories, for the drawing (the numbers are those of a walk without: recording changes none)
    return gait.walk_batch(p, f_list, np.full(1, amp), steps_per_cycle=steps, cycles=cycles,
                           measure_cycles=measure, trajectories=True, check_dt=True)[0]


GAIT_CYCLES = 2  # the last drive cycles the page animates (of those the gait recorded: its last measured one)
GAIT_FRAMES = 80  # at most, evenly spaced over them


def gait_frames(d: dict[str, Any], frequency: float) -> dict[str, Any]:
    """The last ``GAIT_CYCLES`` cycles of a gait as frames for the walking page (mm, ms): each node drawn at
    ``xy0 + u_rigid + magnify * u_elastic`` (``gait.drawing``'s split, as ``softbot walk --animate`` draws it:
    the travel true to scale, the vibration magnified), the feet and which of them touch the ground."""
    import numpy as np

    from softbot.interfaces.animate import auto_magnify

    t = np.asarray(d["t"], dtype=float)
    keep = np.flatnonzero(t >= t[-1] - GAIT_CYCLES / frequency - 1e-12)
    idx = keep[np.linspace(0, len(keep) - 1, min(GAIT_FRAMES, len(keep))).round().astype(int)]
    xy0 = np.asarray(d["xy0"], dtype=float)
    u_el = np.asarray(d["u_elastic"], dtype=float)
    magnify = auto_magnify(xy0, u_el[keep])
    drawn = xy0[None] + np.asarray(d["u_rigid"], dtype=float)[idx] + magnify * u_el[idx]
    return {"t_ms": (t[idx] - t[idx[0]]) * 1e3, "xy_mm": drawn * 1e3, "elements": np.asarray(d["elements"]).tolist(),
            "feet": [int(k) for k in d["feet"]], "in_contact": np.asarray(d["in_contact"], dtype=bool)[idx],
            "ground_y_mm": float(d["ground_y"]) * 1e3, "magnify": magnify,
            "travel_mm": float(np.mean(drawn[-1, :, 0] - drawn[0, :, 0])) * 1e3}


def _targets(fields: Fields) -> list[str]:
    raw = fields.get("target") or []
    items = raw.splitlines() if isinstance(raw, str) else list(raw)
    return [str(t).strip() for t in items if str(t).strip()]


def design_chain(fields: Fields, progress: Callable[[float, str], None] | None = None) -> dict[str, Any]:
    """``softbot design chain --target .. [--target ..] --blocks .. --from .. --phi .. --voltage .. --custom
    --dir-scale .. --top .. --json`` (the search's limits at the command's defaults: --max-chains 2000000,
    --beam 2000, --max-nodes 200000, no --prove), read by the command's own reader. One search: it tells it
    started; it never asks whether to stop, so the explorer runs it in a process a cancel ends (worker.py)."""
    from softbot.interfaces.design_readers import design_chain as search
    from softbot.interfaces.design_readers import read_design_chain

    tell = progress or (lambda f, t: None)
    custom = str(fields.get("custom", "")).strip().lower() in ("1", "true", "yes", "on")  # a checkbox
    given = {n: _text(fields, n) for n in ("blocks", "from", "phi", "voltage", "dir_scale", "top")}
    inputs = read_design_chain({**given, "target": _targets(fields), "custom": custom})
    tell(0.05, f"searching chains of {inputs.blocks} block(s) for {len(inputs.targets)} target(s)")
    return _reply(search(inputs).to_json())


GRIPPER_FIELDS = ("object_mass", "object_width", "friction", "safety", "blocks", "from", "fingers", "base_angle",
                  "base_gap", "voltage", "top", "verify")


def design_gripper(fields: Fields, progress: Callable[[float, str], None] | None = None) -> dict[str, Any]:
    """``softbot design gripper --object-mass .. --object-width .. --friction .. --safety .. --blocks .. --from ..
    --fingers .. --base-angle .. --base-gap .. --voltage .. --top .. --verify .. --json`` (an empty field: the
    command's default), read by the command's own reader. One search, as the chain design's: it tells it
    started, and runs in a process a cancel ends."""
    from softbot.interfaces.design_readers import design_gripper as search
    from softbot.interfaces.design_readers import read_design_gripper

    tell = progress or (lambda f, t: None)
    inputs = read_design_gripper({n: _text(fields, n) for n in GRIPPER_FIELDS})
    fingers = len(inputs.ids) ** inputs.blocks
    tell(0.05, f"screening {fingers} finger(s) of {inputs.blocks} blocks at {len(inputs.base_angles)} base "
               "angle(s), then forward grasp solves of the best")
    return _reply(search(inputs).to_json())


MAP_POINTS = 400  # frequencies x amplitudes of one speed map


def _drive_path(doc: dict[str, Any], key: str) -> str:
    """The field holding the drive's ``frequency`` or ``amplitude``: ``walk.KEY``, or the parameter it names."""
    ref = doc.get("walk", {}).get(key)
    if isinstance(ref, str) and ref.strip() in doc.get("parameters", {}):
        return f"parameters.{ref.strip()}"
    return f"walk.{key}"


def speed_map(path: Path, fields: Fields, progress: Callable[[float, str], None] | None = None,
              cancelled: Callable[[], bool] | None = None) -> dict[str, Any]:
    """A walking robot's speed over drive frequency x amplitude: for each amplitude, the frequencies in one
    batch, through ``studies.walking.batched_outputs`` (what ``softbot sweep ... --peak-over frequency=..``
    evaluates at each of its points). ``progress`` after each amplitude, ``cancelled()`` asked between them.
    Each point keeps the outputs a sweep keeps, its validity booleans among them (a sweep keeps no flag list)."""
    import numpy as np

    from softbot import validity
    from softbot.robotfile.document import kind_name, load_robot_file, with_values
    from softbot.studies.kinds.walk_answers import batched_outputs, load
    from softbot.units import parse_range

    tell = progress or (lambda f, t: None)
    doc = with_values(load_robot_file(path), parse_sets(_sets(fields)))
    if kind_name(doc) != "walker":
        raise InputError("walk", f"{path.name} has no [walk] table: it is not a walking robot")
    unit = load(doc).amplitude_unit
    ranges = []
    for name, dim in (("freq", "frequency"), ("amplitude", "voltage" if unit == "V" else "force")):
        text = _text(fields, name)
        if text is None:
            raise InputError(f"--{name}", "required: a list or a range start:stop:step")
        values = parse_range(text, dim, f"--{name}")
        if values.size == 0 or not np.all(values > 0):
            raise InputError(f"--{name}", f"needs positive values, got {text!r}")
        ranges.append(values)
    freqs, amps = ranges
    validity.FRAME.check({"drive_frequency": freqs}, {"drive_frequency": "--freq"})
    if freqs.size * amps.size > MAP_POINTS:
        raise InputError("--freq", f"{freqs.size} x {amps.size} points; at most {MAP_POINTS} in one map")
    f_path, a_path = _drive_path(doc, "frequency"), _drive_path(doc, "amplitude")
    rows: list[list[dict[str, Any]]] = []
    for k, a in enumerate(amps):
        if cancelled is not None and cancelled():
            raise Cancelled()
        tell(k / len(amps), f"amplitude {k + 1} of {len(amps)}: {a:.4g} {unit}, {len(freqs)} frequencies")
        rows.append(batched_outputs(with_values(doc, {a_path: f"{float(a)!r} {unit}"}), f_path, freqs))
    keys = ("speed_mm_s", "speed_sem_mm_s", "jumping", "steady", "not_converged", "above_coercive_field",
            "deflection_not_small", "modes_unresolved")
    out = {"robot": str(doc.get("name", path)), "freq_hz": freqs, "amplitude": amps, "amplitude_unit": unit,
           **{key: [[r[key] for r in row] for row in rows] for key in keys}}
    return _reply(out, {"name": out["robot"]})


class Cancelled(Exception):
    """A job stopped at a person's request."""


class Failed(Exception):
    """A job's failure already put in words (a design worker's ``TypeName: message``, or how its process
    ended): shown as it is, not wrapped in another exception's name."""
