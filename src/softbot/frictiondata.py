"""Friction pairs as data (``softbot/data/friction/*.toml``), each entry with its source.

Convention, used everywhere in softbot: *forward* is the robot's intended direction of travel (+x of
the robot frame); a foot sliding forward meets the forward coefficients. Coefficients are given as
static/kinetic x forward/backward (x sideways where stated). A coefficient a paper does not state is
absent (None), never invented.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from typing import Any

from softbot.errors import InputError

_KEYS = (
    "mu_static_forward",
    "mu_static_backward",
    "mu_kinetic_forward",
    "mu_kinetic_backward",
    "mu_static_sideways",
    "mu_kinetic_sideways",
)


@dataclass(frozen=True)
class FrictionPair:
    name: str
    source: str
    mu_static_forward: float | None = None
    mu_static_backward: float | None = None
    mu_kinetic_forward: float | None = None
    mu_kinetic_backward: float | None = None
    mu_static_sideways: float | None = None
    mu_kinetic_sideways: float | None = None
    extra: tuple[tuple[str, Any], ...] = ()

    def anisotropy(self, kind: str = "kinetic") -> float | None:
        """backward / forward coefficient ratio (> 1 means the foot grips when pushed back)."""
        f = getattr(self, f"mu_{kind}_forward")
        b = getattr(self, f"mu_{kind}_backward")
        if f is None or b is None or f == 0:
            return None
        return b / f


@lru_cache(maxsize=1)
def _entries() -> dict[str, FrictionPair]:
    out: dict[str, FrictionPair] = {}
    folder = resources.files("softbot") / "data" / "friction"
    for item in sorted(folder.iterdir(), key=lambda p: p.name):
        if not item.name.endswith(".toml"):
            continue
        for name, e in tomllib.loads(item.read_text(encoding="utf-8")).items():
            if name in out or "source" not in e:
                raise RuntimeError(f"friction entry {name!r} in {item.name}: duplicate or without source")
            vals = {k: (float(e[k]) if k in e else None) for k in _KEYS}
            extra = tuple((k, v) for k, v in e.items() if k not in _KEYS and k != "source")
            out[name] = FrictionPair(name=name, source=str(e["source"]), extra=extra, **vals)
    return out


def friction_names() -> list[str]:
    return sorted(_entries())


def get_friction(name: str) -> FrictionPair:
    entries = _entries()
    if name not in entries:
        raise InputError("friction", f"unknown friction pair {name!r}; known: {', '.join(sorted(entries))}")
    return entries[name]


def foot_coefficients(name: str, kinetic_ratio: float, field: str,
                      angle: tuple[str, float] | None = None) -> tuple[tuple[float, float, float, float], str]:
    """A foot's (static forward, static backward, kinetic forward, kinetic backward) coefficients of
    the entry ``name``, and its source; a kinetic coefficient the entry does not state is
    ``kinetic_ratio`` times the static one (the robot file's assumption, stated there).

    ``field`` is the robot-file field refusals name. ``angle`` (its field, degrees): the entry was chosen
    by a spike angle (``name`` = family + ``_NNdeg``), so a missing one lists the angles measured for its
    family, named on the angle's field."""
    try:
        pair = get_friction(name)
    except InputError as exc:
        if angle is None:
            raise InputError(field, exc.message) from None
        angle_field, deg = angle
        fam = name.rsplit("_", 1)[0]
        k = len(fam) + 1
        have = sorted(int(n[k:-3]) for n in friction_names()
                      if n.startswith(f"{fam}_") and n.endswith("deg") and n[k:-3].isdigit())
        raise InputError(angle_field, f"no measured friction for {deg:g} deg; measured: "
                         f"{', '.join(str(h) for h in have) or 'none'} deg") from None
    sf, sb = pair.mu_static_forward, pair.mu_static_backward
    if sf is None or sb is None:
        raise InputError(field, f"{name} has no static forward/backward coefficients")
    kf = pair.mu_kinetic_forward if pair.mu_kinetic_forward is not None else kinetic_ratio * sf
    kb = pair.mu_kinetic_backward if pair.mu_kinetic_backward is not None else kinetic_ratio * sb
    return (sf, sb, kf, kb), pair.source
