"""The slice walk of the recommended Hi-PSO (local.LocalPhases.walk) on a staircase landscape.

The landscape copies the shape that defeated the boundary trace on tight-damping twin
variants: efficiency grows with the electrical coupling g * k until a damping bound, each
(bore, displacement) slice scales the coupling differently, so every slice has a staircase
boundary in the (gear, k_t) plane and the optimum is the boundary point that comes closest
to the bound, in whichever slice.
"""

from hesa_optimizer_pkg.core import operators as ops
from hesa_optimizer_pkg.core import oracle as orc
from hesa_optimizer_pkg.core import pso as P
from hesa_optimizer_pkg.core.space import LearningSpace
import numpy as np
from optimizer_synthetic import hits_at_budget
import pytest

SHAPE = (3, 4, 40, 12)
SCALE = np.array([[1.00, 0.93, 1.07, 1.21],
                  [1.30, 1.37, 1.43, 1.51],
                  [1.90, 2.00, 2.10, 2.20]])
BOUND = 100.0


def _space():
    cand = (np.linspace(0.025, 0.08, SHAPE[0]), np.linspace(8e-6, 3.15e-5, SHAPE[1]),
            np.linspace(2.0, 10.0, SHAPE[2]), np.linspace(0.16, 0.24, SHAPE[3]))
    return LearningSpace(candidates=cand, box=tuple((c[0], c[-1]) for c in cand))


def _table(space):
    b, d, g, k = np.meshgrid(*[np.arange(n) for n in SHAPE], indexing='ij')
    coupling = (g + 1.0) * (k + 1.0) * SCALE[b, d] * 0.4
    # larger bores lose; the (0, 1) slice is a little better than its neighbours, its best
    # boundary point lies wherever the staircase comes closest to the bound
    objective = 0.5 + 1e-3 * coupling / BOUND - 1e-4 * b + 3e-5 * ((b == 0) & (d == 1))
    violation = np.maximum(0.0, coupling / BOUND - 1.0)
    return orc.TableOracle(space, objective.ravel(), violation.ravel(),
                           np.ones(objective.size, bool))


@pytest.fixture(scope='module')
def table():
    return _table(_space())


def _engine(oracle, **overrides):
    cfg = P.resolve_config('recommended', **overrides)
    coords = ops.coordinates_for(oracle.space, cfg.coordinates, cfg.snap_positions)
    return P.Engine(oracle, cfg, np.random.default_rng(0), coords)


def _slice_best(table, slice_index):
    """Flat index of the best feasible design of one (bore, displacement) slice."""
    obj = np.where(table.violation <= 0, table.objective, -np.inf).reshape(SHAPE)
    sub = obj[slice_index]
    g, k = np.unravel_index(np.argmax(sub), sub.shape)
    return np.array(slice_index + (g, k))


def _offer_start(eng, oracle, start):
    """Evaluate start and make it the engine's best (the target of the local phases)."""
    obj, viol, _, _ = oracle.evaluate(start[None, :])
    eng.best.offer(obj[0], viol[0], eng.coords.position_of(start), start)


def test_the_fixture_puts_the_optimum_in_another_slice_on_the_boundary(table):
    k, best, viol = table.true_optimum()
    idx = np.unravel_index(k, SHAPE)
    assert viol == 0 and idx[:2] != (0, 0)
    assert idx[2] + 1 < SHAPE[2] and idx[3] + 1 < SHAPE[3]   # not at the box's corner
    start = _slice_best(table, (0, 0))
    assert table.objective[np.ravel_multi_index(tuple(start), SHAPE)] < best


def test_walk_climbs_from_one_slice_best_to_the_optimum_of_a_neighbour_slice(table):
    oracle = orc.CountingOracle(table)
    eng = _engine(oracle)
    start = _slice_best(table, (0, 0))
    _offer_start(eng, oracle, start)
    assert eng.local.walk()
    k, best, _ = table.true_optimum()
    assert eng.best.obj == best
    assert int(np.ravel_multi_index(tuple(eng.best.idx), SHAPE)) == k
    # one boundary per line of the short plane dimension, a few slices: far below the space
    assert oracle.n_evaluations < 0.2 * table.space.size


def test_walk_stops_at_once_for_an_interior_target_without_interior_lines(table):
    """No side of the long dimension is infeasible, and the target is off its ends."""
    oracle = orc.CountingOracle(table)
    eng = _engine(oracle, slice_interior=False, cross_lines=False)
    start = np.array([0, 0, 5, 2])
    _offer_start(eng, oracle, start)
    assert eng.local.walk()
    assert oracle.n_evaluations <= 3       # the start and its two neighbours along gear


def test_recommended_hits_the_staircase_optimum_more_often_than_recommended_v1(table):
    """Seeded runs (deterministic): 5 % budget, 10 seeds; the walk runs between swarms."""
    k, best, _ = table.true_optimum()
    budget = int(0.05 * table.space.size)
    hits = {}
    for variant in ('recommended', 'recommended-v1'):
        hits[variant] = 0
        for seed in range(10):
            oracle = orc.CountingOracle(table, budget=budget)
            # the walk alone (the survey spends a small space's budget on its 12 slices)
            walk_only = {'slice_survey': 0, 'slice_interior': False} \
                if variant == 'recommended' else {}
            r = P.hi_pso(oracle, variant=variant, seed=seed, **walk_only)
            assert r.n_evaluations <= budget
            hits[variant] += r.best_feasible and r.best_objective == best
    assert hits['recommended'] >= 9 and hits['recommended-v1'] <= hits['recommended'] - 3, hits


def test_lines_that_contradict_monotone_feasibility_drop_the_walk_and_the_trace(table):
    """Each traced line's probes are checked; after two contradicting lines both phases stop."""
    eng = _engine(orc.CountingOracle(table))
    local = eng.local
    assert local.walk_enabled and local.trace_enabled
    local._check_monotone([(1, True), (2, True), (4, False), (3, False)])   # monotone
    local._check_monotone([(5, True), (9, False)])
    assert local.nonmonotone == 0 and local.walk_enabled
    local._check_monotone([(1, True), (2, False), (3, True)])    # feasible beyond infeasible
    assert local.nonmonotone == 1 and local.walk_enabled
    local._check_monotone([(-4, False), (-2, True)])
    assert local.nonmonotone == 2
    assert not local.walk_enabled and not local.trace_enabled


def _two_basin_table(space):
    """Slices (bore, displacement) form two basins: a climb from one never reaches the other."""
    b, d, g, k = np.meshgrid(*[np.arange(n) for n in SHAPE], indexing='ij')
    coupling = (g + 1.0) * (k + 1.0) * SCALE[b, d] * 0.4
    basins = np.maximum(8e-4 - 4e-4 * (np.abs(b - 2) + np.abs(d - 3)),
                        5e-4 - 4e-4 * (b + d))
    objective = 0.5 + 1e-3 * coupling / BOUND + basins
    violation = np.maximum(0.0, coupling / BOUND - 1.0)
    return orc.TableOracle(space, objective.ravel(), violation.ravel(),
                           np.ones(objective.size, bool))


@pytest.mark.parametrize('survey', [0, 2])
def test_the_slice_survey_finds_the_basin_a_slice_climb_cannot_reach(survey):
    table = _two_basin_table(_space())
    k, best, _ = table.true_optimum()
    assert np.unravel_index(k, SHAPE)[:2] == (2, 3)
    oracle = orc.CountingOracle(table)
    eng = _engine(oracle, slice_survey=survey)
    start = _slice_best(table, (0, 0))
    _offer_start(eng, oracle, start)
    assert eng.local.walk()
    assert (eng.best.obj == best) == bool(survey)
    assert oracle.n_evaluations < 0.2 * table.space.size


def _few_feasible_slices_table(space, feasible_slices):
    """Build the staircase, feasible only in the given (bore, displacement) slices."""
    b, d, g, k = np.meshgrid(*[np.arange(n) for n in SHAPE], indexing='ij')
    coupling = (g + 1.0) * (k + 1.0) * SCALE[b, d] * 0.4
    objective = 0.5 + 1e-3 * coupling / BOUND + 1e-4 * (b + d)   # far slices are better
    violation = np.maximum(0.0, coupling / BOUND - 1.0)
    open_slice = np.zeros(SHAPE[:2], bool)
    for s in feasible_slices:
        open_slice[s] = True
    violation = np.where(open_slice[b, d], violation, violation + 1.0)
    return orc.TableOracle(space, objective.ravel(), violation.ravel(),
                           np.ones(objective.size, bool))


@pytest.mark.parametrize('limit', [0, 3])
def test_the_survey_stops_after_its_miss_limit_of_slices_without_a_feasible_design(limit):
    # slices by distance from the target's (0, 0): (0, 1) and (1, 0) feasible, then the
    # three at distance 2 are not, ..., the far (2, 3) is feasible (and best)
    table = _few_feasible_slices_table(_space(), [(0, 0), (0, 1), (1, 0), (2, 3)])
    oracle = orc.CountingOracle(table)
    eng = _engine(oracle, survey_miss_limit=limit)
    start = _slice_best(table, (0, 0))
    _offer_start(eng, oracle, start)
    probes = []
    line_best = eng.local._line_best
    eng.local._line_best = lambda pos, i, d: probes.append(tuple(pos[:2])) or line_best(
        pos, i, d)
    found = eng.local._survey_slices((2, 3, 1), [0, 1])
    slices = [tuple(int(v) for v in p[:2]) for p in found]
    if limit:
        # the three feasible slices nearest first, then three misses in a row: stop
        assert sorted(slices) == [(0, 0), (0, 1), (1, 0)]
        assert len(probes) == 6
    else:
        assert sorted(slices) == [(0, 0), (0, 1), (1, 0), (2, 3)] and slices[0] == (2, 3)
        assert len(probes) == 12


def test_the_miss_limit_leaves_the_budget_to_the_search_on_a_small_feasible_set():
    # syn-interior-nonmonotone-t3 s13 (tuning half): 0.4 % of the space feasible; the full
    # survey spent about 440 of 826 evaluations on lines without a feasible design
    from hesa_optimizer_pkg.core import landscapes as LS
    table = LS.synthetic_table('interior-nonmonotone', [13])
    hits = {v: hits_at_budget(table, v) for v in ('recommended', 'recommended-v4')}
    # measured 10 against 3
    assert hits['recommended'] >= hits['recommended-v4'] + 4, hits


def test_a_negative_miss_limit_is_refused():
    from hesa_optimizer_pkg.core.errors import RequestError
    with pytest.raises(RequestError, match='survey_miss_limit'):
        P.resolve_config('recommended', survey_miss_limit=-1)


def _line_boundary_value(table, pos):
    """Return (feasible, objective) of the last feasible gear along pos's line.

    Feasibility falls monotone with the coupling: what one boundary probe must find.
    """
    obj = table.objective.reshape(SHAPE)
    viol = table.violation.reshape(SHAPE)
    b, d, _, k = pos
    feasible = np.flatnonzero(viol[b, d, :, k] <= 0)
    if not feasible.size:
        return False, -np.inf
    return True, float(obj[b, d, feasible[-1], k])


def test_neighbour_probes_walk_the_neighbour_slices_best_probe_first(table):
    oracle = orc.CountingOracle(table)
    eng = _engine(oracle)
    start = _slice_best(table, (1, 1))
    _offer_start(eng, oracle, start)
    start_obj = eng.best.obj
    neighbours = []
    for j in (0, 1):
        for s in (1, -1):
            q = start.copy()
            q[j] += s
            if 0 <= q[j] < SHAPE[j]:
                neighbours.append(q)
    order = eng.local._probe_order([start] + neighbours, (2, 3, 1), [0, 1])
    assert np.array_equal(order[0], start)          # the target's own slice stays first
    want = sorted(neighbours, key=lambda q: (not _line_boundary_value(table, q)[0],
                                             -_line_boundary_value(table, q)[1]))
    assert [tuple(q[:2]) for q in order[1:]] == [tuple(q[:2]) for q in want]
    assert len({tuple(q[:2]) for q in want}) == 4
    # every probe was offered: the best probe is already the engine's best if it wins
    best_probe = max(_line_boundary_value(table, q)[1] for q in neighbours)
    assert eng.best.obj == max(best_probe, start_obj)
    # one gallop and bisection per neighbour, not a walk of its lines
    assert oracle.n_evaluations <= 1 + 4 * 12


def test_a_walked_neighbour_slice_is_not_probed_again(table):
    oracle = orc.CountingOracle(table)
    eng = _engine(oracle)
    start = _slice_best(table, (1, 1))
    _offer_start(eng, oracle, start)
    walked = start.copy()
    walked[0] = 2
    eng.local.polished.add(('walk', 1, 2, 1))
    order = eng.local._probe_order([start, walked], (2, 3, 1), [0, 1])
    assert len(order) == 1 and oracle.n_evaluations == 1


def test_neighbour_probes_reach_a_neighbour_slice_optimum_before_the_budget_ends():
    # syn-interior-monotone-t3 s23 (tuning half): the optimum lies in a neighbour slice one
    # line from the target's; without the probes the walks of two other neighbour slices
    # spent the rest of the budget first
    from hesa_optimizer_pkg.core import landscapes as LS
    table = LS.synthetic_table('interior-monotone', [23])
    hits = {v: hits_at_budget(table, v) for v in ('recommended', 'recommended-v5')}
    # measured 10 against 7
    assert hits['recommended'] >= hits['recommended-v5'] + 2, hits


# --- cross lines: an interior target next to a wide staircase tread (eighth round) -------
# syn-interior-monotone-t4 s512 (tuning half, study space, shape (6, 10, 81, 17)): the
# runner-up (4, 6, 45, 9) is its k_t line's objective peak, inside the long dimension n_g;
# its k_t + 1 neighbour is infeasible, and on that line the boundary, the optimum
# (4, 6, 37, 10), lies 8 n_g steps back: past the trace's patience and the descent's radius.
TREAD_SEED = 512
TREAD_RUNNER_UP = np.array([4, 6, 45, 9])
TREAD_OPTIMUM = np.array([4, 6, 37, 10])


@pytest.fixture(scope='module')
def tread_table():
    from hesa_optimizer_pkg.core import landscapes as LS
    return LS.synthetic_table('interior-monotone', [TREAD_SEED])


def _tread_engine(tread_table, **overrides):
    oracle = orc.CountingOracle(tread_table.oracle(0))
    eng = _engine(oracle, **overrides)
    _offer_start(eng, oracle, TREAD_RUNNER_UP)
    return eng, oracle


def test_the_tread_fixture_is_what_the_cross_lines_are_for(tread_table):
    k_opt, _ = tread_table.optimum(0)
    assert np.array_equal(tread_table.space.unflat([k_opt])[0], TREAD_OPTIMUM)
    shape = tread_table.space.shape
    obj = tread_table.objective[:, 0].reshape(shape)
    feasible = (tread_table.violation[:, 0] <= 0).reshape(shape)
    b, d, g, k = TREAD_RUNNER_UP
    assert feasible[b, d, g, k] and feasible[b, d, g + 1, k] and feasible[b, d, g - 1, k]
    assert not feasible[b, d, g, k + 1]
    assert np.flatnonzero(feasible[b, d, :, k + 1]).max() == TREAD_OPTIMUM[2]
    assert obj[tuple(TREAD_OPTIMUM)] > obj[tuple(TREAD_RUNNER_UP)]


def test_cross_lines_reach_the_boundary_a_wide_tread_away(tread_table):
    eng, oracle = _tread_engine(tread_table)
    assert eng.cfg.cross_lines
    assert eng.local.walk()
    assert np.array_equal(eng.best.idx, TREAD_OPTIMUM)
    # the two n_g neighbours, six axis neighbours, three blocked sides (D, D_m and k_t + 1)
    # of two n_g neighbours and one gallop and bisection each (measured: 39)
    assert oracle.n_evaluations <= 2 + 6 + 3 * 12, oracle.n_evaluations
    used = oracle.n_evaluations
    assert eng.local._cross_lines(TREAD_RUNNER_UP, 2) is False   # once per target
    assert oracle.n_evaluations == used


def test_without_cross_lines_the_walk_leaves_the_tread_target_where_it_is(tread_table):
    eng, oracle = _tread_engine(tread_table, cross_lines=False)
    assert eng.local.walk()
    assert np.array_equal(eng.best.idx, TREAD_RUNNER_UP)


@pytest.mark.parametrize('rewalk,rewalk_trace', [(False, True), (True, True), (True, False)])
def test_a_target_the_cross_lines_moved_is_walked_before_a_descent(tread_table, rewalk,
                                                                   rewalk_trace):
    eng, oracle = _tread_engine(tread_table, cross_lines_rewalk=rewalk, model_step=False,
                                rewalk_trace=rewalk_trace)
    calls = []
    for name in ('trace', 'walk', 'descend'):
        def spy(_name=name, _method=getattr(eng.local, name)):
            calls.append((_name, tuple(int(i) for i in eng.target.idx)))
            return _method()
        setattr(eng.local, name, spy)
    assert eng.local.polish()
    moved = tuple(int(i) for i in TREAD_OPTIMUM)
    first = calls.index(next(c for c in calls if c[1] == moved))
    # the cross lines of the first walk move the runner-up to the optimum; then either a
    # descent from it at once or (rewalk) the next polish pass: a trace (unless
    # rewalk_trace is off) and a walk first
    assert calls[:first] == [('trace', tuple(TREAD_RUNNER_UP)), ('walk', tuple(TREAD_RUNNER_UP))]
    expected = [('descend', moved)]
    if rewalk:
        expected = [('trace', moved), ('walk', moved)] if rewalk_trace else [('walk', moved)]
    assert calls[first:first + len(expected)] == expected, calls
    if rewalk and not rewalk_trace:
        # nor later: a target is traced only at the start of a pass that is no rewalk
        assert ('trace', moved) not in calls


def test_cross_lines_find_the_tread_optimum_within_the_budget(tread_table):
    hits = {v: hits_at_budget(tread_table, v) for v in ('recommended', 'recommended-v6')}
    # measured 10 against 3
    assert hits['recommended'] >= 9 and hits['recommended-v6'] <= hits['recommended'] - 4, hits


def _inside_peak_table(space):
    """_two_basin_table's slices, each line's optimum two L steps inside its boundary.

    Along the gear ratio (L) the objective peaks two candidates below the last feasible
    one (h25 C5, the eleventh round: n_g 29 optimal, 31 the boundary).
    """
    b, d, g, k = np.meshgrid(*[np.arange(n) for n in SHAPE], indexing='ij')
    coupling = (g + 1.0) * (k + 1.0) * SCALE[b, d] * 0.4
    edge = np.minimum(np.floor(BOUND / ((k + 1.0) * SCALE[b, d] * 0.4)) - 1.0,
                      SHAPE[2] - 1)                                  # last feasible g
    basins = np.maximum(8e-4 - 4e-4 * (np.abs(b - 2) + np.abs(d - 3)),
                        5e-4 - 4e-4 * (b + d))
    objective = 0.5 + basins + 1e-6 * k - 1e-5 * (g - (edge - 2.0)) ** 2
    violation = np.maximum(0.0, coupling / BOUND - 1.0)
    return orc.TableOracle(space, objective.ravel(), violation.ravel(),
                           np.ones(objective.size, bool)), edge


def _inside_peak_optimum(table, edge):
    """Return the inside-peak landscape's optimum (slice (2, 3), largest k_t, 2 L steps in)."""
    k = SHAPE[3] - 1
    optimum = (2, 3, int(edge[2, 3, 0, k]) - 2, k)
    assert int(np.argmax(np.where(table.violation <= 0, table.objective, -np.inf))) == int(
        table.space.flat(np.array([optimum]))[0])
    return optimum


@pytest.mark.parametrize('climb', [False, True])
def test_the_survey_line_climb_reaches_an_optimum_inside_the_boundary(climb):
    table, edge = _inside_peak_table(_space())
    oracle = orc.CountingOracle(table)
    # probes gallop from the target's L (no warm start), so they pass the inner optimum by
    eng = _engine(oracle, slice_survey=2, survey_line_climb=climb, survey_warm_start=False)
    start = np.array([0, 0, int(edge[0, 0, 0, 9]), 9])
    _offer_start(eng, oracle, start)
    assert eng.local.walk()
    assert tuple(eng.best.idx[:2]) == (2, 3)
    # the survey's best probe: slice (2, 3) at the target's k_t, on its boundary g = 10;
    # the line's optimum two steps inside it is evaluated only by the line climb
    assert edge[2, 3, 0, 9] == 10
    inner = np.array([[2, 3, 8, 9]])
    assert bool(oracle.is_cached(inner)[0]) is climb


@pytest.mark.parametrize('climb', [False, True])
def test_the_walk_line_climb_reaches_a_slice_optimum_inside_its_boundary(climb):
    table, edge = _inside_peak_table(_space())
    oracle = orc.CountingOracle(table)
    # the survey's best slice (2, 3) is walked; no line climb from the survey's best probe
    eng = _engine(oracle, slice_survey=1, survey_line_climb=False, survey_warm_start=False,
                  walk_line_climb=climb)
    start = np.array([0, 0, int(edge[0, 0, 0, 9]), 9])
    _offer_start(eng, oracle, start)
    assert eng.local.walk()
    # the walk's best boundary design is (2, 3) at the largest k_t; the slice's optimum
    # sits two L steps inside it, the landscape's optimum
    optimum = _inside_peak_optimum(table, edge)
    assert (tuple(int(v) for v in eng.best.idx) == optimum) is climb


@pytest.mark.parametrize('steps', [0, 1, 2, 3])
def test_a_blocked_target_near_its_boundary_keeps_the_survey(steps):
    table, edge = _inside_peak_table(_space())
    # the start: slice (0, 0)'s line optimum at k_t 6, two L steps inside the boundary
    # (g 34), strictly better than every axis neighbour; the k_t + 1 neighbour and the
    # next bore's are infeasible: a constraint is near, though the target is inside the plane
    start = np.array([0, 0, int(edge[0, 0, 0, 6]) - 2, 6])
    assert tuple(start) == (0, 0, 32, 6) and edge[0, 0, 0, 7] < start[2]
    oracle = orc.CountingOracle(table)
    eng = _engine(oracle, slice_survey=1, cross_lines=False,
                  survey_blocked_steps=steps)
    _offer_start(eng, oracle, start)
    assert eng.local.walk()
    optimum = _inside_peak_optimum(table, edge)
    # the boundary (g 34) is two steps away: with survey_blocked_steps >= 2 the survey
    # runs from it, finds basin (2, 3), and its walk's line climb the optimum; otherwise
    # the survey is left for a polish that ends here to give up (slice_interior_edge)
    blocked = steps >= 2
    assert eng.local.surveyed is blocked
    assert (tuple(int(v) for v in eng.best.idx) == optimum) is blocked
    assert (eng.local.inside_at is None) is blocked


def test_a_target_inside_the_plane_with_no_infeasible_neighbour_gives_the_survey_up():
    table, _ = _inside_peak_table(_space())
    # a line optimum of slice (2, 3) whose axis neighbours are all feasible and worse
    start = np.array([2, 3, 15, 5])
    near = start[None, :] + np.concatenate([np.eye(4, dtype=int), -np.eye(4, dtype=int)])
    near = near[np.all((near >= 0) & (near < SHAPE), axis=1)]
    flat = table.space.flat(np.concatenate([start[None, :], near]))
    assert (table.violation[flat] <= 0).all()
    assert (table.objective[flat[1:]] < table.objective[flat[0]]).all()
    oracle = orc.CountingOracle(table)
    eng = _engine(oracle, slice_survey=1, cross_lines=False, survey_blocked_steps=81)
    _offer_start(eng, oracle, start)
    assert eng.local.walk()
    assert not eng.local.surveyed
    assert eng.local.inside_at == int(flat[0])
    assert tuple(int(v) for v in eng.best.idx) == tuple(start)


def _trace_then_walk(table, start, **overrides):
    """Trace from start, then walk (the polish's order); (trace evaluations, best)."""
    oracle = orc.CountingOracle(table)
    eng = _engine(oracle, **overrides)
    _offer_start(eng, oracle, start)
    n0 = oracle.n_evaluations
    assert eng.local.trace()
    n_trace = oracle.n_evaluations - n0
    assert eng.local.walk()
    return n_trace, eng.best.obj


def test_a_trace_that_leaves_the_plane_to_the_walk_costs_less_and_finds_as_much(table):
    start = _slice_best(table, (0, 0))
    flat = int(table.space.flat(start[None, :])[0])
    up = start.copy()
    up[2] += 1
    assert table.violation[int(table.space.flat(up[None, :])[0])] > 0   # L is blocked
    assert table.violation[flat] <= 0
    full, best_full = _trace_then_walk(table, start)
    left, best_left = _trace_then_walk(table, start, trace_leaves_plane=True)
    assert left < full
    assert best_left == best_full == table.true_optimum()[1]


def test_a_trace_with_an_unblocked_long_dimension_keeps_the_plane(table):
    # a feasible design inside L (its g + 1 neighbour feasible) is traced in full: the walk
    # would not walk its plane
    start = _slice_best(table, (0, 0))
    start[2] -= 3
    up = start.copy()
    up[2] += 1
    assert table.violation[int(table.space.flat(up[None, :])[0])] <= 0
    full, best_full = _trace_then_walk(table, start)
    left, best_left = _trace_then_walk(table, start, trace_leaves_plane=True)
    assert full > 2 * len(SHAPE)           # it traced (more than its axis neighbours)
    assert (left, best_left) == (full, best_full)


def _walks_and_surveys(eng, watched):
    """Record the slice walks and surveys in order: (name, args, watched design evaluated)."""
    calls = []
    for name in ('_walk_slice', '_survey_slices'):
        method = getattr(eng.local, name)

        def recorded(*args, _method=method, _name=name, **kwargs):
            calls.append((_name, args, bool(eng.cached(watched[None, :])[0])))
            return _method(*args, **kwargs)
        setattr(eng.local, name, recorded)
    return calls


@pytest.mark.parametrize('walk_target', [False, True])
def test_the_survey_walks_the_target_slice_first_with_survey_walks_target(table, walk_target):
    """``survey_walks_target``: the target's slice is walked before the survey probes.

    The target: slice (0, 0)'s boundary design at k_t's first candidate, far along the
    staircase from the slice's best.  The survey then probes from that design as before.
    """
    feasible = (table.violation <= 0).reshape(SHAPE)
    start = np.array([0, 0, int(np.flatnonzero(feasible[0, 0, :, 0]).max()), 0])
    slice_best = _slice_best(table, (0, 0))
    oracle = orc.CountingOracle(table)
    eng = _engine(oracle, slice_survey=1, survey_walks_target=walk_target)
    calls = _walks_and_surveys(eng, slice_best)
    _offer_start(eng, oracle, start)
    assert eng.local.walk()
    names = [name for name, _, _ in calls]
    survey = names.index('_survey_slices')
    # the slice's best boundary design is evaluated before the survey only with the option
    assert calls[survey][2] is walk_target
    if walk_target:
        assert survey == 1 and tuple(calls[0][1][0][:2]) == (0, 0)
        np.testing.assert_array_equal(calls[survey][1][2], start)   # probes from start
    else:
        assert survey == 0 and calls[survey][1][2] is None            # from the target


def _preferred_kt_table(space, ahead=3):
    """Each slice's best sits at its own k_t; the probe at the target's k_t misranks one.

    Feasible while (g + 1) * (k + 1) * scale <= 100 (the staircase of this file); the
    objective grows along g towards that boundary and falls with the distance of k_t from
    the slice's preferred candidate. ``ahead`` slices of (0, 1), (0, 2), (1, 0), (1, 1)
    prefer the target's k_t (9) and are a little worse than slice (2, 3), which prefers
    k_t 2: the survey's probes at k_t 9 rank (2, 3) behind those ``ahead`` (the shape of the
    low-load twins' misses, thirty-first and thirty-second rounds in docs/optimizer-rounds.md).
    """
    b, d, g, k = np.meshgrid(*[np.arange(n) for n in SHAPE], indexing='ij')
    coupling = (g + 1.0) * (k + 1.0) * SCALE[b, d] * 0.4
    bonus = np.full(SHAPE[:2], -2e-4)
    preferred = np.full(SHAPE[:2], 9)
    bonus[0, 0] = 0.0
    for s, v in list(zip(((0, 1), (0, 2), (1, 0), (1, 1)),
                         (3.0e-5, 2.9e-5, 2.8e-5, 2.7e-5)))[:ahead]:
        bonus[s] = v
    bonus[2, 3], preferred[2, 3] = 4.0e-5, 2
    objective = (0.5 + bonus[b, d] + 1e-7 * g
                 - 1e-6 * (k - preferred[b, d]) ** 2)
    violation = np.maximum(0.0, coupling / BOUND - 1.0)
    return orc.TableOracle(space, objective.ravel(), violation.ravel(),
                           np.ones(objective.size, bool))


def _boundary_probe(table, slice_index, k):
    """Objective of the last feasible g of a slice's line at k_t index k."""
    obj = table.objective.reshape(SHAPE)[slice_index][:, k]
    feasible = (table.violation <= 0).reshape(SHAPE)[slice_index][:, k]
    return float(obj[np.flatnonzero(feasible).max()]) if feasible.any() else -np.inf


@pytest.mark.parametrize('walks, ahead', [(3, 3), (4, 3), (4, 4), (5, 4)])
def test_a_survey_slice_is_walked_only_within_slice_survey(walks, ahead):
    """The optimum's slice, probed behind ``ahead`` others, is reached with more walks."""
    table = _preferred_kt_table(_space(), ahead)
    k_opt, best, viol = table.true_optimum()
    assert viol == 0 and np.unravel_index(k_opt, SHAPE)[:2] == (2, 3)
    # the premise: at the target's k_t the optimum's slice is the (ahead + 1)-th best probe
    probes = {s: _boundary_probe(table, s, 9) for s in np.ndindex(SHAPE[:2]) if s != (0, 0)}
    ranked = sorted(probes, key=lambda s: -probes[s])
    assert ranked.index((2, 3)) == ahead, ranked[:6]
    oracle = orc.CountingOracle(table)
    eng = _engine(oracle, slice_survey=walks)
    feasible = (table.violation <= 0).reshape(SHAPE)
    start = np.array([0, 0, int(np.flatnonzero(feasible[0, 0, :, 9]).max()), 9])
    _offer_start(eng, oracle, start)
    assert eng.local.walk()
    assert (eng.best.obj == best) is (walks > ahead)


def test_recommended_walks_five_survey_slices():
    assert P.VARIANTS['recommended'].slice_survey == 5
    assert P.VARIANTS['recommended-v23'].slice_survey == 4
    assert P.VARIANTS['recommended-v24'].slice_survey == 5
