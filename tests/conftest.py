import os

os.environ.setdefault("MPLBACKEND", "Agg")

import softbot  # noqa: E402,F401  (enables float64)
