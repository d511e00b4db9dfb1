"""The cap on each swarm's iterations and the descent's pattern move (twelfth round).

docs/optimizer-rounds.md "Twelfth round".  A swarm restarts after ``restart_patience`` iterations
without improving its best.  A swarm that keeps improving by small steps (a long gentle
slope, as the eta_load objective of the gear-motor twins has) is never restarted by that
rule and can spend most of the budget before the local phases start;
``swarm_max_iterations`` ends it after that many iterations, improving or not.
``descent_pattern`` repeats a descent step that improved the target while it goes on
improving (one evaluation per step, where a diagonal step found by the Moore ring costs
up to 80).
"""

from hesa_optimizer_pkg.core import oracle as orc
from hesa_optimizer_pkg.core import pso as P
from hesa_optimizer_pkg.core.errors import RequestError
import numpy as np
import pytest
from test_basin_climbs import _engine, _grid
from test_slice_walk import _space, SHAPE


def _slope(space):
    """Return a gentle slope with a little ripple: a swarm improves on it for long."""
    u = _grid() / (np.array(SHAPE) - 1.0)
    objective = 0.5 + 0.05 * u.sum(1) + 1e-4 * np.sin(37.0 * u).sum(1)
    return orc.TableOracle(space, objective, np.zeros(objective.size),
                           np.ones(objective.size, bool))


def _swarm_runs(history):
    """Return the lengths of the runs of consecutive 'swarm' records (one per swarm)."""
    runs, n = [], 0
    for h in history:
        if h.phase == 'swarm':
            n += 1
        elif n:
            runs.append(n)
            n = 0
    return runs + ([n] if n else [])


def _run(**overrides):
    oracle = orc.CountingOracle(_slope(_space()), budget=600)
    return P.hi_pso(oracle, variant='recommended', seed=3, **overrides)


def test_a_capped_swarm_restarts_after_that_many_iterations():
    free = _swarm_runs(_run(swarm_max_iterations=None).history)
    capped = _swarm_runs(_run(swarm_max_iterations=4).history)
    # without the cap the first swarm improves for longer than four iterations
    assert free[0] > 4
    assert capped and max(capped) <= 4
    assert max(free) > 4


#: each variant since the twelfth round: (name, the variant it extends, its settings,
#: those settings' values in that variant)
VARIANT_STEPS = [
    ('recommended-v10', 'recommended-v9', {'swarm_max_iterations': 10,
                                           'cross_lines_rewalk': True},
     {'swarm_max_iterations': None, 'cross_lines_rewalk': False}),
    ('recommended-v11', 'recommended-v10', {'rewalk_trace': False}, {'rewalk_trace': True}),
    ('recommended-v12', 'recommended-v11', {'walk_line_climb': True},
     {'walk_line_climb': False}),
    ('recommended-v13', 'recommended-v12', {'survey_blocked_steps': 3},
     {'survey_blocked_steps': 0}),
    ('recommended-v14', 'recommended-v13', {'peak_at_box_edge': True,
                                            'peak_skips_survey': True},
     {'peak_at_box_edge': False, 'peak_skips_survey': False}),
    ('recommended-v15', 'recommended-v14', {'climb_trace_patience': 1, 'climb_trace_rank': 3},
     {'climb_trace_patience': 0, 'climb_trace_rank': 0}),
    ('recommended-v16', 'recommended-v15', {'survey_walks_target': True},
     {'survey_walks_target': False}),
    ('recommended-v17', 'recommended-v16', {'polish_best_first': True},
     {'polish_best_first': False}),
    ('recommended-v18', 'recommended-v17', {'climb_trace_blocked_better': True},
     {'climb_trace_blocked_better': False}),
    ('recommended-v19', 'recommended-v18', {'peak_beside_boundary': True},
     {'peak_beside_boundary': False}),
    ('recommended-v20', 'recommended-v19', {'surrogate_picks': 4}, {'surrogate_picks': 0}),
    ('recommended-v21', 'recommended-v20', {'surrogate_growth': 0.25},
     {'surrogate_growth': 0.0}),
    ('recommended-v22', 'recommended-v21', {'boundary_secant': True},
     {'boundary_secant': False}),
    ('recommended-v23', 'recommended-v22', {'slice_survey': 4}, {'slice_survey': 3}),
    ('recommended-v24', 'recommended-v23', {'slice_survey': 5}, {'slice_survey': 4}),
    ('recommended-v25', 'recommended-v24', {'peak_needs_valid_neighbours': True},
     {'peak_needs_valid_neighbours': False}),
    ('recommended-v26', 'recommended-v25', {'cross_line_both_ways_on_tie': True},
     {'cross_line_both_ways_on_tie': False}),
    ('recommended', 'recommended-v26', {'ratio_ridge': True}, {'ratio_ridge': False}),
]


@pytest.mark.parametrize('name, base, settings, before', VARIANT_STEPS,
                         ids=[step[0] for step in VARIANT_STEPS])
def test_each_variant_is_the_one_before_plus_its_settings(name, base, settings, before):
    assert P.VARIANTS[name] == P.resolve_config(base, **settings)
    assert {k: getattr(P.VARIANTS[base], k) for k in before} == before


def test_the_trace_that_leaves_the_plane_is_an_option_not_adopted():
    assert not P.VARIANTS['recommended'].trace_leaves_plane


def test_bad_swarm_cap_is_refused():
    with pytest.raises(RequestError, match='swarm_max_iterations'):
        P.SwarmConfig(swarm_max_iterations=0)


def _staircase(space):
    """Return objective n_g's index, feasible where n_g's index + k_t's index <= 40.

    From a boundary design every better feasible neighbour is diagonal (n_g up, k_t
    down): the coordinate descent confirms with the Moore ring at every step.
    """
    g = _grid()
    objective = g[:, 2].astype(float)
    violation = np.maximum(0.0, g[:, 2] + g[:, 3] - 40.0)
    return orc.TableOracle(space, objective, violation, np.ones(objective.size, bool))


def _descend(pattern):
    """Descend from a boundary design of the staircase; return (end, evaluations)."""
    oracle = orc.CountingOracle(_staircase(_space()))
    eng = _engine(oracle, descent_pattern=pattern)
    start = np.array([1, 2, 29, 11])              # on the boundary: 29 + 11 = 40
    obj, viol, _, _ = oracle.evaluate(start[None, :])
    eng.best.offer(obj[0], viol[0], eng.coords.position_of(start), start)
    assert eng.local.descend()
    assert eng.best.viol == 0
    return list(eng.best.idx), oracle.n_evaluations


def test_the_pattern_move_walks_a_diagonal_staircase_for_a_few_evaluations():
    ring_end, ring_cost = _descend(False)
    pattern_end, pattern_cost = _descend(True)
    # both reach n_g's last candidate on the boundary
    assert ring_end[2] == pattern_end[2] == 39
    assert ring_end[2] + ring_end[3] <= 40 and pattern_end[2] + pattern_end[3] <= 40
    assert pattern_end == ring_end
    # measured 141 against 260 evaluations
    assert pattern_cost * 1.5 < ring_cost, (pattern_cost, ring_cost)
