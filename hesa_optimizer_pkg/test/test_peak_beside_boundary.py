"""A peak beside the constraint boundary counts as a peak (twentieth round).

Until ``recommended-v18`` an interior peak needed every axis neighbour feasible: a climb
end with an infeasible neighbour was taken for a boundary point, where the boundary polish
(trace, slice walk, survey) looks for the optimum.  On ``syn-multimodal-t3`` s38 and s46
climbs end at the top of a bump whose infeasible neighbour is *worse* as well: the
objective itself tops out there, the constraint did not stop the climb, yet the run never
switches to the multimodal search (space-filling sample, basin climbs before every polish,
no survey) and spends its budget surveying one bump.  With ``peak_beside_boundary`` such an
end is a peak; docs/optimizer-rounds.md, twentieth round.
"""

from hesa_optimizer_pkg.core import landscapes as LS
from hesa_optimizer_pkg.core import oracle as orc
from hesa_optimizer_pkg.core import pso as P
import numpy as np
from optimizer_synthetic import hits_at_budget
from test_basin_climbs import _engine, _engine_on, _run_record, _two_bumps
from test_interior_peak import _evaluate, _neighbours, CENTRE
from test_slice_walk import _space

PLAIN = 'recommended-v18'
CHOSEN = 'recommended-v19'         # recommended-v18 + peak_beside_boundary


def _centre_top(space, infeasible=(), better=(), invalid=()):
    """Return _two_bumps' landscape with CENTRE above everything.

    ``infeasible`` designs violate the constraint; ``better`` designs are above CENTRE;
    ``invalid`` designs have no result (objective 0, as a twin's invalid designs).
    """
    base = _two_bumps(space)
    objective, violation = base.objective.copy(), np.zeros(base.objective.size)
    valid = np.ones(objective.size, bool)
    top = objective.max() + 0.01
    objective[space.flat(np.array([CENTRE]))] = top
    for rows, to, value in ((better, objective, top + 0.01), (infeasible, violation, 1.0),
                            (invalid, objective, 0.0), (invalid, valid, False)):
        if rows:
            to[space.flat(np.array(rows))] = value
    return orc.CountingOracle(orc.TableOracle(space, objective, violation, valid))


def test_an_infeasible_neighbour_counts_when_it_is_worse_too():
    space = _space()
    centre = np.array(CENTRE)
    beside = _neighbours(CENTRE)[:1]
    for option, expected in ((False, False), (True, True)):
        engine = _engine(_centre_top(space, infeasible=beside), peak_beside_boundary=option)
        _evaluate(engine, [CENTRE] + _neighbours(CENTRE)[:-1])
        assert not engine.local.interior_peak(centre), 'one neighbour not evaluated yet'
        _evaluate(engine, _neighbours(CENTRE)[-1:])
        n = engine.n_unique()
        assert engine.local.interior_peak(centre) is expected, option
        assert engine.n_unique() == n          # the check evaluates nothing
    # an infeasible neighbour above the centre: the constraint holds the climb, a boundary
    # point as before
    engine = _engine(_centre_top(space, infeasible=beside, better=beside),
                     peak_beside_boundary=True)
    _evaluate(engine, [CENTRE] + _neighbours(CENTRE))
    assert not engine.local.interior_peak(centre)
    # the design itself infeasible: no peak
    engine = _engine(_centre_top(space, infeasible=[CENTRE]), peak_beside_boundary=True)
    _evaluate(engine, [CENTRE] + _neighbours(CENTRE))
    assert not engine.local.interior_peak(centre)


def test_s46_seed_0_finds_the_peak_beside_the_boundary_and_the_optimum():
    """v18 never sees a peak and misses; the first peak here has one infeasible neighbour."""
    table = LS.synthetic_table('multimodal', [46])
    k_opt, _ = table.optimum(0)
    runs = {}
    for variant in (CHOSEN, PLAIN):
        engine = _engine_on(table, variant, seed=0)
        engine.solve()
        runs[variant] = engine
    new, plain = runs[CHOSEN], runs[PLAIN]
    assert plain.peak is None and plain.counting.best_key != k_opt
    assert new.peak is not None and new.counting.best_key == k_opt
    peak = table.space.unflat(np.array([new.peak]))[0]
    near, inside = new.local._axis_neighbours(peak)
    obj, viol, evaluated = new.counting.lookup(near[inside])
    top, _, _ = new.counting.lookup(peak[None, :])
    assert evaluated.all() and (viol > 0).any() and (obj < top[0]).all()


def test_peaks_beside_the_boundary_reach_the_optimum_more_often():
    """Run seeds 0-29 on s46: measured 30 of 30 against 26 (twentieth round)."""
    table = LS.synthetic_table('multimodal', [46])
    new = hits_at_budget(table, CHOSEN, seeds=range(30))
    plain = hits_at_budget(table, PLAIN, seeds=range(30))
    assert new >= plain + 3, (new, plain)


def test_runs_without_such_a_peak_are_unchanged():
    """An interior-monotone instance: no peak either way, every evaluation as in v18."""
    table = LS.synthetic_table('interior-monotone', [3])
    runs = {}
    for variant in (CHOSEN, PLAIN):
        engine = _engine_on(table, variant, seed=4)
        runs[variant] = _run_record(engine)
        assert engine.peak is None
    assert runs[CHOSEN] == runs[PLAIN]


def test_the_option_is_off_by_default_and_in_earlier_variants():
    assert not P.SwarmConfig().peak_beside_boundary
    assert [v for v in P.VARIANTS if P.VARIANTS[v].peak_beside_boundary] == [
        CHOSEN, 'recommended-v20', 'recommended-v21', 'recommended-v22', 'recommended-v23',
        'recommended-v24', 'recommended-v25', 'recommended-v26', 'recommended']
