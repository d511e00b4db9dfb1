"""The interior-peak check of Hi-PSO (eleventh round, docs/optimizer-rounds.md "Eleventh round").

The boundary polish (trace, slice walk and survey) assumes the optimum lies on the
constraint boundary.  A basin climb that ends at an *interior peak* (feasible, every axis
neighbour inside the box, evaluated, feasible and worse) shows that the landscape has
optima away from it.  With the ``peak_*`` settings (part of ``recommended`` since that
round, as in ``recommended-v9``; ``recommended-v8`` is the same without them) the run
then evaluates a space-filling sample once and climbs basin seeds before every later
polish.  Since the sixteenth round ``recommended`` also counts a peak on a face of the
box (``peak_at_box_edge``) and runs no slice survey after a peak (``peak_skips_survey``).
"""

from hesa_optimizer_pkg.core import landscapes as LS
from hesa_optimizer_pkg.core import oracle as orc
from hesa_optimizer_pkg.core import pso as P
from hesa_optimizer_pkg.core.errors import RequestError
import numpy as np
from optimizer_synthetic import hits_at_budget
import pytest
from test_basin_climbs import _engine, _engine_on, _two_bumps
from test_slice_walk import _space, SHAPE

PEAK = {'peak_probe_climbs': 3, 'peak_sample': 128, 'peak_climbs': 16}


def _evaluate(engine, rows):
    engine.evaluate(np.array(rows, dtype=np.int64))


def _neighbours(center, shape=SHAPE):
    out = []
    for i in range(len(shape)):
        for s in (1, -1):
            q = list(center)
            q[i] += s
            out.append(q)
    return out


def _peaked(space, violation_at=()):
    """_two_bumps' landscape plus a design inside the box above everything: (1, 2, 20, 6)."""
    base = _two_bumps(space)
    objective, violation = base.objective.copy(), np.zeros(base.objective.size)
    objective[space.flat(np.array([CENTRE]))] = objective.max() + 0.01
    if violation_at:
        violation[space.flat(np.array(violation_at))] = 1.0
    return orc.CountingOracle(orc.TableOracle(space, objective, violation,
                                              np.ones(objective.size, bool)))


CENTRE = [1, 2, 20, 6]


def test_an_interior_peak_needs_every_neighbour_evaluated_feasible_and_worse():
    space = _space()
    oracle = _peaked(space)
    engine = _engine(oracle)
    centre = np.array(CENTRE)
    # nothing evaluated: not a peak, and the check evaluates nothing
    assert not engine.local.interior_peak(centre)
    assert oracle.n_evaluations == 0
    _evaluate(engine, [CENTRE] + _neighbours(CENTRE)[:-1])
    assert not engine.local.interior_peak(centre), 'one neighbour not evaluated yet'
    _evaluate(engine, _neighbours(CENTRE)[-1:])
    n = oracle.n_evaluations
    assert engine.local.interior_peak(centre)
    assert oracle.n_evaluations == n
    # a slope: a neighbour is better
    slope = [1, 2, 21, 6]
    _evaluate(engine, [slope] + _neighbours(slope))
    assert not engine.local.interior_peak(np.array(slope))
    # the narrow bump's top (2, 3, 34, 8) is better than its neighbours, but its bore and
    # displacement are the box's last candidates: a peak on the box edge is not interior
    # (unless peak_at_box_edge, below)
    top = [2, 3, 34, 8]
    _evaluate(engine, [top] + [q for q in _neighbours(top) if _inside(q)])
    edge_off = _engine(oracle, peak_at_box_edge=False)
    assert not edge_off.local.interior_peak(np.array(top))
    # an infeasible neighbour makes the centre a boundary point (unless
    # peak_beside_boundary, test_peak_beside_boundary.py)
    bounded = _peaked(space, violation_at=_neighbours(CENTRE)[:1])
    engine = _engine(bounded, peak_beside_boundary=False)
    _evaluate(engine, [CENTRE] + _neighbours(CENTRE))
    assert not engine.local.interior_peak(centre)


def _inside(q):
    return all(0 <= v < n for v, n in zip(q, SHAPE))


def test_a_peak_on_the_box_edge_counts_with_peak_at_box_edge():
    """The narrow bump's top (2, 3, 34, 8): bore and displacement at their last candidates."""
    space = _space()
    top = [2, 3, 34, 8]
    inside = [q for q in _neighbours(top) if _inside(q)]
    assert len(inside) == 6
    engine = _engine(_peaked(space), peak_at_box_edge=True)
    _evaluate(engine, [top] + inside[:-1])
    assert not engine.local.interior_peak(np.array(top)), 'one neighbour not evaluated yet'
    _evaluate(engine, inside[-1:])
    assert engine.local.interior_peak(np.array(top))
    assert not _engine(engine.counting, peak_at_box_edge=False).local.interior_peak(
        np.array(top)), 'off by default'
    # a slope on the box edge (a better neighbour inside the box) is not a peak
    slope = [2, 3, 33, 8]
    _evaluate(engine, [slope] + [q for q in _neighbours(slope) if _inside(q)])
    assert not engine.local.interior_peak(np.array(slope))
    # an infeasible neighbour inside the box makes it a boundary point, as for any peak
    engine = _engine(_peaked(space, violation_at=inside[:1]), peak_at_box_edge=True,
                     peak_beside_boundary=False)
    _evaluate(engine, [top] + inside)
    assert not engine.local.interior_peak(np.array(top))


def _phases(result):
    return [h.phase for h in result.history]


def test_a_climb_that_ends_at_an_interior_peak_starts_the_sample_and_early_climbs():
    table = LS.synthetic_table('multimodal', [522])
    oracle = orc.CountingOracle(table.oracle(0), budget=826)
    engines = []
    r = _run(oracle, engines, **PEAK)
    engine = engines[0]
    assert engine.peak is not None and engine.peak_sampled
    peak = table.space.unflat([engine.peak])[0]
    assert engine.local.interior_peak(peak)
    phases = _phases(r)
    # the probe climbs come before the first trace, the sample after them
    assert phases.index('climb') < phases.index('sample') < phases.index('trace'), phases
    assert phases.count('sample') == 1
    assert oracle.n_evaluations == 826


def _run(oracle, engines, seed=0, **overrides):
    engine = _engine(oracle, seed=seed, **overrides)
    engines.append(engine)
    return engine.solve()


def test_a_boundary_optimum_never_starts_the_sample():
    """The twin-like synthetic family: optimum on a monotone constraint's boundary."""
    table = LS.synthetic_table('interior-monotone', [11])
    for seed in range(3):
        oracle = orc.CountingOracle(table.oracle(0), budget=826)
        engines = []
        r = _run(oracle, engines, seed=seed, **PEAK)
        assert engines[0].peak is None and 'sample' not in _phases(r)


def test_v9_is_v8_with_the_peak_settings_and_the_survey_line_climb():
    assert P.VARIANTS['recommended-v9'] == P.resolve_config('recommended-v8', **PEAK,
                                                            survey_line_climb=True)
    table = LS.synthetic_table('multimodal', [522])
    a = P.hi_pso(orc.CountingOracle(table.oracle(0), budget=400), variant='recommended-v8',
                 seed=1)
    b = P.hi_pso(orc.CountingOracle(table.oracle(0), budget=400), variant='recommended-v9',
                 seed=1, peak_probe_climbs=0, peak_sample=0, peak_climbs=0,
                 survey_line_climb=False)
    assert [h.n_evaluations for h in a.history] == [h.n_evaluations for h in b.history]
    assert a.best_objective == b.best_objective


@pytest.mark.parametrize('field', ['peak_probe_climbs', 'peak_sample', 'peak_climbs'])
def test_bad_peak_settings_are_refused(field):
    with pytest.raises(RequestError, match=field):
        P.SwarmConfig(**{field: -1})


def test_the_peak_settings_find_bumps_the_polish_left_unclimbed():
    """``recommended-v9`` against ``recommended-v8`` (no peak settings), tuning instances.

    ``syn-multimodal-t4`` s502, s510, s522, run seeds 0-9: measured 27 of 30 against 12
    (s502 10 against 3); the test asks for 10 more.
    """
    hits = {True: 0, False: 0}
    for s in (502, 510, 522):
        table = LS.synthetic_table('multimodal', [s])
        for on in hits:
            hits[on] += hits_at_budget(table, 'recommended-v9' if on else 'recommended-v8')
    assert hits[True] >= hits[False] + 10, hits


def test_a_climb_that_ends_on_the_box_edge_starts_the_sample_before_the_polish():
    """Sample before the first trace when a probe climb ends on a face of the box.

    ``syn-multimodal-t3`` s46, run seed 2: the probe climbs end on a bump's top at the
    bore's last candidate; only the box-edge rule counts it and samples before the trace.
    """
    table = LS.synthetic_table('multimodal', [46])
    phases = {}
    for variant in ('recommended-v14', 'recommended-v13'):
        engine = _engine_on(table, variant, seed=2)
        phases[variant] = _phases(engine.solve())
        if variant == 'recommended-v14':
            peak = table.space.unflat([engine.peak])[0]
            assert peak[0] == table.space.shape[0] - 1          # the bore's last candidate
            assert engine.local.interior_peak(peak)
    edge, interior = phases['recommended-v14'], phases['recommended-v13']
    assert edge.index('sample') < edge.index('trace'), edge
    assert interior.index('trace') < interior.index('sample'), interior


def test_a_peak_on_the_box_edge_finds_the_bump_the_polish_left_unclimbed():
    """``recommended-v14`` against ``recommended-v13`` (interior peaks only), a tuning instance.

    ``syn-multimodal-t3`` s46: its optimum is an interior peak on a narrow bump, and many
    runs' first climbs end on another bump's top at the bore's last candidate, which only
    the box-edge rule counts.  Run seeds 0-29, measured 26 of 30 against 15 (sixteenth
    round); the test asks for 6 more.
    """
    table = LS.synthetic_table('multimodal', [46])
    edge = hits_at_budget(table, 'recommended-v14', seeds=range(30))
    interior = hits_at_budget(table, 'recommended-v13', seeds=range(30))
    assert edge >= interior + 6, (edge, interior)


def _surveys(engine):
    """Count the slice surveys the engine's run makes (the real method, wrapped)."""
    calls = []
    survey = engine.local._survey_slices

    def counted(*args, **kwargs):
        calls.append(engine.n_unique())
        return survey(*args, **kwargs)
    engine.local._survey_slices = counted
    return calls


def test_no_slice_survey_runs_once_a_peak_is_seen_with_peak_skips_survey():
    """Run no slice survey after a peak (``peak_skips_survey``).

    ``syn-multimodal-t3`` s46, run seed 1: a probe climb ends at the optimum's peak
    before the first polish; the survey (part of that polish without the option) is not
    run, and the run still ends at the optimum.
    """
    table = LS.synthetic_table('multimodal', [46])
    k_opt, _ = table.optimum(0)
    seen = {}
    for skip in (True, False):
        # the sixteenth round's variant (recommended-v14): with the climb trace
        # (recommended-v15 and later) this run reaches no survey even without the option
        engine = _engine_on(table, 'recommended-v14', seed=1, peak_skips_survey=skip)
        calls = _surveys(engine)
        engine.solve()
        assert engine.peak is not None
        assert engine.counting.best_key == k_opt
        seen[skip] = calls
    assert seen[True] == [] and len(seen[False]) == 1, seen
