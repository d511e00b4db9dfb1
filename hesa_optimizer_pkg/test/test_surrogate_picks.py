"""Surrogate picks and the Gauss-Southwell climb (twenty-fourth round).

The multimodal misses left by ``recommended-v19`` are runs in which the optimum's bump,
often about 1 % of the grid, was touched only on its lower slope next to a better design of
another bump, so nearest-better clustering never made it a basin seed.  A thin-plate-spline
surrogate of every evaluation predicts such a bump's top; ``surrogate_picks`` evaluates the
best predictions that beat every evaluated design near them and climbs those that turn out
to be seeds, with the Gauss-Southwell climb (docs/optimizer-rounds.md, twenty-fourth round).
"""

from hesa_optimizer_pkg.core import landscapes as LS
from hesa_optimizer_pkg.core import operators as ops
from hesa_optimizer_pkg.core import oracle as orc
from hesa_optimizer_pkg.core import pso as P
from hesa_optimizer_pkg.core import surrogate as S
from hesa_optimizer_pkg.core.errors import RequestError
from hesa_optimizer_pkg.core.surrogate import MIN_FIT_POINTS, surrogate_picks
import numpy as np
from optimizer_synthetic import hits_at_budget
import pytest
from test_basin_climbs import _engine, _engine_on, _grid, _run_record, _two_bumps
from test_slice_walk import _space

PLAIN = 'recommended-v19'
#: the tops of _two_bumps: broad (0.70) and narrow (0.72)
BROAD, NARROW = (0, 1, 8, 3), (2, 3, 34, 8)


def _distance(space, a, b):
    scale = ops.unit_index_scale(space.shape)
    return float(np.sqrt((((np.asarray(a) - np.asarray(b)) / scale) ** 2).sum()))


def _sample(space, table, rows):
    grid = _grid()[rows]
    flat = space.flat(grid)
    return grid, table.objective[flat], table.violation[flat]


def test_a_narrow_bump_seen_only_on_its_slope_is_picked():
    """Evaluations around the broad top, a ring on the narrow bump's slope, some far away."""
    space = _space()
    table = _two_bumps(space)
    grid = _grid()
    to_broad = np.array([_distance(space, g, BROAD) for g in grid])
    to_narrow = np.array([_distance(space, g, NARROW) for g in grid])
    rng = np.random.default_rng(0)
    rows = np.unique(np.concatenate([
        rng.choice(np.flatnonzero(to_broad < 0.3), 80, replace=False),
        rng.choice(np.flatnonzero((to_narrow > 0.2) & (to_narrow < 0.3)), 12, replace=False),
        rng.choice(np.flatnonzero(to_narrow > 0.5), 60, replace=False)]))
    idx, obj, viol = _sample(space, table, rows)
    assert obj.max() <= 0.70 + 1e-12           # the narrow top (0.72) is not evaluated
    cand = np.setdiff1d(np.arange(len(grid)), rows)
    picked, pred = surrogate_picks(space, idx, obj, viol, grid[cand], 0.25, 4)
    assert len(picked) == 4
    assert (np.diff(pred) <= 0).all()          # best prediction first
    # one pick lies on the narrow bump's top, nearer it than any evaluation (>= 0.2)
    assert min(to_narrow[cand[picked]]) < 0.1
    scale = ops.unit_index_scale(space.shape)
    for i, (row, p) in enumerate(zip(picked, pred)):
        u = grid[cand[row]] / scale
        d = np.sqrt(((idx / scale - u) ** 2).sum(1))
        assert (obj[d <= 0.25] < p).all()      # predicted above every evaluation near it
        for other in picked[:i]:               # and apart from the picks before it
            assert _distance(space, grid[cand[row]], grid[cand[other]]) > 0.25


def test_no_picks_without_a_model_or_where_the_nearest_design_is_infeasible():
    space = _space()
    table = _two_bumps(space)
    grid = _grid()
    rows = np.arange(0, len(grid), max(1, len(grid) // 200))
    idx, obj, viol = _sample(space, table, rows)
    cand = grid[np.setdiff1d(np.arange(len(grid)), rows)]
    few = MIN_FIT_POINTS - 1
    assert len(surrogate_picks(space, idx[:few], obj[:few], viol[:few], cand, 0.25, 4)[0]) == 0
    assert len(surrogate_picks(space, idx, obj, viol, cand, 0.25, 0)[0]) == 0
    assert len(surrogate_picks(space, idx, obj, np.ones_like(viol), cand, 0.25, 4)[0]) == 0
    assert len(surrogate_picks(space, idx, obj, viol, cand, 0.25, 4)[0]) > 0


def test_the_fit_is_bounded_for_any_budget(monkeypatch):
    """Most of the grid evaluated: the model is fitted to the fit_max best designs only."""
    fitted = []
    real = S.RBFInterpolator
    monkeypatch.setattr(S, 'RBFInterpolator',
                        lambda y, d, **kw: fitted.append((len(y), min(d))) or real(y, d, **kw))
    space = _space()
    table = _two_bumps(space)
    grid = _grid()
    rows = np.random.default_rng(0).choice(len(grid), 5_000, replace=False)
    idx, obj, viol = _sample(space, table, rows)
    cand = grid[np.setdiff1d(np.arange(len(grid)), rows)]
    picked, pred = surrogate_picks(space, idx, obj, viol, cand, 0.25, 4, fit_max=256)
    assert len(picked) and np.isfinite(pred).all()
    assert fitted == [(256, np.sort(obj)[-256])]     # the 256 best, the real model


def test_the_steepest_axis_climb_ends_where_no_axis_neighbour_is_better():
    space = _space()
    for start in ((2, 0, 0, 0), (0, 3, 39, 11), (1, 2, 20, 5)):
        engine = _engine(orc.CountingOracle(_two_bumps(space)))
        start = np.array(start)
        o, v, _, _ = engine.evaluate(start[None, :])
        engine.focus = ops.Best(space.dim)
        engine.focus.offer(o[0], v[0], engine.coords.position_of(start), start)
        assert engine.local.climb_steepest_axis()
        end = engine.focus.idx
        assert engine.focus.obj >= o[0]
        near, inside = engine.local._axis_neighbours(end)
        obj, _, evaluated = engine.counting.lookup(near[inside])
        assert evaluated.all() and (obj <= engine.focus.obj).all()


def test_every_pick_is_evaluated_within_the_budget_and_seeds_are_climbed():
    table = LS.synthetic_table('multimodal', [533])
    engine = _engine_on(table, 'recommended', seed=2)
    engine.solve()
    assert engine.n_unique() <= 826
    assert engine.surrogate_log
    keys = np.array([k for k, *_ in engine.surrogate_log])
    assert engine.counting.lookup(table.space.unflat(keys))[2].all()
    seeds = {s for s, _, _ in engine.climb_log}
    for key, predicted, value, climbed, end in engine.surrogate_log:
        assert np.isfinite(predicted)
        assert climbed == (key in seeds) == (end is not None)
    assert any(c for *_, c, _ in engine.surrogate_log)


def test_the_needle_of_s533_is_found_more_often():
    """syn-multimodal-t4 s533 (tuning), run seeds 0-29: measured 13 of 30 against 7."""
    table = LS.synthetic_table('multimodal', [533])
    new = hits_at_budget(table, 'recommended', seeds=range(30))
    plain = hits_at_budget(table, PLAIN, seeds=range(30))
    assert new >= plain + 4, (new, plain)


def test_the_option_off_gives_v19_run_for_run():
    """Without surrogate picks, recommended makes every evaluation v19 makes (one run)."""
    table = LS.synthetic_table('multimodal', [533])
    # (the ratio ridge's check spends two evaluations on any landscape: off here too)
    off = _run_record(_engine_on(table, 'recommended', seed=4, surrogate_picks=0,
                                 ratio_ridge=False))
    assert off == _run_record(_engine_on(table, PLAIN, seed=4))


def test_the_option_is_validated_and_only_in_recommended():
    assert not P.SwarmConfig().surrogate_picks
    assert [v for v in P.VARIANTS if P.VARIANTS[v].surrogate_picks] == [
        'recommended-v20', 'recommended-v21', 'recommended-v22', 'recommended-v23',
        'recommended-v24', 'recommended-v25', 'recommended-v26', 'recommended']
    with pytest.raises(RequestError, match='surrogate_picks'):
        P.SwarmConfig(surrogate_picks=-1)
    with pytest.raises(RequestError, match='surrogate_fit_max'):
        P.SwarmConfig(surrogate_fit_max=MIN_FIT_POINTS - 1)
    with pytest.raises(RequestError, match='surrogate_candidates'):
        P.SwarmConfig(surrogate_candidates=0)


def test_a_long_run_asks_the_surrogate_on_a_geometric_schedule():
    """surrogate_growth (twenty-fifth round): asks grow geometrically in a long run.

    A 4,000-evaluation run restarts every hundred evaluations or so; asking the model at
    each restart is most of a long run's time.
    """
    table = LS.synthetic_table('multimodal', [12])
    every = _engine_on(table, 'recommended-v20', seed=0, budget=4000)
    every.solve()
    grown = _engine_on(table, 'recommended', seed=0, budget=4000)
    grown.solve()
    assert P.VARIANTS['recommended'].surrogate_growth == 0.25
    asks = np.array(grown.surrogate_asks)
    assert asks[0] >= MIN_FIT_POINTS
    assert (asks[1:] >= 1.25 * asks[:-1]).all()
    # geometric: at most one ask per 25 % of growth from the first
    assert len(asks) <= 1 + np.log(4000 / asks[0]) / np.log(1.25)
    assert len(every.surrogate_asks) >= 2 * len(asks), (every.surrogate_asks, asks)
    # the picks of every ask are logged; nothing is asked between the asks
    assert len(grown.surrogate_log) <= 4 * len(asks)


def test_the_schedule_leaves_runs_whose_asks_are_far_apart_as_they_were():
    """On -t4 s533 at 826 evaluations the asks are hundreds of evaluations apart.

    Not every short run is unchanged: where late restarts come close together (101 of
    the 4,510 tuning runs, interior non-monotone and plateau landscapes) an ask is skipped
    (docs/optimizer-rounds.md, twenty-fifth round).
    """
    table = LS.synthetic_table('multimodal', [533])
    for seed in range(3):
        grown = _engine_on(table, 'recommended', seed=seed, ratio_ridge=False)
        every = _engine_on(table, 'recommended-v20', seed=seed)
        assert _run_record(grown) == _run_record(every)
        assert grown.surrogate_asks == every.surrogate_asks
        assert len(grown.surrogate_asks) >= 2


def test_the_schedule_is_validated_and_only_in_recommended():
    assert not P.SwarmConfig().surrogate_growth
    assert [v for v in P.VARIANTS if P.VARIANTS[v].surrogate_growth] == [
        'recommended-v21', 'recommended-v22', 'recommended-v23', 'recommended-v24',
        'recommended-v25', 'recommended-v26', 'recommended']
    for bad in (-0.1, float('nan'), float('inf')):
        with pytest.raises(RequestError, match='surrogate_growth'):
            P.SwarmConfig(surrogate_growth=bad)
