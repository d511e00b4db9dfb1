"""The response-surface step of the recommended Hi-PSO (local.LocalPhases.model_step).

A landscape the step's quadratic models fit exactly (a concave quadratic objective behind
a linear damping-like bound, over a small catalogue space) shows what it is for; a
staircase landscape they cannot fit shows what it may cost; a tuning instance shows the
gain over the eighth round's default within the budget.
"""

from hesa_optimizer_pkg.core import operators as ops
from hesa_optimizer_pkg.core import oracle as orc
from hesa_optimizer_pkg.core import pso as P
from hesa_optimizer_pkg.core.errors import RequestError
from hesa_optimizer_pkg.core.space import LearningSpace
import numpy as np
from optimizer_synthetic import hits_at_budget
import pytest

SHAPE = (4, 5, 30, 9)


def _space():
    cand = (np.array([25.0, 32.0, 50.0, 80.0]) * 1e-3, np.linspace(8e-6, 3.15e-5, SHAPE[1]),
            np.linspace(2.0, 10.0, SHAPE[2]), np.linspace(0.16, 0.24, SHAPE[3]))
    return LearningSpace(candidates=cand, box=tuple((c[0], c[-1]) for c in cand))


@pytest.fixture(scope='module')
def quadratic():
    """Objective peaked at an infeasible centre; the optimum lies on the linear bound."""
    space = _space()
    z = space.unit_values(space.grid_indices())
    objective = 0.7 - ((z - [0.6, 0.5, 0.7, 0.6]) ** 2 * [0.1, 0.2, 0.15, 0.25]).sum(1)
    c = z @ np.array([0.4, 0.7, 1.0, 0.5])
    violation = np.maximum(0.0, c / 1.1 - 1.0)
    return orc.TableOracle(space, objective, violation, np.ones(objective.size, bool))


def _optimum(table):
    return int(np.argmax(np.where(table.violation <= 0, table.objective, -np.inf)))


def _engine(table, budget=None, **overrides):
    oracle = orc.CountingOracle(table, budget=budget)
    cfg = P.resolve_config('recommended', **overrides)
    coords = ops.coordinates_for(oracle.space, cfg.coordinates, cfg.snap_positions)
    return P.Engine(oracle, cfg, np.random.default_rng(0), coords), oracle


def _evaluate_spread(eng, oracle, n, exclude, seed=3):
    """Evaluate n random designs (never ``exclude``); make the best the engine's target."""
    rng = np.random.default_rng(seed)
    flat = rng.choice(np.setdiff1d(np.arange(oracle.space.size), [exclude]), n, replace=False)
    idx = oracle.space.unflat(flat)
    obj, viol, _, _ = oracle.evaluate(idx)
    for k in range(n):
        eng.best.offer(obj[k], viol[k], eng.coords.position_of(idx[k]), idx[k])


def test_exact_models_reach_the_optimum_with_one_evaluation(quadratic):
    k_opt = _optimum(quadratic)
    eng, oracle = _engine(quadratic)
    _evaluate_spread(eng, oracle, 80, exclude=k_opt)
    start = eng.best.idx.copy()
    assert not np.array_equal(start, quadratic.space.unflat([k_opt])[0])
    used = oracle.n_evaluations
    assert eng.local.model_step() is True
    assert oracle.n_evaluations == used + 1
    assert np.array_equal(eng.best.idx, quadratic.space.unflat([k_opt])[0])


def test_the_step_runs_once_per_target(quadratic):
    eng, oracle = _engine(quadratic)
    _evaluate_spread(eng, oracle, 80, exclude=_optimum(quadratic))
    eng.local.polished.add(('model', eng.local.flat_key(eng.best.idx)))
    used = oracle.n_evaluations
    assert eng.local.model_step() is False
    assert oracle.n_evaluations == used


def test_designs_in_one_plane_fit_no_model_and_cost_nothing(quadratic):
    # the (n_g, k_t) plane of one slice leaves the bore and displacement terms unknown: a
    # least-squares fit would still answer (its minimum-norm solution), wrongly
    eng, oracle = _engine(quadratic)
    plane = np.array([(1, 2, g, k) for g in range(SHAPE[2]) for k in range(SHAPE[3])])
    obj, viol, _, _ = oracle.evaluate(plane)
    for j in range(len(plane)):
        eng.best.offer(obj[j], viol[j], eng.coords.position_of(plane[j]), plane[j])
    used = oracle.n_evaluations
    assert eng.local.model_step() is False
    assert oracle.n_evaluations == used


def test_a_wrong_model_costs_at_most_its_tries_and_keeps_the_best(quadratic):
    # on terraces no quadratic fits: the step spends at most model_tries evaluations and
    # the target moves only to an evaluated better design
    space = quadratic.space
    terraces = np.floor(quadratic.objective * 40) / 40
    table = orc.TableOracle(space, terraces, quadratic.violation, quadratic.valid)
    eng, oracle = _engine(table)
    _evaluate_spread(eng, oracle, 80, exclude=_optimum(table))
    before = float(eng.best.obj)
    used = oracle.n_evaluations
    eng.local.model_step()
    assert oracle.n_evaluations - used <= eng.cfg.model_tries
    assert eng.best.obj >= before and eng.best.viol <= 0


def test_a_spent_budget_stops_the_step(quadratic):
    eng, oracle = _engine(quadratic, budget=80)
    _evaluate_spread(eng, oracle, 80, exclude=_optimum(quadratic))
    assert oracle.exhausted
    assert eng.local.model_step() is None


@pytest.mark.parametrize('field, value', [('model_points', 0), ('model_tries', 0),
                                          ('model_margin', -1)])
def test_bad_model_settings_are_refused(field, value):
    with pytest.raises(RequestError):
        P.resolve_config('recommended', **{field: value})


def test_the_step_finds_the_interior_optimum_within_the_budget():
    # syn-interior-monotone-t4 s513 (tuning half): measured 10 against 7 hits of 10
    from hesa_optimizer_pkg.core import landscapes as LS
    table = LS.synthetic_table('interior-monotone', [513])
    hits = {v: hits_at_budget(table, v) for v in ('recommended', 'recommended-v7')}
    assert hits['recommended'] >= 9 and hits['recommended-v7'] <= hits['recommended'] - 2, hits
