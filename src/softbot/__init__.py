"""softbot: models, simulates and designs robots driven by smart materials.

The numerical core is JAX in float64; importing softbot switches x64 on once, here, so every
module below may assume it.
"""

import jax as _jax

_jax.config.update("jax_enable_x64", True)


def _enable_compilation_cache() -> None:
    """Persist XLA compilations across runs, so a second ``softbot`` call starts in well under a second.

    ``SOFTBOT_JAX_CACHE=0`` turns it off; ``SOFTBOT_JAX_CACHE=/some/dir`` moves it.
    """
    import os

    where = os.environ.get("SOFTBOT_JAX_CACHE", "")
    if where == "0":
        return
    if not where:
        base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
        where = os.path.join(base, "softbot", "jax")
    try:
        os.makedirs(where, exist_ok=True)
    except OSError:
        return
    _jax.config.update("jax_compilation_cache_dir", where)
    _jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.05)
    _jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)


_enable_compilation_cache()

from softbot.errors import InputError  # noqa: E402
from softbot.units import parse_quantity, to_si  # noqa: E402

__all__ = ["InputError", "parse_quantity", "to_si", "__version__"]
__version__ = "0.1.0"
