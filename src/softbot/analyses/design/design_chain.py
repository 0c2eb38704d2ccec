"""Inverse design of a chain of blocks: which designs, direction angles and voltages put the tip where asked.

The search, in three steps, each exact for what it claims:

1. **Discrete search** over m blocks drawn from candidate look-up-table designs, each with a direction
   angle φ from its allowed set. Every chain is solved *coupled* (``analyses.chain_batch``: internal
   energies, block weights, tip load) at each target's voltage and load; a target without a voltage
   is evaluated at every voltage of the grid and the best one kept. Where the space is small enough
   (``max_chains``; m = 3 over all 84 designs is 592,704 chains) every chain is evaluated
   (``exhaustive``). Otherwise a **beam search** grows chains base to tip, keeping the ``beam`` most
   promising prefixes at each level, ranked by an estimate: the prefix's coupled equilibrium with the
   blocks still to come lumped as a weight at its end, and its distance to each target less their
   reach. The ranking is a heuristic; what the search *states* is rigorous: every pruned prefix gets a
   lower bound on the error of any completion of it (``analyses.chain_bounds``: the angles each block
   can take under any load its completion could hang on it, the deviation of the prefix's end those
   angles allow, and the cone the blocks to come can reach from it), and the smallest is reported with
   the gap (best search error found less that bound; 0: no chain of the space beats the answer). With
   ``prove`` a gap is then closed by **branch and bound**: from the root, every prefix whose bound is
   above the beam's best error is pruned, the rest expanded, and the chains left at the last level all
   solved; it stops (and says where, with the bound it has) when more than ``max_nodes`` prefixes
   survive a level. Bounds and gap are on the search error (the table designs, the φ sets, the voltage
   grid, chains whose batched solve certifies an equilibrium), before refinement.
2. **Continuous refinement** of free voltages (and, with ``custom``, every block's D, L, λ1 within the
   table's range, the calibrated envelope) by least squares, with the Jacobian through the equilibrium
   by implicit differentiation (θ̂ = θ* − H⁻¹ ∇U(θ*, x) with θ*, H held: exact at θ*, as in
   ``studies.calibrate``).
3. **Verification** of every candidate by the forward path-following solve (``analyses.bending.sweep_chain``
   from 0 V to each target's voltage, as ``softbot chain`` would compute it). The reported error is that
   of the verified solve; a candidate whose ramp is not stable and converged all the way is dropped, and
   the drop is reported.

Error of a chain: the root mean square over targets of |tip − p| (m), with a direction target adding
(``dir_scale`` × angle between the tip axis and the asked direction)², dir_scale in m per rad.

This module holds the search's driver (``design_chain``); its answer is ``design_chain_results``, the
discrete search ``design_chain_search``, the refinement and verification ``design_chain_refine``; each
name stays importable from here.
"""

from __future__ import annotations

import math
import time

import numpy as np

from softbot.analyses.design.design_chain_refine import _merge, _refine, _verify
from softbot.analyses.design.design_chain_results import CUSTOM_BOUNDS as CUSTOM_BOUNDS
from softbot.analyses.design.design_chain_results import EXHAUSTIVE_MAX as EXHAUSTIVE_MAX
from softbot.analyses.design.design_chain_results import METHOD_BEAM as METHOD_BEAM
from softbot.analyses.design.design_chain_results import METHOD_EXHAUSTIVE as METHOD_EXHAUSTIVE
from softbot.analyses.design.design_chain_results import Certificate as Certificate
from softbot.analyses.design.design_chain_results import ChainDesign as ChainDesign
from softbot.analyses.design.design_chain_results import ChainDesignResult as ChainDesignResult
from softbot.analyses.design.design_chain_search import _beam, _Bounds, _certify, _exhaustive, _Space
from softbot.analyses.design.design_chain_search import design_table as design_table
from softbot.analyses.design.design_inputs import TipTarget
from softbot.models.designs import design
from softbot.results import Flag
from softbot.robotfile.block_inputs import check_values


# ---------------------------------------------------------------------------------------- search
def design_chain(
    targets: list[TipTarget],
    m: int,
    ids: list[int],
    phis: list[list[float]],
    grid: np.ndarray,
    top_k: int = 5,
    custom: bool = False,
    dir_scale: float = 0.01,
    max_chains: int = EXHAUSTIVE_MAX,
    beam: int = 2000,
    batch_size: int = 1024,
    refine: bool = True,
    prove: bool = False,
    max_nodes: int = 200_000,
) -> ChainDesignResult:
    """The top-k chains of m blocks from ``ids`` (φ per block from ``phis``) for ``targets``; see the
    module docstring. ``grid``: voltages (V) tried for targets without one. ``prove``: after a beam
    search with a gap, branch and bound with the beam's best as incumbent, up to ``max_nodes`` live
    prefixes per level."""
    t0 = time.perf_counter()
    sp = _Space(ids=ids, phis=phis, targets=targets, grid=np.asarray(grid, dtype=float), dir_scale=dir_scale)
    table = design_table(ids)
    space = math.prod(len(ids) * len(p) for p in phis)
    per_chain = sp.per_chain
    keep = max(3 * top_k, top_k + 5)  # spares: some may be dropped at verification or refined apart
    bound: float | None
    n_pruned = 0
    certificate: Certificate | None = None
    if space * per_chain <= max_chains:
        index, phi, volts, err2, _ = _exhaustive(table, sp, m, keep, batch_size)
        evaluated, search, bound = space * per_chain, "exhaustive", None
    else:
        bounds = _Bounds(table, sp, m, batch_size)  # the beam's and the branch and bound's: angle samples once
        index, phi, volts, err2, evaluated, pb, n_pruned = _beam(table, sp, m, keep, beam, bounds, batch_size)
        search, bound = "beam", (None if not np.isfinite(pb) else pb)
        if prove and n_pruned and len(err2) and bound is not None and bound < math.sqrt(err2[0] / len(targets)):
            certificate, found = _certify(table, sp, m, float(err2[0]), keep, max_nodes, bounds, batch_size)
            evaluated += certificate.solved
            bound = certificate.bound
            index, phi, volts, err2 = _merge((index, phi, volts, err2), found, keep)
    designs: list[ChainDesign] = []
    dropped: list[str] = []
    T = len(targets)
    for row, ph, vv, e2 in zip(index, phi, volts, err2, strict=True):
        chosen = tuple(ids[i] for i in row)
        blocks = [dict(zip(("D", "L", "lambda1"), design(i), strict=True)) for i in chosen]
        search_error = float(np.sqrt(e2 / T))
        label = ",".join(map(str, chosen)) + " phi " + ",".join(f"{np.degrees(p):g}" for p in ph) + " deg"
        if refine:
            try:
                blocks2, vv2 = _refine(blocks, ph, vv, sp, custom)
            except (np.linalg.LinAlgError, ValueError) as exc:
                blocks2, vv2 = blocks, vv
                dropped.append(f"{label}: refinement failed ({exc}); kept the search's values")
        else:
            blocks2, vv2 = blocks, vv
        if custom:
            for k, b in enumerate(blocks2):
                check_values(b, where=f"custom block {k + 1}: ")
        d, why = _verify(chosen, blocks2, ph, np.asarray(vv2, dtype=float), sp, search_error)
        if d is None and (refine and (custom or any(t.voltage is None for t in targets))):
            d, why2 = _verify(chosen, blocks, ph, np.asarray(vv, dtype=float), sp, search_error)
            if d is not None:
                dropped.append(f"{label}: refined design not stable ({why}); the unrefined one kept")
        if d is None:
            dropped.append(f"{label}: {why}")
            continue
        designs.append(d)
    designs = sorted(designs, key=lambda d: d.error)[:top_k]
    method = METHOD_EXHAUSTIVE if search == "exhaustive" else METHOD_BEAM
    flags: dict[str, Flag] = {}
    for d in designs:
        for f in d.flags:
            flags.setdefault(f.name, f)
    return ChainDesignResult(targets=tuple(targets), designs=tuple(designs), search=search, evaluated=evaluated,
                             space=space, bound=bound, pruned=n_pruned, certificate=certificate,
                             dropped=tuple(dropped), seconds=time.perf_counter() - t0,
                             method=method, custom=custom, flags=tuple(flags.values()))


__all__ = ["ChainDesign", "ChainDesignResult", "design_chain", "design_table"]
