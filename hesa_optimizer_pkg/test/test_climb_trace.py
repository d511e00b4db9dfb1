"""The boundary trace after a basin climb (seventeenth round, docs/optimizer-rounds.md).

Line climbs stop where every single-axis step is worse or infeasible; on a bump cut by the
constraint that is a corner of the feasible staircase, often far below the bump's best
boundary design.  Once a climb has ended at a peak (a multimodal landscape),
``recommended-v15`` (and ``recommended``) traces the boundary from a climb end that ranks
among the three best climb ends so far (``climb_trace_patience=1``,
``climb_trace_rank=3``) and climbs again; the trace's designs are not basin seeds.
``recommended-v14`` is the same without it.
"""

from hesa_optimizer_pkg.core import landscapes as LS
from hesa_optimizer_pkg.core import pso as P
from hesa_optimizer_pkg.core.errors import RequestError
from optimizer_synthetic import hits_at_budget
import pytest
from test_basin_climbs import _engine_on, _run_record

TRACED = 'recommended-v15'           # recommended-v14 + the climb trace


def _traced(engine):
    """Record each climb-end trace: (focus objective before, after, new flat keys)."""
    calls = []
    trace = engine.local.trace

    def recorded(patience=None, in_plane=False, pairs=False):
        if patience is None:                  # the polish's own trace
            return trace()
        before = set(engine.counting.evaluated_designs()[0].tolist())
        start = float(engine.focus.obj)
        ends = list(engine.climb_end_objectives)
        ok = trace(patience, in_plane, pairs)
        new = set(engine.counting.evaluated_designs()[0].tolist()) - before
        calls.append({'start': start, 'end': float(engine.focus.obj), 'new': new,
                      'earlier_ends': ends, 'peak': engine.peak, 'patience': patience})
        return ok
    engine.local.trace = recorded
    return calls


def _multimodal_s47():
    """Return ``syn-multimodal-t3`` s47 (tuning half).

    Its optimum sits on the constraint boundary of a bump whose climbs end on the
    staircase 0.09-0.34 below it.
    """
    return LS.synthetic_table('multimodal', [47])


def test_a_climb_end_on_the_boundary_is_traced_up_to_the_bump_optimum():
    """Run seed 6: a trace takes a climb end 1.4e-2 below the optimum to it; v14 misses."""
    table = _multimodal_s47()
    k_opt, opt = table.optimum(0)
    engine = _engine_on(table, TRACED, seed=6)
    calls = _traced(engine)
    engine.solve()
    assert engine.counting.best_key == k_opt
    assert calls and all(c['peak'] is not None and c['patience'] == 1 for c in calls)
    assert any(c['end'] == opt and c['start'] < opt - 1e-2 for c in calls), calls
    plain = _engine_on(table, 'recommended-v14', seed=6)
    plain.solve()
    assert plain.counting.best_key != k_opt
    # the trace's designs line a climbed basin's boundary: never climbed from as seeds
    assert set().union(*(c['new'] for c in calls)) <= engine.climbed


def test_only_climb_ends_among_the_best_few_are_traced():
    table = _multimodal_s47()
    for rank in (1, 3):
        engine = _engine_on(table, TRACED, seed=6, climb_trace_rank=rank)
        calls = _traced(engine)
        engine.solve()
        assert calls
        for c in calls:
            assert sum(o > c['start'] for o in c['earlier_ends']) < rank, c


def test_no_trace_before_a_peak_so_runs_without_one_are_unchanged():
    """An interior-monotone instance has no peak: every evaluation as in v14."""
    table = LS.synthetic_table('interior-monotone', [3])
    runs = {}
    for variant in (TRACED, 'recommended-v14'):
        engine = _engine_on(table, variant, seed=4)
        calls = _traced(engine)
        runs[variant] = _run_record(engine)
        assert engine.peak is None and calls == []
    assert runs[TRACED] == runs['recommended-v14']


def test_climb_traces_reach_the_boundary_optimum_more_often():
    """Run seeds 0-29 on s47: measured 15 of 30 against 7 (seventeenth round)."""
    table = _multimodal_s47()
    traced = hits_at_budget(table, TRACED, seeds=range(30))
    plain = hits_at_budget(table, 'recommended-v14', seeds=range(30))
    assert traced >= plain + 5, (traced, plain)


@pytest.mark.parametrize('field', ['climb_trace_patience', 'climb_trace_rank'])
def test_negative_climb_trace_settings_are_refused(field):
    with pytest.raises(RequestError, match=field):
        P.SwarmConfig(**{field: -1})
