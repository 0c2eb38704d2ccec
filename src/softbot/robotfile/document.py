"""Robot files as documents: reading one (TOML with units) and setting its fields by name.

A robot file names its ``kind`` at the top (``kind = "frame"``: frames, walking robots included;
``kind = "chain"``: chains of DEA/NiTi blocks and grippers). ``--set`` and ``sweep --over`` change
the document before it is validated, by name (``with_values``), so every numeric field of every robot
file can be overridden or swept without the kind knowing about it. ``kind_name`` decides once, from
the document, which kind of robot it describes (a frame with a ``[walk]`` table walks); what a kind
reads and computes is its ``Kind`` in ``softbot.studies.kinds.registry``, the one registry.
"""

from __future__ import annotations

import copy
import tomllib
from pathlib import Path
from typing import Any

from softbot.errors import InputError

# the words a robot file's ``kind`` takes (each file kind is one or two robot kinds: ``kind_name``)
FILE_KINDS = ("chain", "frame")


def kind_name(doc: dict[str, Any]) -> str:
    """The robot kind of a document, decided here once: a frame file with a ``[walk]`` table is a
    ``walker`` (the walking engine's robot), a chain file with ``[gripper]`` or ``[object]`` tables a
    ``gripper``; otherwise its ``kind`` as written."""
    kind = doc.get("kind")
    if kind == "frame" and doc.get("walk") is not None:
        return "walker"
    if kind == "chain" and (doc.get("gripper") is not None or doc.get("object") is not None):
        return "gripper"
    return str(kind)


def load_robot_file(path: str | Path) -> dict[str, Any]:
    p = Path(path)
    if not p.is_file():
        raise InputError("ROBOT", f"no such robot file {str(p)!r}")
    try:
        doc = tomllib.loads(p.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise InputError(str(p), f"not valid TOML ({exc})") from None
    except UnicodeDecodeError:
        raise InputError(str(p), "not a UTF-8 text file") from None
    if "kind" not in doc:
        raise InputError(f"{p.name}: kind", f"missing; one of {', '.join(FILE_KINDS)}")
    doc["__file__"] = str(p)
    return doc


def _paths(doc: Any, prefix: str = "") -> list[tuple[str, Any]]:
    out: list[tuple[str, Any]] = []
    items: list[tuple[str, Any]] = []
    if isinstance(doc, dict):
        items = [(str(k), v) for k, v in doc.items() if not str(k).startswith("__")]
    elif isinstance(doc, list):  # array tables ([[feet]]): entries by index, feet.0.friction
        items = [(str(i), v) for i, v in enumerate(doc)]
    for k, v in items:
        path = f"{prefix}.{k}" if prefix else k
        out.append((path, v))
        out.extend(_paths(v, path))
    return out


def settable_names(doc: dict[str, Any]) -> list[str]:
    """Dotted paths of the scalar (number or quantity-string) fields of a robot document."""
    return [p for p, v in _paths(doc) if isinstance(v, int | float | str) and not isinstance(v, bool)]


def resolve_name(doc: dict[str, Any], name: str) -> str:
    """A dotted path into ``doc`` for ``name``: itself if it exists, else the unique field of that last name."""
    scalars = settable_names(doc)
    if name in scalars:
        return name
    matches = [p for p in scalars if p.rsplit(".", 1)[-1] == name]
    if len(matches) == 1:
        return matches[0]
    params = [p for p in matches if p.startswith("parameters.")]
    if len(matches) > 1 and len(params) == 1:
        return params[0]  # the other fields of that name refer to the parameter (walk.frequency = "frequency")
    if len(matches) > 1:
        raise InputError(f"--set {name}", f"ambiguous; write one of {', '.join(matches)}")
    raise InputError(f"--set {name}", f"no such field in the robot file; fields: {', '.join(scalars)}")


def with_values(doc: dict[str, Any], values: dict[str, Any]) -> dict[str, Any]:
    """A copy of ``doc`` with fields set by (dotted or unique) name; values keep their units as strings."""
    new = copy.deepcopy(doc)
    for name, value in values.items():
        path = resolve_name(new, name).split(".")
        node: Any = new
        for key in path[:-1]:
            node = node[int(key)] if isinstance(node, list) else node[key]
        if isinstance(node, list):
            node[int(path[-1])] = value
        else:
            node[path[-1]] = value
    return new


def parse_sets(items: list[str]) -> dict[str, str]:
    """``--set`` items ``["t0=50um", "a=1,b=2"]`` -> {"t0": "50um", ...} (the CLI's and the explorer's one
    reader). Values stay strings: the model parses units."""
    out: dict[str, str] = {}
    for item in items:
        if "=" not in item:
            raise InputError("--set", f"{item!r} must be NAME=VALUE, e.g. t0=50um")
        name, value = item.split("=", 1)
        name, value = name.strip(), value.strip()
        if not name or not value:
            raise InputError("--set", f"{item!r} must be NAME=VALUE, e.g. t0=50um")
        out[name] = value
    return out
