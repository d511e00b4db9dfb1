"""Objective oracles: what an optimizer may ask, and what it costs.

Layers, bottom up:

* an *evaluator* computes twin metrics of designs under duty cycles
  (:class:`~.twin.TwinEvaluator` over the twin's batched evaluation; tests use
  synthetic evaluators with the same interface);
* a *base oracle* turns one duty cycle into ``(objective, violation, valid)``:
  :class:`CycleOracle` (catalogue indices), :class:`ContinuousCycleOracle`
  (any design in the box, for conventional PSO), :class:`TableOracle` (lookup in
  an exhaustive table), :class:`FunctionOracle` (synthetic problems);
* a *counting oracle* (:class:`CountingOracle`, :class:`ContinuousCountingOracle`)
  caches every answer so a repeated design costs nothing, counts unique
  evaluations, enforces a budget and records the anytime best (Deb's rule).

A batch is evaluated in one call of the base oracle.  When a batch would exceed
the budget, only its first new designs (in batch order) up to the budget are
evaluated; the rest come back unevaluated (``evaluated`` False, objective
``-inf``, violation ``inf``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Dict, List, Mapping, Optional, Protocol, Sequence, Tuple

import numpy as np

from .compare import better, relative_violation
from .errors import BudgetExhausted, Cancelled  # noqa: F401 - part of this module's API
from .space import LearningSpace
from .twin import cycles_array, METRIC_FIELDS, TwinEvaluator  # noqa: F401 - re-exported


class Evaluator(Protocol):
    """Twin metrics of designs (N, 4 variable values, SI) under cycles (M, 2)."""

    space: LearningSpace
    damping_bound: float

    def evaluate_values(self, values: np.ndarray, cycles: np.ndarray) -> Dict[str, np.ndarray]:
        """Return ``METRIC_FIELDS`` as (N, M) arrays."""

    def force_displacement(self, values: np.ndarray, cycle: Sequence[float],
                           samples: int = 200) -> Tuple[np.ndarray, np.ndarray]:
        """Steady-period displacement z (m) and damping force F_d (N)."""


def objective_from_metrics(metrics: Mapping[str, np.ndarray], bound: float,
                           column: int = 0, objective: str = 'eta_r'
                           ) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(objective, violation, valid)`` of one cycle column of evaluator metrics."""
    valid = np.asarray(metrics['valid'])[:, column].astype(bool)
    feasible = np.asarray(metrics['feasible'])[:, column].astype(bool)
    eta = np.asarray(metrics[objective], dtype=float)[:, column]
    viol = relative_violation(np.asarray(metrics['c_pk_ns_per_m'])[:, column], bound, valid)
    # the twin's feasibility flag is authoritative; keep a positive violation if it says no
    viol = np.where(feasible & valid, 0.0, np.where(valid, np.maximum(viol, 1e-12), np.inf))
    return np.where(valid, eta, 0.0), viol, valid


# ----------------------------------------------------------------------------
# base oracles
# ----------------------------------------------------------------------------
class DiscreteOracle(Protocol):
    space: LearningSpace

    def evaluate_indices(self, indices: np.ndarray) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(objective, violation, valid)`` of integer indices (N, 4)."""


class ContinuousOracle(Protocol):
    space: LearningSpace

    def evaluate_values(self, values: np.ndarray) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(objective, violation, valid)`` of designs (N, 4), SI values."""


class CycleOracle:
    """One duty cycle of an evaluator, over catalogue indices."""

    def __init__(self, evaluator: Evaluator, cycle, objective: str = 'eta_r'):
        self.evaluator = evaluator
        self.space = evaluator.space
        self.cycle = cycles_array([cycle])
        self.objective = objective

    def evaluate_indices(self, indices):
        return self.evaluate_values(self.space.values(indices))

    def evaluate_values(self, values):
        m = self.evaluator.evaluate_values(values, self.cycle)
        return objective_from_metrics(m, self.evaluator.damping_bound,
                                      objective=self.objective)

    def metrics(self, values) -> Dict[str, float]:
        m = self.evaluator.evaluate_values(np.atleast_2d(values), self.cycle)
        return {k: _scalar(v[0, 0]) for k, v in m.items()}


class ContinuousCycleOracle(CycleOracle):
    """One duty cycle of an evaluator, over any design in the box (non-catalogue)."""


class TableOracle:
    """Lookup in an exhaustive table (flat order of ``space``)."""

    def __init__(self, space: LearningSpace, objective, violation, valid):
        self.space = space
        self.objective = np.asarray(objective, dtype=float).reshape(-1)
        self.violation = np.asarray(violation, dtype=float).reshape(-1)
        self.valid = np.asarray(valid, dtype=bool).reshape(-1)
        if not (len(self.objective) == len(self.violation) == len(self.valid) == space.size):
            raise ValueError('table size must equal the size of the space')

    def evaluate_indices(self, indices):
        f = self.space.flat(indices)
        return self.objective[f], self.violation[f], self.valid[f]

    def true_optimum(self) -> Tuple[int, float, float]:
        """``(flat index, objective, violation)`` of the best design (Deb's rule)."""
        from .compare import argbest
        k = argbest(self.objective, self.violation)
        return k, float(self.objective[k]), float(self.violation[k])


class FunctionOracle:
    """Synthetic oracle: ``fn(values (N, 4)) -> (objective, violation, valid)``."""

    def __init__(self, space: LearningSpace, fn: Callable):
        self.space = space
        self.fn = fn

    def evaluate_indices(self, indices):
        return self.evaluate_values(self.space.values(indices))

    def evaluate_values(self, values):
        obj, viol, valid = self.fn(np.atleast_2d(np.asarray(values, dtype=float)))
        n = np.atleast_2d(values).shape[0]
        return (np.broadcast_to(np.asarray(obj, dtype=float), (n,)).copy(),
                np.broadcast_to(np.asarray(viol, dtype=float), (n,)).copy(),
                np.broadcast_to(np.asarray(valid, dtype=bool), (n,)).copy())


def _scalar(x):
    x = np.asarray(x).item()
    return bool(x) if isinstance(x, (bool, np.bool_)) else (int(x) if isinstance(x, int)
                                                            else float(x))


# ----------------------------------------------------------------------------
# counting oracles
# ----------------------------------------------------------------------------
@dataclass
class TracePoint:
    """The anytime best changed at the ``n_evaluations``-th unique evaluation."""

    n_evaluations: int
    objective: float
    violation: float
    key: object


class _Counting:
    """Shared bookkeeping: unique count, budget, anytime best, trace."""

    def _init_counting(self, budget: Optional[int]):
        if budget is not None and budget < 1:
            raise ValueError('budget must be at least 1 unique evaluation')
        self.budget = None if budget is None else int(budget)
        self.n_evaluations = 0          # unique designs evaluated
        self.n_requests = 0             # designs asked for, repeats included
        self.n_batches = 0              # calls of the base oracle
        self.requests_since_new = 0     # consecutive requests answered from the cache
        self.best_key = None
        self.best_objective = -np.inf
        self.best_violation = np.inf
        self.trace: List[TracePoint] = []

    @property
    def remaining(self) -> Optional[int]:
        return None if self.budget is None else self.budget - self.n_evaluations

    @property
    def exhausted(self) -> bool:
        return self.budget is not None and self.n_evaluations >= self.budget

    def evaluate_or_raise(self, designs):
        """Like ``evaluate``, raising :class:`BudgetExhausted` if any design is left out."""
        obj, viol, valid, evaluated = self.evaluate(designs)
        if not np.all(evaluated):
            raise BudgetExhausted(f'budget of {self.budget} unique evaluations spent')
        return obj, viol, valid

    def _record(self, keys: Sequence, obj: np.ndarray, viol: np.ndarray):
        """Record newly evaluated designs, in order, into the anytime best."""
        for key, o, v in zip(keys, obj, viol):
            self.n_evaluations += 1
            if self.best_key is None or better(o, v, self.best_objective, self.best_violation):
                self.best_key, self.best_objective, self.best_violation = key, float(o), float(v)
                self.trace.append(TracePoint(self.n_evaluations, float(o), float(v), key))

    def best_at(self, n_evaluations: int) -> Optional[TracePoint]:
        """Return the anytime best after the first ``n_evaluations`` unique evaluations."""
        out = None
        for point in self.trace:
            if point.n_evaluations > n_evaluations:
                break
            out = point
        return out


class CountingOracle(_Counting):
    """Caching, counting, budgeted wrapper of a :class:`DiscreteOracle`."""

    def __init__(self, base: DiscreteOracle, budget: Optional[int] = None):
        self.base = base
        self.space = base.space
        size = self.space.size
        self._seen = np.zeros(size, dtype=bool)
        self._obj = np.full(size, -np.inf)
        self._viol = np.full(size, np.inf)
        self._valid = np.zeros(size, dtype=bool)
        self._init_counting(budget)

    def is_cached(self, indices) -> np.ndarray:
        return self._seen[self.space.flat(indices)]

    def evaluated_indices(self) -> np.ndarray:
        """(N, d) indices of every design evaluated so far."""
        return self.space.unflat(np.flatnonzero(self._seen))

    def evaluated_designs(self) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(flat keys, objective, violation) of every design evaluated so far."""
        flat = np.flatnonzero(self._seen)
        return flat, self._obj[flat].copy(), self._viol[flat].copy()

    def lookup(self, indices) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(objective, violation, evaluated) of designs as held; no request is counted."""
        flat = self.space.flat(indices)
        return self._obj[flat].copy(), self._viol[flat].copy(), self._seen[flat].copy()

    def evaluate(self, indices):
        """``(objective, violation, valid, evaluated)`` of integer indices (N, 4)."""
        flat = self.space.flat(indices)
        self.n_requests += len(flat)
        new = flat[~self._seen[flat]]
        if len(new):
            _, first = np.unique(new, return_index=True)
            new = new[np.sort(first)]
            if self.budget is not None:
                new = new[:max(0, self.remaining)]
        if len(new):
            obj, viol, valid = self.base.evaluate_indices(self.space.unflat(new))
            obj = np.asarray(obj, dtype=float)
            viol = np.where(np.asarray(valid, dtype=bool), np.asarray(viol, dtype=float), np.inf)
            self._seen[new] = True
            self._obj[new], self._viol[new], self._valid[new] = obj, viol, valid
            self.n_batches += 1
            self._record([int(k) for k in new], obj, viol)
            self.requests_since_new = 0
        else:
            self.requests_since_new += len(flat)
        evaluated = self._seen[flat]
        return self._obj[flat], self._viol[flat], self._valid[flat], evaluated

    @property
    def best_indices(self) -> Optional[np.ndarray]:
        return None if self.best_key is None else self.space.unflat([self.best_key])[0]


class ContinuousCountingOracle(_Counting):
    """Caching, counting, budgeted wrapper of a :class:`ContinuousOracle`.

    The cache key is the exact float64 bytes of the design row, so only exact
    repeats (e.g. particles clipped onto the same corner of the box) are free.
    """

    def __init__(self, base: ContinuousOracle, budget: Optional[int] = None):
        self.base = base
        self.space = base.space
        self._cache: Dict[bytes, Tuple[float, float, bool]] = {}
        self._init_counting(budget)

    def evaluate(self, values):
        values = np.ascontiguousarray(np.atleast_2d(np.asarray(values, dtype=float)))
        keys = [row.tobytes() for row in values]
        self.n_requests += len(keys)
        new_rows, new_keys, pending = [], [], set()
        for i, k in enumerate(keys):
            if k not in self._cache and k not in pending:
                if self.remaining is not None and len(new_keys) >= self.remaining:
                    break
                pending.add(k)
                new_keys.append(k)
                new_rows.append(i)
        if new_keys:
            obj, viol, valid = self.base.evaluate_values(values[new_rows])
            viol = np.where(np.asarray(valid, dtype=bool), np.asarray(viol, dtype=float), np.inf)
            for k, o, v, ok in zip(new_keys, obj, viol, valid):
                self._cache[k] = (float(o), float(v), bool(ok))
            self.n_batches += 1
            self._record(new_keys, np.asarray(obj, dtype=float), viol)
            self.requests_since_new = 0
        else:
            self.requests_since_new += len(keys)
        out = [self._cache.get(k, (-np.inf, np.inf, False)) for k in keys]
        evaluated = np.array([k in self._cache for k in keys])
        obj = np.array([o[0] for o in out])
        viol = np.array([o[1] for o in out])
        valid = np.array([o[2] for o in out])
        return obj, viol, valid, evaluated

    @property
    def best_values(self) -> Optional[np.ndarray]:
        return None if self.best_key is None else np.frombuffer(self.best_key, dtype=float)


class SnappedContinuousOracle:
    """Continuous designs answered by their nearest catalogue design (documented shortcut).

    Only for the lookup-table benchmark, where non-catalogue designs have no
    table entry: conventional PSO keeps continuous positions but each is scored
    as its nearest candidate and counted on the shared discrete counting oracle.
    """

    def __init__(self, counting: CountingOracle):
        self.counting = counting
        self.space = counting.space

    def evaluate(self, values):
        return self.counting.evaluate(self.space.snap(values))

    def evaluated_values(self, values):
        """Return the designs actually scored: the nearest catalogue designs."""
        return self.space.values(self.space.snap(values))
