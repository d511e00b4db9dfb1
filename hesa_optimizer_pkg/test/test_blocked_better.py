"""A climb end blocked by the constraint below a better design is traced (nineteenth round).

Once a climb has ended at a peak, ``recommended-v17`` traces the boundary only from a climb
end among the three best so far (``climb_trace_rank``).  On ``syn-multimodal-t3`` s47 the
optimum sits on the constraint boundary of a bump whose climbs end on the staircase far
below the incumbent (0.28 against 0.61), so they are never traced, although the end's
infeasible neighbour across the boundary is better than anything found (0.66).  With
``climb_trace_blocked_better`` such an end is traced too, with pairs of dimensions (the
bump's best boundary design is one bore step up and one displacement and gear step down
from the end, a corner that single steps pass by); docs/optimizer-rounds.md, nineteenth round.
"""

from hesa_optimizer_pkg.core import landscapes as LS
from hesa_optimizer_pkg.core import pso as P
import numpy as np
from optimizer_synthetic import hits_at_budget
from test_basin_climbs import _engine_on, _run_record
from test_climb_trace import _multimodal_s47

PLAIN = 'recommended-v17'
CHOSEN = 'recommended-v18'           # recommended-v17 + climb_trace_blocked_better


def _traces(engine):
    """Record each climb-end trace: why it ran, the end's objective, the best so far's."""
    calls = []
    worth = engine._worth_trace

    def recorded():
        why = worth()
        if why is not None:
            calls.append({'why': why, 'end': float(engine.focus.obj),
                          'best': float(engine.best.obj),
                          'ends_above': sum(o > engine.focus.obj
                                            for o in engine.climb_end_objectives),
                          'blocked_better': engine.local.blocked_above(
                              engine.focus.idx, engine.best.obj)})
        return why
    engine._worth_trace = recorded
    return calls


def test_a_blocked_end_below_the_incumbent_is_traced_to_the_optimum():
    """Run seed 5: a 'blocked-better' trace ends the run at the optimum; v17 misses."""
    table = _multimodal_s47()
    k_opt, _ = table.optimum(0)
    engine = _engine_on(table, CHOSEN, seed=5)
    calls = _traces(engine)
    engine.solve()
    assert engine.counting.best_key == k_opt
    blocked = [c for c in calls if c['why'] == 'blocked-better']
    assert blocked
    for c in blocked:
        # not among the three best ends, feasible, with a better infeasible neighbour
        assert c['ends_above'] >= 3 and c['end'] < c['best'] and c['blocked_better'], c
    plain = _engine_on(table, PLAIN, seed=5)
    plain_calls = _traces(plain)
    plain.solve()
    assert plain.counting.best_key != k_opt
    assert {c['why'] for c in plain_calls} <= {'rank'}


def test_the_blocked_better_trace_steps_pairs_of_dimensions():
    table = _multimodal_s47()
    engine = _engine_on(table, CHOSEN, seed=5)
    pairs_seen = []
    trace = engine.local.trace

    def recorded(patience=None, in_plane=False, pairs=False):
        if in_plane:
            pairs_seen.append((engine._worth_trace() == 'blocked-better', pairs))
        return trace(patience, in_plane, pairs)
    engine.local.trace = recorded
    engine.solve()
    assert (True, True) in pairs_seen
    assert all(blocked == pairs for blocked, pairs in pairs_seen), pairs_seen


def test_no_peak_no_climb_trace_so_runs_without_one_are_unchanged():
    """An interior-monotone instance has no peak: every evaluation as in v17."""
    table = LS.synthetic_table('interior-monotone', [3])
    runs = {}
    for variant in (CHOSEN, PLAIN):
        engine = _engine_on(table, variant, seed=4)
        runs[variant] = _run_record(engine)
        assert engine.peak is None
    assert runs[CHOSEN] == runs[PLAIN]


def test_blocked_better_traces_reach_the_boundary_optimum_more_often():
    """Run seeds 0-29 on s47: measured 20 of 30 against 15, no seed lost (nineteenth round)."""
    table = _multimodal_s47()
    new = hits_at_budget(table, CHOSEN, seeds=range(30))
    plain = hits_at_budget(table, PLAIN, seeds=range(30))
    assert new >= plain + 3, (new, plain)


def test_the_option_is_off_by_default_and_in_earlier_variants():
    assert not P.SwarmConfig().climb_trace_blocked_better
    assert [v for v in P.VARIANTS if P.VARIANTS[v].climb_trace_blocked_better] == [
        'recommended-v18', 'recommended-v19', 'recommended-v20', 'recommended-v21',
        'recommended-v22', 'recommended-v23', 'recommended-v24', 'recommended-v25',
        'recommended-v26', 'recommended']


def test_blocked_above_reads_only_the_evaluations_held():
    """An infeasible neighbour counts only once evaluated, and only above the level."""
    table = _multimodal_s47()
    engine = _engine_on(table, CHOSEN, seed=5)
    # (3, 4, 75, 4): feasible, 0.282; its neighbour (4, 4, 75, 4) is infeasible, 0.659
    end = np.array([3, 4, 75, 4])
    assert not engine.local.blocked_above(end, 0.5)
    assert engine.n_unique() == 0          # the check evaluates nothing
    engine.evaluate(np.array([[4, 4, 75, 4]]))
    assert engine.n_unique() == 1
    assert engine.local.blocked_above(end, 0.5)
    assert not engine.local.blocked_above(end, 0.7)
