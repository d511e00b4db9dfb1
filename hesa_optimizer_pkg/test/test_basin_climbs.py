"""Basin climbs of the recommended Hi-PSO (fifth round, docs/optimizer-rounds.md "Fifth round").

Before each restart the engine climbs from the best *basin seeds*: evaluated feasible
designs with no better evaluated design within ``basin_radius``.  On a landscape of
separate bumps the tops a swarm flew over are reached for a few evaluations each.
"""

from hesa_optimizer_pkg.core import landscapes as LS
from hesa_optimizer_pkg.core import operators as ops
from hesa_optimizer_pkg.core import oracle as orc
from hesa_optimizer_pkg.core import pso as P
from hesa_optimizer_pkg.core.errors import RequestError
import numpy as np
from optimizer_synthetic import hits_at_budget
import pytest
from test_slice_walk import _space, SHAPE


def _engine(oracle, variant='recommended', seed=0, **overrides):
    cfg = P.resolve_config(variant, **overrides)
    coords = ops.coordinates_for(oracle.space, cfg.coordinates, cfg.snap_positions)
    return P.Engine(oracle, cfg, np.random.default_rng(seed), coords)


#: the benchmark's 1 % budget: 826 of the study space's 82,620 designs
BUDGET = 826


def _engine_on(table, variant='recommended', seed=0, column=0, budget=BUDGET, **overrides):
    """Return an engine on a fresh counting oracle of one column of a landscape table."""
    return _engine(orc.CountingOracle(table.oracle(column), budget=budget), variant,
                   seed=seed, **overrides)


def _run_record(engine):
    """Solve; return (evaluations at each history step, best objective, keys evaluated).

    Two runs with equal records made the same evaluations in the same steps.
    """
    r = engine.solve()
    return ([h.n_evaluations for h in r.history], r.best_objective,
            engine.counting.evaluated_designs()[0].tolist())


def _runs_either_way(table, variant, option, seed=0):
    """Run records (``_run_record``) of one seed with the bool ``option`` off, then on."""
    return [_run_record(_engine_on(table, variant, seed=seed, **{option: value}))
            for value in (False, True)]


def _grid():
    return np.stack(np.meshgrid(*[np.arange(n) for n in SHAPE], indexing='ij'),
                    -1).reshape(-1, 4)


def _two_bumps(space):
    """No constraint; a broad bump (0.70) and a narrow, higher one (0.72) far from it.

    Both tops are grid designs: (0, 1, 8, 3) and (2, 3, 34, 8).
    """
    scale = np.array(SHAPE) - 1.0
    u = _grid() / scale
    broad = 0.70 * np.exp(-((u - np.array([0, 1, 8, 3]) / scale) ** 2).sum(1) / (2 * 0.4 ** 2))
    narrow = 0.72 * np.exp(-((u - np.array([2, 3, 34, 8]) / scale) ** 2).sum(1)
                           / (2 * 0.2 ** 2))
    objective = np.maximum(broad, narrow)
    return orc.TableOracle(space, objective, np.zeros(objective.size),
                           np.ones(objective.size, bool))


def test_basin_seeds_are_the_designs_with_no_better_one_nearby():
    shape = np.array([11, 11, 11, 11])
    pts = np.array([[0, 0, 0, 0], [1, 0, 0, 0], [2, 0, 0, 0],      # a slope, top at 0
                    [10, 10, 10, 10], [9, 10, 10, 10],            # a second top, far away
                    [5, 5, 5, 5]])                                 # a lone design between
    obj = np.array([0.9, 0.8, 0.7, 0.6, 0.5, 0.1])
    assert list(ops.basin_seeds(pts, obj, shape, 0.25)) == [0, 3, 5]
    # a radius that reaches everything leaves the best design only
    assert list(ops.basin_seeds(pts, obj, shape, 2.0)) == [0]
    # below one candidate step, the Moore neighbours still count as nearby ...
    assert list(ops.basin_seeds(pts, obj, shape, 0.05)) == [0, 3, 5]
    # ... and two steps away is far
    two = np.array([[0, 0, 0, 0], [2, 0, 0, 0]])
    assert list(ops.basin_seeds(two, np.array([0.9, 0.8]), shape, 0.05)) == [0, 1]
    assert list(ops.basin_seeds(two, np.array([0.9, 0.8]), shape, 0.25)) == [0]
    # ties are not "better": two equal designs side by side are both seeds
    assert list(ops.basin_seeds(pts[:2], np.array([0.5, 0.5]), shape, 0.25)) == [0, 1]
    assert ops.basin_seeds(np.zeros((0, 4)), np.zeros(0), shape, 0.25).size == 0
    # only the `limit` best are examined
    assert list(ops.basin_seeds(pts, obj, shape, 0.25, limit=4)) == [0, 3]


def _seeds_brute_force(indices, obj, shape, radius, limit):
    """Return the seeds by their definition, checked against every design (not only the best)."""
    scale = np.maximum(np.array(shape) - 1, 1)
    out = []
    for k in np.argsort(-obj, kind='stable')[:limit]:
        better = obj > obj[k]
        dist = np.sqrt((((indices - indices[k]) / scale) ** 2).sum(1))
        moore = np.abs(indices - indices[k]).max(1) <= 1
        if not np.any(better & ((dist <= radius + 1e-12) | moore)):
            out.append(int(k))
    return out


def test_basin_seeds_equal_the_definition_checked_against_every_design():
    shape = np.array([6, 10, 81, 17])                    # the study space's shape
    data = np.random.default_rng(5)
    for case in range(80):
        n = int(data.integers(1, 1200))
        flat = data.choice(int(np.prod(shape)), size=n, replace=False)
        indices = np.stack(np.unravel_index(flat, shape), axis=1)
        obj = np.round(data.random(n), 2)               # ties, and designs exactly 0.25 apart
        limit = int(data.integers(1, 300))
        got = ops.basin_seeds(indices, obj, shape, 0.25, limit=limit)
        assert list(got) == _seeds_brute_force(indices, obj, shape, 0.25, limit), case
    # dense clusters (dozens of designs within the radius of each other, as around the
    # bumps a long run has climbed) and pools larger than the nearest neighbours looked at
    for case in range(30):
        centres = data.integers(0, shape, size=(int(data.integers(1, 5)), 4))
        spread = np.array([1, 2, 12, 3]) * int(data.integers(1, 3))
        pts = centres[data.integers(0, len(centres), 1500)] + data.integers(
            -spread, spread + 1, size=(1500, 4))
        pts = np.unique(np.clip(pts, 0, shape - 1), axis=0)
        obj = np.round(data.random(len(pts)), int(data.integers(1, 4)))
        limit = int(data.integers(50, 2000))
        got = ops.basin_seeds(pts, obj, shape, 0.25, limit=limit)
        assert list(got) == _seeds_brute_force(pts, obj, shape, 0.25, limit), case


def test_a_climb_reaches_the_top_of_a_smooth_bump_for_a_few_evaluations():
    table = _two_bumps(_space())
    oracle = orc.CountingOracle(table)
    eng = _engine(oracle)
    start = np.array([2, 3, 26, 5])                    # on the narrow bump's slope
    obj, viol, _, _ = oracle.evaluate(start[None, :])
    eng.best.offer(obj[0], viol[0], eng.coords.position_of(start), start)
    assert eng.local.climb()
    k_opt, opt, _ = table.true_optimum()
    assert eng.best.obj == opt
    assert oracle.n_evaluations <= 80                  # of 1,920 designs
    assert [h.phase for h in eng.history] and {h.phase for h in eng.history} == {'climb'}


def test_restart_climbs_reach_a_bump_the_swarm_flew_over_and_never_climb_a_seed_twice():
    table = _two_bumps(_space())
    k_opt, opt, _ = table.true_optimum()
    oracle = orc.CountingOracle(table)
    eng = _engine(oracle)
    # what a swarm left: the broad bump's top region, and two designs on the narrow
    # bump's slope (worse than everything near the broad top)
    broad = np.array([[0, 1, 8, 3], [0, 1, 9, 3], [0, 1, 8, 4], [1, 1, 8, 3]])
    slope = np.array([[2, 3, 29, 6], [2, 3, 30, 6]])
    for design in np.vstack([broad, slope]):
        obj, viol, _, _ = oracle.evaluate(design[None, :])
        eng.best.offer(obj[0], viol[0], eng.coords.position_of(design), design)
    assert eng.best.obj == 0.70 and oracle.evaluate(slope)[0].max() < eng.best.obj
    assert eng._climb_basins()
    assert eng.best.obj == opt                         # the narrow, higher top
    assert eng.focus is None
    n = oracle.n_evaluations
    assert int(table.space.flat(slope[1:2])[0]) in eng.climbed
    # climbed seeds and the tops they reached are not climbed again
    eng2_seen = set(eng.climbed)
    assert eng._climb_basins()
    assert eng.climbed >= eng2_seen
    assert oracle.n_evaluations - n <= 4 * 4 * 8       # only new seeds, if any


def test_without_climbs_the_restart_does_not_climb():
    table = _two_bumps(_space())
    oracle = orc.CountingOracle(table, budget=300)
    r = P.hi_pso(oracle, variant='recommended', seed=0, basin_climbs=0, peak_probe_climbs=0)
    assert 'climb' not in {h.phase for h in r.history}
    oracle = orc.CountingOracle(table, budget=300)
    r = P.hi_pso(oracle, variant='recommended', seed=0)
    assert 'climb' in {h.phase for h in r.history}


@pytest.mark.parametrize('field, bad', [('basin_climbs', -1), ('basin_radius', 0.0),
                                        ('basin_radius', 2.5), ('basin_pool', 0)])
def test_bad_basin_settings_are_refused(field, bad):
    with pytest.raises(RequestError, match=field):
        P.SwarmConfig(**{field: bad})


def test_on_multimodal_instances_the_climbs_hit_more_often():
    """Seeded runs on fresh multimodal instances: more hits with the climbs than without.

    The instances are tuning ones (``syn-multimodal-t3``); the margin was measured when
    the climbs were chosen (30 of 40 against 16 of 40) and the test asks for 6 more.
    """
    hits = {0: 0, 4: 0}
    for s in (10, 14, 16, 20):
        table = LS.synthetic_table('multimodal', [s])
        k_opt, _ = table.optimum(0)
        for climbs in hits:
            for seed in range(10):
                oracle = orc.CountingOracle(table.oracle(0), budget=826)
                r = P.hi_pso(oracle, variant='recommended-v4', seed=seed,
                             basin_climbs=climbs)
                hits[climbs] += int(table.space.flat(r.best_indices[None, :])[0]) == k_opt
    assert hits[4] >= hits[0] + 6, hits


def test_seeds_from_the_whole_pool_find_the_bumps_a_swarm_touched_low_on_their_slope():
    """Seeds among 2,000 designs (``recommended-v8``) against the 200 best (``recommended-v4``).

    ``syn-multimodal-t3`` s30, s32, s46, s47 (tuning half), where the winning bump's best
    evaluated design ranked below the other bumps' 200 best: measured 26 of 40 against 12
    (13 with the sixth round's other settings and the old pool); the test asks for 8 more.
    """
    runs = {'recommended': ('recommended-v8', {}), 'recommended-v4': ('recommended-v4', {}),
            'pool-200': ('recommended-v8', {'basin_pool': 200})}
    hits = dict.fromkeys(runs, 0)
    for s in (30, 32, 46, 47):
        table = LS.synthetic_table('multimodal', [s])
        for name, (variant, overrides) in runs.items():
            hits[name] += hits_at_budget(table, variant, **overrides)
    assert hits['recommended'] >= hits['recommended-v4'] + 8, hits
    assert hits['recommended'] >= hits['pool-200'] + 8, hits
