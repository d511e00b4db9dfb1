"""The ratio ridge: where only n_g / D_m matters, every k_t's ratio line is climbed.

In the twin's study preset the motor and the gearbox enter through n_g / D_m alone, so a
landscape is a function of (bore, ratio, k_t). Its top can be a ridge across k_t that is
flat to a few 1e-6: which catalogue design is best depends on how near each k_t's best ratio
falls to a catalogue ratio, and axis climbs end on another k_t's. Scratch twins of that kind
(tx43-tx50: a minimum gas fraction of 0.2-0.3, 9-13 Ohm, study preset) were missed in six
columns (tx48 C5 in all 10 runs, 3.1e-6 and 5.5e-6 below); docs/optimizer-rounds.md, thirty-fifth
round.  ``ratio_ridge`` checks the assumption on an equal-ratio pair and, if it holds, climbs
each k_t's line of distinct ratios (into the feasible set first) from the polished target.
"""

from hesa_optimizer_pkg.core import landscapes as LS
from hesa_optimizer_pkg.core import oracle as orc
from hesa_optimizer_pkg.core import pso as P
from hesa_optimizer_pkg.core.space import study_space
import numpy as np
import pytest
from test_basin_climbs import _engine


def _ridge_table(space, d_m_term=0.0, invalid_above=None):
    """Objective of (bore, n_g / D_m, k_t): a ridge whose best ratio moves with k_t.

    Ratios above r_max(k_t) are invalid (no model result, as an accumulator out of gas);
    ``d_m_term`` adds a dependence on D_m itself (equal ratios then answer differently).
    """
    b, d, g, k = np.meshgrid(*[np.arange(n) for n in space.shape], indexing='ij')
    d_m = space.candidates[1][d]
    n_g = space.candidates[2][g]
    ratio = n_g / (d_m * 1e6)                       # rev per cc, 0.06 .. 1.25
    best_ratio = 0.3137 * (1.0 + 0.0413 * k)          # no catalogue ratio hits it exactly
    objective = (0.75 - 1e-3 * b - 0.02 * np.log(ratio / best_ratio) ** 2
                 + d_m_term * d_m * 1e6)
    valid = ratio <= 1.02 * best_ratio
    if invalid_above is not None:                  # n_g / D_m in SI, rev per m^3
        valid &= n_g / d_m < invalid_above
    objective = np.where(valid, objective, 0.0)
    table = orc.TableOracle(space, objective.ravel(), np.zeros(objective.size), valid.ravel())
    return table, objective


def _optimum(objective):
    return np.unravel_index(int(np.argmax(objective)), objective.shape)


def _engine_at(table, start, **overrides):
    """Return an engine whose target is the feasible design ``start`` (evaluated)."""
    oracle = orc.CountingOracle(table)
    engine = _engine(oracle, ratio_ridge=True, **overrides)
    obj, viol, _, evaluated = engine.evaluate(np.array([start]))
    assert evaluated[0] and viol[0] <= 0
    engine.offer(obj[0], viol[0], engine.coords.position_of(np.array(start)), np.array(start))
    return engine


def test_the_ridge_climb_finds_the_best_aligned_k_t():
    space = study_space()
    table, objective = _ridge_table(space)
    opt = _optimum(objective)
    # start on the ridge at another k_t, at that k_t's best design of its D_m line
    k0 = (opt[3] + 9) % space.shape[3]
    line = objective[0, 3, :, k0]
    start = (0, 3, int(np.argmax(line)), k0)
    assert objective[start] < objective[opt]
    engine = _engine_at(table, start)
    assert engine.local.ratio_ridge()
    assert engine.local.ratio_only is True
    assert tuple(engine.best.idx) == tuple(int(i) for i in opt)
    # every k_t's line, a few evaluations each: far less than the 13,770 designs of bore 0
    assert engine.n_unique() <= 20 * space.shape[3]
    # once per bore: from the new target (the optimum) asking again costs nothing
    before = engine.n_unique()
    assert engine.local.ratio_ridge() and engine.n_unique() == before


def test_equal_ratios_that_answer_differently_drop_the_ridge_for_the_run():
    """The gear-motor preset's kind: the Wilson terms depend on D_m itself."""
    space = study_space()
    table, objective = _ridge_table(space, d_m_term=1e-4)
    engine = _engine_at(table, (0, 3, 20, 4))
    assert engine.local.ratio_ridge()
    assert engine.local.ratio_only is False
    assert engine.n_unique() <= 1 + 2 * engine.local.RATIO_CHECK_PAIRS
    before = engine.n_unique()
    engine.local.ridge_done.clear()                  # even for another target: nothing more
    assert engine.local.ratio_ridge() and engine.n_unique() == before


def test_a_pair_without_model_results_decides_nothing():
    """Both designs of the nearest equal-ratio pair invalid: the next pair decides."""
    space = study_space()
    local = _engine(orc.CountingOracle(_ridge_table(space)[0])).local
    for n in range(space.shape[2]):      # a center whose nearest pair lies above a threshold
        center = np.array((0, 3, n, 4))
        pairs = list(local._ratio_pairs(center))[:3]
        ratio = [space.candidates[2][a[2]] / space.candidates[1][a[1]] for a, _ in pairs]
        if len(pairs) == 3 and ratio[0] > max(ratio[1:]):
            threshold = 0.5 * (ratio[0] + max(ratio[1:]))
            break
    else:
        pytest.fail('no center whose nearest equal-ratio pair has the highest ratio')
    table, _ = _ridge_table(space, invalid_above=threshold)
    engine = _engine(orc.CountingOracle(table), ratio_ridge=True)
    valid = [bool(table.valid[space.flat(np.array(p))].any()) for p in pairs]
    assert valid[0] is False and any(valid[1:])
    assert engine.local._check_ratio_only(center) is True
    # a neighbourhood without any model result: no decision, the ridge is dropped
    nothing, _ = _ridge_table(space, invalid_above=1.0)
    engine = _engine(orc.CountingOracle(nothing), ratio_ridge=True)
    assert engine.local._check_ratio_only(center) is False
    assert engine.n_unique() <= 2 * engine.local.RATIO_CHECK_PAIRS


def test_a_synthetic_landscape_is_not_a_ratio_landscape():
    table = LS.synthetic_table('multimodal', [46])
    oracle = orc.CountingOracle(table.oracle(0))
    engine = _engine(oracle, ratio_ridge=True)
    start = np.array([2, 4, 40, 8])
    assert engine.local._check_ratio_only(start) is False
    assert engine.n_unique() == 2


def test_the_ratio_line_holds_every_distinct_ratio_once():
    space = study_space()
    engine = _engine(orc.CountingOracle(_ridge_table(space)[0]), ratio_ridge=True)
    axis_d, axis_n, rank = engine.local._ratio_line()
    ratios = space.candidates[2][axis_n] / space.candidates[1][axis_d]
    assert np.all(np.diff(ratios) > 0)
    all_ratios = space.candidates[2][None, :] / space.candidates[1][:, None]
    np.testing.assert_allclose(ratios[rank], all_ratios, rtol=1e-9)
    assert rank.max() + 1 == axis_d.size < all_ratios.size      # equal ratios share a rank


def test_the_option_is_off_by_default_and_only_in_recommended():
    assert not P.SwarmConfig().ratio_ridge
    assert [v for v in P.VARIANTS if P.VARIANTS[v].ratio_ridge] == ['recommended']
