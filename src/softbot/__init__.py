"""softbot: models, simulates and designs robots driven by smart materials.

The numerical core is JAX in float64; importing softbot switches x64 on once, here, so every
module below may assume it.
"""

import jax as _jax

_jax.config.update("jax_enable_x64", True)

from softbot.errors import InputError  # noqa: E402
from softbot.units import parse_quantity, to_si  # noqa: E402

__all__ = ["InputError", "parse_quantity", "to_si", "__version__"]
__version__ = "0.1.0"
