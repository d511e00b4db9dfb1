"""A cross line between two invalid neighbours searches both ways (thirty-fourth round).

The cross lines (eighth round) run a boundary search along the long dimension from each
infeasible axis neighbour of the target, towards the side of less violation. On a twin the
neighbour can lie in the invalid region (over the rated pressure, the accumulator out of
gas), where the twin gives no result: both sides then read an infinite violation, and the
search went to the first side (+1) only. On the scratch twin tx38 (gear-motor preset, 10 MPa
rating, minimum gas fraction 0.15) C5, the feasible part of the optimum's line lay on the
other side: 2 of 10 runs ended 7.4e-3 below the optimum. With
``cross_line_both_ways_on_tie`` equally violating sides are both searched;
docs/optimizer-rounds.md, thirty-fourth round.
"""

from hesa_optimizer_pkg.core import landscapes as LS
from hesa_optimizer_pkg.core import oracle as orc
from hesa_optimizer_pkg.core import pso as P
import numpy as np
from test_basin_climbs import _engine, _runs_either_way
from test_slice_walk import _space

LINE = (0, 0, None, 6)      # the line along the gear dimension (2) that the test searches
FEASIBLE_TO = 12            # gear indices 0..12 feasible, 13-14 infeasible, 15.. invalid
START = 25                  # the cross line's infeasible (here: invalid) design


def _line_oracle(space):
    """Feasible low gears, a band of infeasible ones, then the invalid region (as tx38 C5)."""
    b, d, g, k = np.meshgrid(*[np.arange(n) for n in space.shape], indexing='ij')
    on_line = (b == LINE[0]) & (d == LINE[1]) & (k == LINE[3])
    objective = np.where(on_line, 0.5 + 0.01 * g, 0.1).astype(float)
    violation = np.where(on_line & (g > FEASIBLE_TO), 0.5, 0.0)
    valid = ~(on_line & (g > FEASIBLE_TO + 2))
    objective[~valid] = 0.0
    return orc.CountingOracle(orc.TableOracle(space, objective.ravel(), violation.ravel(),
                                              valid.ravel()))


def _design(gear):
    return np.array([LINE[0], LINE[1], gear, LINE[3]], dtype=np.int64)


def test_both_sides_are_searched_when_both_neighbours_are_invalid():
    space = _space()
    for option, found in ((False, False), (True, True)):
        engine = _engine(_line_oracle(space), cross_line_both_ways_on_tie=option)
        assert engine.local._boundary_from_infeasible(_design(START), 2)
        boundary = _design(FEASIBLE_TO)[None, :]
        assert bool(engine.counting.is_cached(boundary)[0]) is found, option
        if found:   # the boundary design was offered: the best so far
            assert engine.best.idx.tolist() == _design(FEASIBLE_TO).tolist()
            assert engine.n_unique() <= 16   # two gallops, one bisection: no scan of 40


def test_a_side_of_less_violation_is_still_searched_alone():
    """One neighbour valid and infeasible, the other invalid: one search, as before."""
    space = _space()
    runs = {}
    for option in (False, True):
        engine = _engine(_line_oracle(space), cross_line_both_ways_on_tie=option)
        assert engine.local._boundary_from_infeasible(_design(FEASIBLE_TO + 2), 2)
        runs[option] = engine.counting.evaluated_designs()[0].tolist()
        assert engine.counting.is_cached(_design(FEASIBLE_TO)[None, :])[0]
    assert runs[True] == runs[False]


def test_runs_without_invalid_designs_are_unchanged():
    """A synthetic multimodal instance has no invalid design: every evaluation as before."""
    table = LS.synthetic_table('multimodal', [46])
    assert table.valid.all()
    off, on = _runs_either_way(table, 'recommended-v25', 'cross_line_both_ways_on_tie')
    assert on == off


def test_the_option_is_off_by_default_and_only_in_recommended_v26_and_later():
    assert not P.SwarmConfig().cross_line_both_ways_on_tie
    assert [v for v in P.VARIANTS if P.VARIANTS[v].cross_line_both_ways_on_tie] == [
        'recommended-v26', 'recommended']
