"""Two options of Hi-PSO for multimodal landscapes (tenth round; not in ``recommended``).

``initial_sample``: scrambled-Sobol designs evaluated before the first swarm, so that every
bump of a multimodal landscape has basin seeds, not only the bumps the swarm flies over.
``climbs_before_polish``: the basin climbs of a restart run before its polish, whose slice
walk and survey on one bump's constraint boundary could spend the budget first.
"""

from hesa_optimizer_pkg.core import landscapes as LS
from hesa_optimizer_pkg.core import operators as ops
from hesa_optimizer_pkg.core import oracle as orc
from hesa_optimizer_pkg.core import pso as P
from hesa_optimizer_pkg.core.errors import RequestError
import numpy as np
from optimizer_synthetic import hits_at_budget
import pytest

SHAPE = np.array([6, 10, 81, 17])


def test_sobol_indices_are_in_range_reproducible_and_balanced():
    idx = ops.init_indices(np.random.default_rng(5), SHAPE, 128, 'sobol')
    assert idx.shape == (128, 4) and idx.dtype.kind == 'i'
    assert np.all(idx >= 0) and np.all(idx < SHAPE)
    again = ops.init_indices(np.random.default_rng(5), SHAPE, 128, 'sobol')
    assert np.array_equal(idx, again)
    other = ops.init_indices(np.random.default_rng(6), SHAPE, 128, 'sobol')
    assert not np.array_equal(idx, other)
    # one point in each 1/128 of every coordinate's range, so each of the 6 and 10
    # candidates of the first two dimensions is drawn 20-23 / 11-14 times (a candidate's
    # share of the range holds 21.3 / 12.8 of those intervals)
    for i, n in enumerate(SHAPE[:2]):
        counts = np.bincount(idx[:, i], minlength=n)
        assert counts.min() >= 128 // n - 1 and counts.max() <= -(-128 // n) + 1, counts
    # uniform draws leave far larger holes in the box than the Sobol sample does
    rng = np.random.default_rng(0)
    probe = np.stack([rng.integers(0, n, 4000) for n in SHAPE], 1) / (SHAPE - 1)

    def largest_gap(sample):
        d = np.sqrt((((probe[:, None, :] - sample[None, :, :] / (SHAPE - 1)) ** 2)).sum(-1))
        return d.min(1).max()

    uniform = np.stack([np.random.default_rng(5).integers(0, n, 128) for n in SHAPE], 1)
    assert largest_gap(idx) < largest_gap(uniform)


def _table(seed=522):
    return LS.synthetic_table('multimodal', [seed])


def test_the_sample_comes_first_and_counts_against_the_budget():
    table = _table()
    oracle = orc.CountingOracle(table.oracle(0), budget=826)
    r = P.hi_pso(oracle, variant='recommended-v8', seed=0, initial_sample=128)
    first = r.history[0]
    assert first.phase == 'sample' and len(first.positions) == 128
    assert first.n_evaluations == len(np.unique(np.array(first.positions), axis=0))
    assert oracle.n_evaluations == 826
    # a budget below the sample: the run stops inside it, with the best of what it saw
    oracle = orc.CountingOracle(table.oracle(0), budget=50)
    r = P.hi_pso(oracle, variant='recommended-v8', seed=0, initial_sample=128)
    assert oracle.n_evaluations == 50 and r.stop_reason == P.StopReason.BUDGET_EXHAUSTED
    flat, obj, viol = oracle.evaluated_designs()
    feasible = viol <= 0
    assert r.best_objective == pytest.approx(obj[feasible].max())
    assert [h.phase for h in r.history] == ['sample']


def test_without_a_sample_the_swarm_comes_first():
    oracle = orc.CountingOracle(_table().oracle(0), budget=300)
    r = P.hi_pso(oracle, variant='recommended-v8', seed=0, initial_sample=0)
    assert r.history[0].phase == 'swarm'


def _first(phases, name):
    return phases.index(name) if name in phases else len(phases)


def test_early_climbs_run_before_the_polish():
    table = _table()
    for early, climbs_first in ((16, True), (0, False)):
        oracle = orc.CountingOracle(table.oracle(0), budget=826)
        r = P.hi_pso(oracle, variant='recommended-v8', seed=0, climbs_before_polish=early)
        phases = [h.phase for h in r.history]
        assert (_first(phases, 'climb') < _first(phases, 'trace')) is climbs_first, phases


@pytest.mark.parametrize('field', ['initial_sample', 'climbs_before_polish'])
def test_bad_sample_settings_are_refused(field):
    with pytest.raises(RequestError, match=field):
        P.SwarmConfig(**{field: -1})


def test_the_sample_finds_the_bumps_the_swarm_missed():
    """``recommended`` with a 64-design sample against ``recommended`` (none).

    ``syn-multimodal-t3`` s32, s57 and ``-t4`` s510, s547 (tuning half), run seeds 0-9:
    measured 36 of 40 against 29 (s510 8 against 4); the test asks for 5 more.
    """
    hits = {64: 0, 0: 0}
    for s in (32, 57, 510, 547):
        table = LS.synthetic_table('multimodal', [s])
        for n in hits:
            hits[n] += hits_at_budget(table, 'recommended-v8', initial_sample=n)
    assert hits[64] >= hits[0] + 5, hits
