"""The optimum's ascent basin (``LandscapeTable.ascent_ends``) and the engine's climb log.

Twenty-first round (docs/optimizer-rounds.md): a miss census asks whether a run climbed from the
optimum's ascent basin, so both must be right: the basin against a climb done design by
design, the log against the climbs a run made.
"""

from hesa_optimizer_pkg.core import landscapes as LS
import numpy as np
from test_basin_climbs import _engine_on
from test_slice_walk import _space


def _random_table(space, seed):
    """Ties, infeasible and invalid designs among random objectives (one column)."""
    data = np.random.default_rng(seed)
    n = space.size
    objective = np.round(data.random(n), 2)[:, None]
    violation = np.where(data.random(n) < 0.2, data.random(n) + 0.1, 0.0)[:, None]
    valid = (data.random(n) > 0.05)[:, None]
    violation = np.where(valid, violation, np.inf)
    return LS.LandscapeTable('random', space, ['c'], objective, violation, valid)


def _climb_by_hand(table, k):
    """Steepest ascent from design k, one step at a time (first best axis neighbour)."""
    shape = table.space.shape
    obj, viol, valid = table.objective[:, 0], table.violation[:, 0], table.valid[:, 0]
    ok = (viol <= 0) & valid
    while True:
        here = np.unravel_index(k, shape)
        best, level = k, obj[k]
        for j in range(len(shape)):
            for step in (1, -1):
                q = list(here)
                q[j] += step
                if 0 <= q[j] < shape[j]:
                    f = int(np.ravel_multi_index(q, shape))
                    if ok[f] and obj[f] > level:
                        best, level = f, obj[f]
        if best == k:
            return k
        k = best


def test_ascent_ends_equal_a_climb_made_design_by_design():
    space = _space()                                # 3 x 4 x 40 x 12 = 5,760 designs
    for seed in range(3):
        table = _random_table(space, seed)
        ends = table.ascent_ends(0)
        ok = (table.violation[:, 0] <= 0) & table.valid[:, 0]
        assert np.all(ends[~ok] == -1)
        for k in np.flatnonzero(ok):
            assert ends[k] == _climb_by_hand(table, int(k)), (seed, k)
        # every end is a feasible design none of whose feasible axis neighbours is better
        for e in np.unique(ends[ok]):
            assert ends[e] == e


def test_the_optimum_ends_its_own_ascent_and_a_single_bump_is_one_basin():
    space = _space()
    grid = space.grid_indices() / (np.array(space.shape) - 1.0)
    objective = np.exp(-((grid - 0.4) ** 2).sum(1))[:, None]
    table = LS.LandscapeTable('bump', space, ['c'], objective, np.zeros_like(objective),
                              np.ones_like(objective, dtype=bool))
    k_opt, _ = table.optimum(0)
    assert np.all(table.ascent_ends(0) == k_opt)


def test_the_climb_log_holds_every_basin_climb_in_order():
    table = LS.synthetic_table('multimodal', [533])       # syn-multimodal-t4 s533 (tuning)
    engine = _engine_on(table, 'recommended', seed=1)
    engine.solve()
    log = engine.climb_log
    assert len(log) >= 10
    # seeds never repeated, seeds and ends in `climbed`; only the last climb can be cut
    # short by the budget, and every finished feasible end was recorded
    seeds = [s for s, _, _ in log]
    assert len(set(seeds)) == len(seeds)
    assert {s for s, _, _ in log} | {e for _, e, _ in log} <= engine.climbed
    assert all(finished for _, _, finished in log[:-1])
    assert sum(finished for _, _, finished in log) >= len(engine.climb_end_objectives)
    # a finished climb ends where a whole pass of line climbs stayed put: every axis
    # neighbour of the end evaluated
    for _, end, finished in log:
        if not finished:
            continue
        idx = table.space.unflat([end])[0]
        near, inside = engine.local._axis_neighbours(idx)
        _, _, evaluated = engine.counting.lookup(near[inside])
        assert evaluated.all()
