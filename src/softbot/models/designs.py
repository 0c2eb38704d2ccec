"""The building-block paper's design grid and look-up-table IDs (Section 4, Table 4).

84 designs: D ∈ {0.31, 0.44, 0.62, 0.763} mm × L ∈ {10, 12.5, 15} mm × λ1 ∈ {1.5, …, 2.1}, λ1 λ2 = 2.5.
IDs run with λ1 fastest, then L, then D: ID = 1 + 21 i_D + 7 i_L + i_λ (ID 4 = 0.31/10/1.8,
ID 35 = 0.44/12.5/2.1, ID 63 = 0.62/15/2.1, as in the paper).
"""

from __future__ import annotations

from softbot.errors import InputError

DESIGN_D = (0.31e-3, 0.44e-3, 0.62e-3, 0.763e-3)
DESIGN_L = (10e-3, 12.5e-3, 15e-3)
DESIGN_LAMBDA1 = (1.5, 1.6, 1.7, 1.8, 1.9, 2.0, 2.1)
N_DESIGNS = len(DESIGN_D) * len(DESIGN_L) * len(DESIGN_LAMBDA1)

# The D-optimal validation IDs (Table 1) and the paper's chain configurations (Section 4.2).
TABLE1_IDS = (4, 8, 15, 22, 35, 39, 43, 53, 63)
PAPER_CONFIGURATIONS = ((63, 35, 4), (43, 39, 15), (63, 43, 39, 22, 15, 4))
PAPER_LOADS_G = (1.0, 3.0, 6.0, 11.0, 21.0)  # 0/2/5/10/20 g weights + 1 g of VICON markers


def design(design_id: int) -> tuple[float, float, float]:
    """(D, L, λ1) in SI for a look-up-table ID (1–84)."""
    if not isinstance(design_id, int) or not 1 <= design_id <= N_DESIGNS:
        raise InputError("id", f"{design_id!r} is not a design ID; IDs are 1 to {N_DESIGNS}")
    i = design_id - 1
    i_d, rest = divmod(i, len(DESIGN_L) * len(DESIGN_LAMBDA1))
    i_l, i_lam = divmod(rest, len(DESIGN_LAMBDA1))
    return DESIGN_D[i_d], DESIGN_L[i_l], DESIGN_LAMBDA1[i_lam]


def all_designs() -> list[tuple[int, float, float, float]]:
    return [(i, *design(i)) for i in range(1, N_DESIGNS + 1)]


def parse_ids(text: str) -> list[int]:
    parts = [t.strip() for t in str(text).split(",")]
    if not parts or any(not t for t in parts):
        raise InputError("--ids", f"{text!r} must be a comma-separated list of design IDs, e.g. 63,35,4")
    out = []
    for t in parts:
        try:
            n = int(t)
        except ValueError:
            raise InputError("--ids", f"{t!r} is not a design ID; IDs are integers 1 to {N_DESIGNS}") from None
        design(n)
        out.append(n)
    return out
