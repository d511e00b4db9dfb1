"""An invalid neighbour does not make a peak (thirty-third round).

The twin gives an invalid design (the accumulator out of gas, over its rated pressure) no
result: the oracle reports objective 0 and an infinite violation.  With
``peak_beside_boundary`` the interior-peak check lets an infeasible neighbour pass when it
is worse, and 0 is always worse, so a climb that ends on the edge of the valid region,
where eta_r may still grow, was taken for an interior peak: the run then dropped its slice
survey for the multimodal search.  On the scratch twin tx20 (minimum gas fraction 0.2) C3
that cost the optimum.  With ``peak_needs_valid_neighbours`` an invalid neighbour never
counts as worse; docs/optimizer-rounds.md, thirty-third round.
"""

from hesa_optimizer_pkg.core import landscapes as LS
from hesa_optimizer_pkg.core import pso as P
import numpy as np
from test_basin_climbs import _engine, _runs_either_way
from test_interior_peak import _evaluate, _neighbours, CENTRE
from test_peak_beside_boundary import _centre_top
from test_slice_walk import _space


def test_an_invalid_neighbour_never_counts_as_worse():
    space = _space()
    centre = np.array(CENTRE)
    beside = _neighbours(CENTRE)[:1]
    for option, expected in ((False, True), (True, False)):
        engine = _engine(_centre_top(space, invalid=beside),
                         peak_needs_valid_neighbours=option)
        assert engine.cfg.peak_beside_boundary
        _evaluate(engine, [CENTRE] + _neighbours(CENTRE))
        obj, viol, _ = engine.counting.lookup(np.array(beside))
        assert obj[0] == 0.0 and np.isinf(viol[0])   # how the oracle reports it
        n = engine.n_unique()
        assert engine.local.interior_peak(centre) is expected, option
        assert engine.n_unique() == n                  # the check evaluates nothing
    # a merely infeasible, worse neighbour still passes (peak_beside_boundary)
    engine = _engine(_centre_top(space, infeasible=beside), peak_needs_valid_neighbours=True)
    _evaluate(engine, [CENTRE] + _neighbours(CENTRE))
    assert engine.local.interior_peak(centre)


def test_runs_without_invalid_designs_are_unchanged():
    """A synthetic multimodal instance has no invalid design: every evaluation as before."""
    table = LS.synthetic_table('multimodal', [46])
    assert table.valid.all()
    off, on = _runs_either_way(table, 'recommended-v24', 'peak_needs_valid_neighbours')
    assert on == off


def test_the_option_is_off_by_default_and_only_in_recommended():
    assert not P.SwarmConfig().peak_needs_valid_neighbours
    assert [v for v in P.VARIANTS if P.VARIANTS[v].peak_needs_valid_neighbours] == [
        'recommended-v25', 'recommended-v26', 'recommended']
