"""The best design so far is polished before a worse swarm best (eighteenth round).

Before a restart, ``polish_swarm_best`` polishes the swarm's own best, then the best design
so far.  After the probe climbs the best so far is often a climb's end, better than the
swarm's best; the polish that runs first also takes the run's one slice survey, which then
starts far from the better design (docs/optimizer-rounds.md, eighteenth round: the survey from the
swarm's best spent the rest of a run's budget before it could walk the best's slice).
``polish_best_first`` polishes the best so far first when it is feasible and better, while
that survey is still to come (not once a climb has ended at a peak: no survey then, and the
swarm's best is polished first as before, basin hopping).
"""

from hesa_optimizer_pkg.core import landscapes as LS
from test_basin_climbs import _engine_on

CHOSEN = 'recommended-v17'           # recommended-v16 + polish_best_first


def _polish_calls(engine):
    """Record each polish call: (polishes the best so far, target objective, best's)."""
    calls = []
    polish = engine.local.polish

    def recorded():
        calls.append((engine.focus is None, float(engine.target.obj),
                      float(engine.best.obj)))
        return polish()
    engine.local.polish = recorded
    return calls


def _run(variant, seed=5, family='interior-monotone', instance=23, **overrides):
    # syn-interior-monotone s23 (tuning half): run seed 5's probe climbs end above the
    # swarm's best (0.692 against 0.680)
    table = LS.synthetic_table(family, [instance])
    engine = _engine_on(table, variant, seed=seed, **overrides)
    calls = _polish_calls(engine)
    engine.solve()
    return calls


def test_a_better_best_so_far_is_polished_before_the_swarm_best():
    plain = _run('recommended-v16')
    first = _run(CHOSEN)
    # without the option the first polish is the swarm's best, below the best so far
    assert not plain[0][0] and plain[0][1] < plain[0][2]
    # with it, the best so far (the same design: both runs are alike until then)
    assert first[0][0] and first[0][1] == first[0][2] == plain[0][2]


def test_the_order_is_unchanged_when_the_swarm_best_is_the_best():
    for seed in range(5):             # the swarm's best is the best so far at each polish
        plain = _run('recommended-v16', seed=seed)
        first = _run(CHOSEN, seed=seed)
        assert plain[0] == first[0]
        assert not plain[0][0] and plain[0][1] == plain[0][2]


def test_after_a_peak_the_swarm_best_is_polished_first_as_before():
    # syn-multimodal-t3 s12: the probe climbs end at a peak above the swarm's best; the
    # survey will not run, so the order is recommended-v16's
    plain = _run('recommended-v16', seed=0, family='multimodal', instance=12)
    first = _run(CHOSEN, seed=0, family='multimodal', instance=12)
    assert not first[0][0] and first[0][1] < first[0][2]
    assert first[:2] == plain[:2]
