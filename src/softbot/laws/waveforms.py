"""Drive waveforms: the unit drive at phase = ω t, as values (hashable: part of a compiled step).

A robot file names one by a word (``walk.waveform``); ``waveform_of`` turns the word into its value
when the file is read (softbot.robotfile.walker), so the walking engine receives values, not words.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, ClassVar

import jax.numpy as jnp

Array = Any


# --- drive waveforms: unit drive at phase = ω t (hashable values: part of the compiled step) ---

@dataclass(frozen=True)
class Sine:
    """sin(ω t)."""

    name: ClassVar[str] = "sine"

    def __call__(self, phase: Array) -> Array:
        return jnp.sin(phase)


@dataclass(frozen=True)
class Square:
    """±1, the sign of the sine."""

    name: ClassVar[str] = "square"

    def __call__(self, phase: Array) -> Array:
        return jnp.where(jnp.sin(phase) >= 0.0, 1.0, -1.0)


@dataclass(frozen=True)
class OnOff:
    """0/1: a unipolar actuator (a DEA) switched on for the first half-cycle."""

    name: ClassVar[str] = "onoff"

    def __call__(self, phase: Array) -> Array:
        return jnp.where(jnp.sin(phase) >= 0.0, 1.0, 0.0)


@dataclass(frozen=True)
class DeaSine:
    """((1 + sin)/2)²: the force of a DEA, ∝ V², under a unipolar sine voltage."""

    name: ClassVar[str] = "dea_sine"

    def __call__(self, phase: Array) -> Array:
        return (0.5 * (1.0 + jnp.sin(phase))) ** 2


Waveform = Sine | Square | OnOff | DeaSine
WAVEFORMS: Mapping[str, Waveform] = MappingProxyType({w.name: w for w in (Sine(), Square(), OnOff(), DeaSine())})


def waveform_of(name: str | Waveform) -> Waveform:
    """The waveform a robot file's word names (``walk.waveform``); a waveform value passes through."""
    if not isinstance(name, str):
        return name
    try:
        return WAVEFORMS[name]
    except KeyError:
        raise ValueError(f"unknown waveform {name!r}; one of {tuple(WAVEFORMS)}") from None


__all__ = ["WAVEFORMS", "DeaSine", "OnOff", "Sine", "Square", "Waveform", "waveform_of"]
