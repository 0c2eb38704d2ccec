"""Options shared by the building-block commands (block, chain, table, grasp, calibrate).

The readers live in ``softbot.robotfile.chain`` (the same ones read a chain robot file); they are
imported on use, so that ``--help`` loads neither pint nor pydantic."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import numpy as np


def add_voltage_option(p: argparse.ArgumentParser, default: str | None = "0:2.8:0.1kV") -> None:
    shown = default or "0:2.8:0.1kV"
    p.add_argument(
        "--voltage", default=default, help=f"voltage or ramp start:stop:step or list, with unit (default {shown})"
    )


def parse_voltages(text: str) -> np.ndarray:
    from softbot.robotfile.chain import voltage_ramp

    return voltage_ramp(text)


def parse_loads(text: str, field: str = "--load") -> np.ndarray:
    """Tip loads as masses ("1,3,6g": their weights) or forces ("0.01,0.03N"), in newtons."""
    from softbot.robotfile.chain import tip_loads

    return tip_loads(text, field)


def overrides(args: argparse.Namespace) -> dict[str, float]:
    from softbot.interfaces.cli.common import parse_sets
    from softbot.robotfile.block_inputs import parse_overrides

    return parse_overrides(parse_sets(args.set))
