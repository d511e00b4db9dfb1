"""The fourth round of the recommended Hi-PSO (docs/optimizer-rounds.md, "Fourth round").

Spread restarts, the edge-only interior survey and the warm-started survey.
"""

from hesa_optimizer_pkg.core import operators as ops
from hesa_optimizer_pkg.core import oracle as orc
from hesa_optimizer_pkg.core import pso as P
from hesa_optimizer_pkg.core.errors import RequestError
import numpy as np
import pytest
from spread_reference import spread_brute_force
from test_slice_walk import _slice_best, _space, _table, SHAPE


def _engine(oracle, variant='recommended', **overrides):
    cfg = P.resolve_config(variant, **overrides)
    coords = ops.coordinates_for(oracle.space, cfg.coordinates, cfg.snap_positions)
    return P.Engine(oracle, cfg, np.random.default_rng(3), coords)


def _min_dist(points, ref, shape):
    scale = np.maximum(np.array(shape) - 1, 1)
    p, r = np.asarray(points) / scale, np.asarray(ref) / scale
    return np.sqrt(((p[:, None, :] - r[None, :, :]) ** 2).sum(-1).min(axis=1))


def test_spread_draws_land_away_from_what_was_evaluated():
    shape = np.array(SHAPE)
    grid = np.stack(np.meshgrid(*[np.arange(n) for n in SHAPE], indexing='ij'), -1)
    taken = grid.reshape(-1, 4)
    taken = taken[taken[:, 2] < 20]                      # the lower half of the gear ratios
    got = ops.spread_indices(np.random.default_rng(0), shape, 10, taken, k=64)
    assert got.shape == (10, 4) and np.all((got >= 0) & (got < shape))
    assert np.all(got[:, 2] >= 20)
    assert len({tuple(g) for g in got}) == 10            # spread among themselves too
    # with nothing evaluated, the first draw is taken as it is
    first = ops.spread_indices(np.random.default_rng(0), shape, 1, np.zeros((0, 4)), k=64)
    assert first.shape == (1, 4)


def test_the_kd_tree_spread_picks_what_a_brute_force_search_picks():
    shape = np.array([6, 10, 81, 17])                    # the study space's shape
    data = np.random.default_rng(11)
    for case in range(60):
        n = int(data.integers(0, 1500))
        taken = np.stack([data.integers(0, s, size=n) for s in shape], axis=1)
        got = ops.spread_indices(np.random.default_rng(case), shape, 10, taken, k=64)
        want = spread_brute_force(np.random.default_rng(case), shape, 10, taken, 64)
        assert np.array_equal(got, want), case


@pytest.mark.parametrize('bad', [0, -3])
def test_spread_draws_must_be_positive(bad):
    with pytest.raises(RequestError, match='spread_draws'):
        P.SwarmConfig(init='spread', spread_draws=bad)


def _first_swarm_and_restart(init):
    table = _table(_space())
    oracle = orc.CountingOracle(table)
    eng = _engine(oracle, init=init)
    assert eng._swarm(P.MAX_ITERATIONS) is not None       # the first swarm, until it stalls
    first = [h.positions for h in eng.history]
    before = oracle.evaluated_indices()
    eng.n_restarts = 1
    n = len(eng.history)
    assert eng._swarm(eng.iteration + 1) is None           # one iteration of the next swarm
    restart = table.space.snap(np.array(eng.history[n].positions))
    return first, before, restart


def test_a_spread_restart_starts_where_nothing_was_evaluated_and_the_first_swarm_is_uniform():
    first_u, before_u, restart_u = _first_swarm_and_restart('uniform')
    first_s, before_s, restart_s = _first_swarm_and_restart('spread')
    assert first_s == first_u                              # same seed, same first swarm
    assert np.array_equal(before_s, before_u)
    seen = {tuple(b) for b in before_s}
    assert not any(tuple(r) in seen for r in restart_s)
    d_spread = _min_dist(restart_s, before_s, SHAPE).mean()
    d_uniform = _min_dist(restart_u, before_u, SHAPE).mean()
    assert d_spread > 1.5 * d_uniform, (d_spread, d_uniform)


def _interior_table(space):
    """No constraint; every slice peaks inside the (gear, k_t) plane at (20, 6)."""
    b, d, g, k = np.meshgrid(*[np.arange(n) for n in SHAPE], indexing='ij')
    objective = 0.6 - 1e-4 * (g - 20.0) ** 2 - 1e-4 * (k - 6.0) ** 2 + 1e-3 * (b == 2) * (d == 3)
    return orc.TableOracle(space, objective.ravel(), np.zeros(objective.size),
                           np.ones(objective.size, bool))


@pytest.mark.parametrize('k_t, surveyed', [(6, False), (0, True), (SHAPE[3] - 1, True)])
def test_an_interior_target_is_surveyed_only_at_an_edge_of_the_plane(k_t, surveyed):
    table = _interior_table(_space())
    oracle = orc.CountingOracle(table)
    # cross lines off: their axis-neighbour checks would move the target before the rule
    eng = _engine(oracle, cross_lines=False)
    start = np.array([0, 0, 20, k_t])
    obj, viol, _, _ = oracle.evaluate(start[None, :])
    eng.best.offer(obj[0], viol[0], eng.coords.position_of(start), start)
    assert eng.local.walk()
    n_slices = SHAPE[0] * SHAPE[1]
    if surveyed:                              # a line climb in every other slice
        assert eng.local.surveyed
        assert oracle.n_evaluations > n_slices
        assert tuple(eng.best.idx[:2]) == (2, 3)            # the best slice was found
    else:
        # the start and its axis neighbours: recommended (survey_blocked_steps) looks for an
        # infeasible one, which the descent after the walk evaluates anyway; none here
        assert oracle.n_evaluations <= 1 + 2 * len(SHAPE)
        assert not eng.local.surveyed        # a walk alone does not give the survey up
        oracle0 = orc.CountingOracle(table)  # without that check: the two gear neighbours
        eng0 = _engine(oracle0, cross_lines=False, survey_blocked_steps=0)
        eng0.best.offer(obj[0], viol[0], eng0.coords.position_of(start), start)
        assert eng0.local.walk()
        assert oracle0.n_evaluations <= 3 and not eng0.local.surveyed
    # without the edge rule the inside target is surveyed too (the third round's rule)
    oracle2 = orc.CountingOracle(table)
    eng2 = _engine(oracle2, slice_interior_edge=False, cross_lines=False)
    eng2.best.offer(obj[0], viol[0], eng2.coords.position_of(start), start)
    assert eng2.local.walk()
    assert oracle2.n_evaluations > n_slices


def test_a_polish_that_ends_inside_the_plane_gives_the_survey_up_a_passing_target_does_not():
    table = _interior_table(_space())
    # the plane's own optimum (20, 6) of slice (0, 0): the polish ends there, inside
    oracle = orc.CountingOracle(table)
    eng = _engine(oracle)
    start = np.array([0, 0, 20, 6])
    obj, viol, _, _ = oracle.evaluate(start[None, :])
    eng.best.offer(obj[0], viol[0], eng.coords.position_of(start), start)
    assert eng.local.polish()
    assert eng.local.surveyed
    assert tuple(eng.best.idx) == (0, 0, 20, 6)            # no survey: slice (2, 3) unseen
    # a start inside the plane whose descent leaves it for the k_t edge: surveyed there
    edge = _edge_table(_space())
    oracle = orc.CountingOracle(edge)
    eng = _engine(oracle)
    start = np.array([0, 0, 20, SHAPE[3] - 3])   # the trace's probes move it one step
    obj, viol, _, _ = oracle.evaluate(start[None, :])
    eng.best.offer(obj[0], viol[0], eng.coords.position_of(start), start)
    assert eng.local.polish()
    assert eng.local.surveyed
    assert tuple(eng.best.idx) == (2, 3, 20, SHAPE[3] - 1)  # the survey found slice (2, 3)


def _edge_table(space):
    """No constraint; every slice peaks at gear 20 and the largest k_t (an edge)."""
    b, d, g, k = np.meshgrid(*[np.arange(n) for n in SHAPE], indexing='ij')
    objective = 0.6 - 1e-4 * (g - 20.0) ** 2 + 1e-4 * k + 1e-3 * (b == 2) * (d == 3)
    return orc.TableOracle(space, objective.ravel(), np.zeros(objective.size),
                           np.ones(objective.size, bool))


def test_a_warm_started_survey_finds_the_same_boundaries_for_fewer_evaluations():
    table = _table(_space())
    got = {}
    for warm in (False, True):
        oracle = orc.CountingOracle(table)
        eng = _engine(oracle, survey_warm_start=warm)
        start = _slice_best(table, (0, 0))
        obj, viol, _, _ = oracle.evaluate(start[None, :])
        eng.best.offer(obj[0], viol[0], eng.coords.position_of(start), start)
        found = eng.local._survey_slices((2, 3, 1), [0, 1])
        got[warm] = ([tuple(int(v) for v in p) for p in found], oracle.n_evaluations)
    assert got[True][0] == got[False][0]
    assert len(got[True][0]) == SHAPE[0] * SHAPE[1]
    assert got[True][1] < got[False][1], got
