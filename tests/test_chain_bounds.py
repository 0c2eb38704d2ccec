"""The design search's prefix bound (``analyses.chain_bounds``): each inequality it rests on, and the bound
itself against the solved errors of every completion of random prefixes (3-D chains, tip loads)."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from softbot.analyses.chain_batch import solve_design_chains
from softbot.analyses.chain_bounds import angle_grid, cone_distance, enclose, prefix_lower_bounds, rest_bounds
from softbot.analyses.design.design_chain import design_table
from softbot.components import dea_block as blk
from softbot.models import chain as ch
from softbot.models.kinematics import arc_point

IDS = [1, 4, 21, 35, 36, 50, 63, 84]
TABLE = design_table(IDS)


def test_unit_arc_chord_derivative_is_at_most_half():
    """f(θ) = chord of a unit arc: |f| ≤ 1 and |f'| ≤ ½ (the bound's |a'| ≤ h + |D|/2)."""
    th = jnp.linspace(-6.0, 6.0, 24001)
    f = jax.vmap(lambda t: arc_point(1.0, t, 0.0))
    df = jax.vmap(jax.jacfwd(lambda t: arc_point(1.0, t, 0.0)))
    assert float(jnp.max(jnp.linalg.norm(f(th), axis=1))) <= 1.0 + 1e-12
    n = np.asarray(jnp.linalg.norm(df(th), axis=1))
    assert n.max() <= 0.5 + 1e-12 and n.max() > 0.4999  # tight at θ = 0


@pytest.mark.parametrize("s, own", [(1.0, lambda h, D: h + D / 2), (0.5, lambda h, D: h / 2 + D / 4)])
def test_arc_derivative_bounds_hold_for_every_design(s, own):
    th = jnp.linspace(-1.9, 1.2, 3101)

    def point(t, p):
        return arc_point(ch.centreline_length(t, p), t, 0.3, s)

    d = jax.vmap(lambda p: jax.vmap(lambda t: jax.jacfwd(point)(t, p))(th))(TABLE)
    D = np.abs(np.asarray(jax.vmap(lambda p: ch.centreline_length(th, p))(TABLE)))
    bound = own(np.asarray(TABLE.h)[:, None], D)
    assert np.all(np.linalg.norm(np.asarray(d), axis=-1) <= bound * (1 + 1e-12))


@pytest.mark.parametrize("voltage", [0.0, 2500.0])
def test_angle_enclosure_holds_the_equilibrium_of_every_torque_up_to_the_bound(voltage):
    g = angle_grid(TABLE, voltage)
    assert np.all(np.asarray(g.increasing))  # U_int' increases on the reachable range of every design
    rng = np.random.default_rng(3)
    dU = jax.jit(jax.grad(blk.internal_energy))
    for _ in range(40):
        d = int(rng.integers(len(IDS)))
        q = float(rng.uniform(-0.03, 0.03))
        p = jax.tree_util.tree_map(lambda a, d=d: a[d], TABLE)
        lo_, hi_ = float(g.lo[d]) + 1e-3, float(g.hi[d]) - 1e-3  # the root of U' = q by bisection
        if not dU(lo_, voltage, p) < q < dU(hi_, voltage, p):
            continue
        for _ in range(80):
            mid = 0.5 * (lo_ + hi_)
            lo_, hi_ = (mid, hi_) if dU(mid, voltage, p) < q else (lo_, mid)
        lo, hi = enclose(g, jnp.array([d]), jnp.array([abs(q) * 1.0001]))
        assert float(lo[0]) <= lo_ and hi_ <= float(hi[0])
        lo_s, hi_s = enclose(g, jnp.array([d]), jnp.array([abs(q) * 0.5]))  # a smaller torque: a smaller box
        assert float(lo_s[0]) >= float(lo[0]) and float(hi_s[0]) <= float(hi[0])


def test_cone_distance_against_brute_force_sampling():
    rng = np.random.default_rng(5)
    axis = np.array([0.0, 0.0, 1.0])
    for half in (0.2, 0.9, 1.4, 2.0):
        reach = 0.03
        # points of the cone (apex at 0, half-angle, reach), sampled densely
        r = reach * rng.uniform(0, 1, 200000) ** (1 / 3)
        a = np.arccos(rng.uniform(np.cos(min(half, np.pi)), 1, 200000))
        b = rng.uniform(0, 2 * np.pi, 200000)
        pts = np.stack([r * np.sin(a) * np.cos(b), r * np.sin(a) * np.sin(b), r * np.cos(a)], 1)
        q = rng.uniform(-0.06, 0.06, (30, 3))
        d = np.asarray(cone_distance(jnp.asarray(q), jnp.asarray(axis), jnp.asarray(half), jnp.asarray(reach)))
        brute = np.min(np.linalg.norm(q[:, None, :] - pts[None, :, :], axis=2), axis=1)
        assert np.all(d <= brute + 1e-12)  # a lower bound of the distance to the cone ...
        if half < np.pi / 2:
            assert np.all(brute - d < 2e-3)  # ... and, where it is a cone, the distance (to the sampling)


def _completions(n, r):
    if r == 0:
        return np.zeros((1, 0), dtype=int)
    return np.stack(np.meshgrid(*[np.arange(n)] * r, indexing="ij"), -1).reshape(-1, r)


@pytest.mark.parametrize("m, voltage, load, phis", [
    (3, 2500.0, 0.02, (0.0, np.pi / 2)),
    (4, 0.0, 0.03, (0.0, np.pi)),
])
def test_no_completion_of_a_prefix_beats_its_bound(m, voltage, load, phis):
    """Every completion of random prefixes, solved coupled: its tip is never closer to the target than the
    prefix's bound; and the bound is not trivial (it is what lets the branch and bound prune)."""
    n, P = len(IDS), 6
    rng, pick_rng = np.random.default_rng(11), np.random.default_rng(12)
    g = angle_grid(TABLE, voltage)
    targets = np.array([[15e-3, 0.0, 35e-3], [-10e-3, 20e-3, 30e-3], [30e-3, 0.0, 5e-3]])
    # the completions of every prefix length in one batched solve (one compiled shape, not one per k)
    levels = []
    for k in range(1, m + 1):  # k = m: whole chains, where the bound is all in the angle box
        pre = rng.integers(0, n, (P, k))
        pre_phi = rng.choice(phis, (P, k))
        rest = _completions(n, m - k)
        rest_phi = rng.choice(phis, rest.shape) if rest.size else np.zeros(rest.shape)
        idx = np.concatenate([np.repeat(pre, len(rest), 0), np.tile(rest, (P, 1))], 1)
        ph = np.concatenate([np.repeat(pre_phi, len(rest), 0), np.tile(rest_phi, (P, 1))], 1)
        levels.append((k, pre, pre_phi, len(rest), idx, ph))
    # in one batch of all the rows: at m = 4 they are 3510, no multiple of the default 1024, and lax.map then
    # compiles the solver twice, for the full batches and for the remainder (~5 s more, issue 17); a row's
    # numbers do not depend on the batch it is solved in (test_design checks that, bit for bit)
    index_all = np.concatenate([lv[4] for lv in levels])
    r = solve_design_chains(TABLE, index_all, np.concatenate([lv[5] for lv in levels]), voltage, load,
                            batch_size=len(index_all))
    ok_all, tip_all = np.asarray(r.ok), np.asarray(r.tip)
    assert ok_all.mean() > 0.75  # (at 0 V a 30 mN tip weight folds some chains past what the solver certifies)
    slack, ratio, start = [], [], 0
    for k, pre, pre_phi, n_rest, idx, _ in levels:
        ok = ok_all[start:start + len(idx)].reshape(P, n_rest)
        tips = tip_all[start:start + len(idx)].reshape(P, n_rest, 3)
        start += len(idx)
        assert ok.any(axis=1).mean() >= 0.5  # the bound is checked on most prefixes of every length
        # the sharpest case: a target that one completion reaches exactly (error 0) must have bound 0
        some = np.flatnonzero(ok.any(axis=1))
        planted = tips[:, 0].copy()  # row i: a reached tip of prefix i (P rows: one compiled shape)
        planted[some] = tips[some, [pick_rng.choice(np.flatnonzero(ok[i])) for i in some]]
        lb_all = np.asarray(prefix_lower_bounds(TABLE, g, pre, pre_phi, load, np.concatenate([targets, planted]),
                                                m - k))
        lb, lb0 = lb_all[:, :len(targets)], np.diag(lb_all[:, len(targets):])[some]
        d = np.linalg.norm(tips[:, :, None, :] - targets[None, None], axis=3)
        err = np.min(np.where(ok[..., None], d, np.inf), axis=1)  # (P, T): the best completion of each prefix
        slack.extend((err - lb)[ok.any(axis=1)].ravel())
        if k < m:
            ratio.extend((lb / err).ravel())
        slack.extend(-lb0)
    assert min(slack) >= -1e-12
    assert np.median(ratio) > 0.3  # informative: a good part of the error is proven for most prefixes


def test_the_blocks_still_to_come_are_bounded_by_their_own_reach():
    g = angle_grid(TABLE, 2000.0)
    base = float(np.max(np.asarray(TABLE.L + 2 * TABLE.L_rigid)))
    one, three = rest_bounds(TABLE, g, 1, 0.0), rest_bounds(TABLE, g, 3, 0.03)
    grid_longest = float(np.max(np.abs(np.asarray(ch.centreline_length(g.lo, TABLE)))))
    assert float(one.length) < grid_longest  # tighter than any reachable angle ...
    assert float(one.length) <= float(three.length)  # ... and more load beyond bends it more
    assert float(one.length) > 0.9 * base
    assert 0 < float(one.bend) <= float(three.bend) < np.pi / 2


def test_the_reviews_counterexamples_are_bounds_now():
    """An adversarial review found two inputs the bound mishandled (neither reaches it from design_chain):
    a negative tip load (it must count by its size) and a gravity vector that is not a unit vector (refused)."""
    table = design_table(list(range(1, 85)))
    g = angle_grid(table, 0.0)
    idx, ph = np.array([[7, 61]]), np.array([[1.7837862039487336, 5.6402328520395]])  # designs 8, 62
    r = solve_design_chains(table, idx, ph, 0.0, -0.05)
    assert bool(r.ok[0])
    lb = np.asarray(prefix_lower_bounds(table, g, idx, ph, -0.05, np.asarray(r.tip), 0))
    assert lb[0, 0] <= 1e-12  # the target is the chain's own tip: error 0 (it was 1.53 mm)
    with pytest.raises(ValueError, match="unit vector"):
        prefix_lower_bounds(table, g, idx, ph, 0.05, np.asarray(r.tip), 0, gravity_dir=(0.0, 0.0, -3.0))
