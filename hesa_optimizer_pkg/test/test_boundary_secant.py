"""The boundary search along one line, with and without secant steps on the violation's size.

``local.boundary_search`` finds the last feasible index from a start along a direction.
With ``violation`` it steps by the secant through the last two infeasible indices; the
answer must not change where feasibility is monotone, it must cost fewer evaluations where
the constraint is smooth, and where the secant has nothing to go on (an invalid design's
infinite violation, a violation that does not fall) it must fall back to the plain search.
"""

from hesa_optimizer_pkg.core import pso as P
from hesa_optimizer_pkg.core.local import boundary_search
import numpy as np
import pytest


def _search(v, t0, d, secant):
    """(answer, evaluations) of a boundary search on the violations v."""
    asked = set()

    def feas(t):
        asked.add(t)
        return True, bool(v[t] <= 0)
    ok, q = boundary_search(t0, d, len(v), feas, (lambda t: float(v[t])) if secant else None)
    assert ok
    return q, len(asked)


def _convex_lines(n_lines, seed):
    """Lines of a smooth constraint: violation max(0, a x^p - c), growing along d."""
    rng = np.random.default_rng(seed)
    for _ in range(n_lines):
        n = int(rng.integers(2, 90))
        d = int(rng.choice([1, -1]))
        x = np.arange(n, dtype=float) if d == 1 else np.arange(n, dtype=float)[::-1]
        v = np.maximum(rng.uniform(1e-3, 0.1) * x ** rng.uniform(1.0, 2.5)
                       - rng.uniform(-1.0, 3.0), 0.0)
        yield v, int(rng.integers(0, n)), d


def _last_feasible(v, t0, d):
    """Return the answer on a monotone line: the last feasible index (None: there is none)."""
    feasible = np.flatnonzero(v <= 0)
    if not len(feasible):
        return None
    return int(feasible.max() if d == 1 else feasible.min())


def test_on_monotone_lines_the_secant_gives_the_same_answer_for_a_fifth_fewer_evaluations():
    plain = secant = 0
    for v, t0, d in _convex_lines(3000, seed=7):
        q_plain, n_plain = _search(v, t0, d, secant=False)
        q_secant, n_secant = _search(v, t0, d, secant=True)
        assert q_plain == q_secant == _last_feasible(v, t0, d)
        plain, secant = plain + n_plain, secant + n_secant
    assert secant < 0.85 * plain


def test_a_line_without_a_feasible_design_is_left_after_three_evaluations():
    v = np.linspace(0.5, 2.0, 81)             # infeasible everywhere, growing with the index
    assert _search(v, 60, 1, secant=False) == (None, 7)     # 60, 59, 57, 53, 45, 29, 0
    assert _search(v, 60, 1, secant=True) == (None, 3)      # 60, 59, then the secant: 0


@pytest.mark.parametrize('v', [
    np.r_[np.zeros(30), np.full(51, np.inf)],                 # invalid beyond the boundary
    np.r_[np.zeros(30), np.full(51, 0.4)],                    # a flat violation
    np.r_[np.zeros(30), np.linspace(0.9, 0.1, 51)],           # falling the wrong way
])
def test_without_a_falling_finite_violation_the_search_is_the_plain_one(v):
    for t0 in (5, 29, 30, 60, 80):
        assert _search(v, t0, 1, secant=True) == _search(v, t0, 1, secant=False)
        assert _search(v, t0, 1, secant=True)[0] == 29


def test_on_a_non_monotone_line_the_answer_is_still_a_feasible_index_beside_an_infeasible_one():
    rng = np.random.default_rng(3)
    for _ in range(2000):
        n = int(rng.integers(3, 60))
        v = np.where(rng.random(n) < 0.5, 0.0, rng.uniform(0.01, 2.0, n))
        t0, d = int(rng.integers(0, n)), int(rng.choice([1, -1]))
        q, _ = _search(v, t0, d, secant=True)
        if q is None:
            continue
        assert v[q] <= 0
        beyond = q + d
        assert not 0 <= beyond < n or v[beyond] > 0


def test_the_option_is_off_by_default_and_only_in_recommended_v22_and_later():
    assert not P.SwarmConfig().boundary_secant
    assert [v for v in P.VARIANTS if P.VARIANTS[v].boundary_secant] == [
        'recommended-v22', 'recommended-v23', 'recommended-v24', 'recommended-v25',
        'recommended-v26', 'recommended']
