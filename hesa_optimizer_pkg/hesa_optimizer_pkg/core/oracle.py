"""Objective oracles: what an optimizer may ask, and what it costs.

Layers, bottom up:

* an *evaluator* computes twin metrics of designs under duty cycles
  (:class:`TwinEvaluator` over ``hesa_twin_pkg.core.batch.evaluate``; tests use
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
from .space import LearningSpace

#: Default damping bound c+ (spec section 4) when the twin's parameters lack one.
DEFAULT_DAMPING_BOUND = 2.4e4

#: Metrics of ``BatchResult`` copied into results and memory pools.
METRIC_FIELDS = (
    'eta_r', 'eta_load', 'e_mech_j', 'e_ele_j', 'e_load_j', 'p_mech_mean_w', 'p_ele_mean_w',
    'p_load_mean_w', 'c_pk_ns_per_m', 'c_eq_ns_per_m', 'peak_force_n', 'feasible', 'valid',
    'reason')


class BudgetExhausted(Exception):
    """Raised by :meth:`CountingOracle.evaluate_or_raise` once the budget is spent."""


class Cancelled(Exception):
    """Raised to abort a long run (k-fold) when its progress callback returns False."""


# ----------------------------------------------------------------------------
# evaluators
# ----------------------------------------------------------------------------
class Evaluator(Protocol):
    """Twin metrics of designs (N, 4 variable values, SI) under cycles (M, 2)."""

    space: LearningSpace
    damping_bound: float

    def evaluate_values(self, values: np.ndarray, cycles: np.ndarray) -> Dict[str, np.ndarray]:
        """Return ``METRIC_FIELDS`` as (N, M) arrays."""

    def force_displacement(self, values: np.ndarray, cycle: Sequence[float],
                           samples: int = 200) -> Tuple[np.ndarray, np.ndarray]:
        """Steady-period displacement z (m) and damping force F_d (N)."""


def cycles_array(cycles) -> np.ndarray:
    """(M, 2) array ``[amplitude_m, frequency_hz]`` of DutyCycles, pairs or a mapping."""
    if isinstance(cycles, Mapping):
        cycles = list(cycles.values())
    if isinstance(cycles, np.ndarray):
        return np.asarray(cycles, dtype=float).reshape(-1, 2)
    rows = []
    for c in cycles:
        if hasattr(c, 'amplitude_m'):
            rows.append((float(c.amplitude_m), float(c.frequency_hz)))
        else:
            a, f = c
            rows.append((float(a), float(f)))
    return np.array(rows, dtype=float).reshape(-1, 2)


def damping_bound_of(params) -> float:
    """Return the damping bound c+ of twin parameters (spec default if absent)."""
    for name in ('damping_bound_ns_per_m', 'damping_bound', 'c_plus_ns_per_m', 'c_max_ns_per_m'):
        if hasattr(params, name):
            return float(getattr(params, name))
    for name in getattr(params, '__dataclass_fields__', {}):
        if 'damping' in name and 'bound' in name:
            return float(getattr(params, name))
    return DEFAULT_DAMPING_BOUND


class TwinEvaluator:
    """Evaluator over the HESA twin (``hesa_twin_pkg.core``)."""

    def __init__(self, params=None, space: Optional[LearningSpace] = None,
                 fixed: Optional[Mapping[str, float]] = None):
        from hesa_twin_pkg.core import parameters as twin_parameters
        from .space import study_space
        self.params = params if params is not None else twin_parameters.load_parameters()
        space = space if space is not None else study_space()
        self.space = space.with_fixed(**fixed) if fixed else space
        self.damping_bound = damping_bound_of(self.params)

    def identity(self) -> dict:
        """Describe this evaluator for caches and pools: class, parameters, fixed fields."""
        import dataclasses
        params = {}
        for f in dataclasses.fields(self.params):
            v = getattr(self.params, f.name)
            params[f.name] = list(v) if isinstance(v, (tuple, list, np.ndarray)) else v
        params = {k: (float(v) if isinstance(v, (np.floating, float)) else v)
                  for k, v in params.items()}
        return {'class': 'TwinEvaluator', 'parameters': params,
                'fixed': {k: float(v) for k, v in self.space.fixed.items()}}

    def code_fingerprint(self) -> str:
        """Digest of the twin's core sources (so caches notice a changed model)."""
        import hashlib
        import pathlib
        from hesa_twin_pkg import core
        h = hashlib.sha256()
        for f in sorted(pathlib.Path(core.__file__).parent.glob('*.py')):
            h.update(f.name.encode())
            h.update(f.read_bytes())
        return h.hexdigest()[:16]

    def design_matrix(self, values: np.ndarray) -> np.ndarray:
        from hesa_twin_pkg.core import design
        values = np.atleast_2d(np.asarray(values, dtype=float))
        return design.design_matrix(self.params, n=values.shape[0],
                                    **self.space.design_columns(values))

    def evaluate_values(self, values: np.ndarray, cycles) -> Dict[str, np.ndarray]:
        from hesa_twin_pkg.core import batch
        designs = self.design_matrix(values)
        res = batch.evaluate(self.params, designs, cycles_array(cycles))
        out = {}
        for name in METRIC_FIELDS:
            arr = np.asarray(getattr(res, name))
            out[name] = arr.reshape(designs.shape[0], -1)
        return out

    def force_displacement(self, values, cycle, samples: int = 200):
        from hesa_twin_pkg.core import model
        row = self.design_matrix(values)[0]
        cyc = cycles_array([cycle])[0]
        duty = _duty_cycle(cyc)
        ts = model.simulate_periodic(self.params, row, duty)
        z = np.asarray(getattr(ts, 'z_m', None) if hasattr(ts, 'z_m') else ts.z, dtype=float)
        force = np.asarray(getattr(ts, 'f_d_n', None) if hasattr(ts, 'f_d_n') else ts.F_d,
                           dtype=float)
        if len(z) > samples:
            pick = np.linspace(0, len(z) - 1, samples).round().astype(int)
            z, force = z[pick], force[pick]
        return z, force


def _duty_cycle(cyc):
    try:
        from hesa_twin_pkg.core.catalogue import DutyCycle
        return DutyCycle(amplitude_m=float(cyc[0]), frequency_hz=float(cyc[1]))
    except ImportError:  # pragma: no cover - the twin defines it
        return (float(cyc[0]), float(cyc[1]))


def objective_from_metrics(metrics: Mapping[str, np.ndarray], bound: float,
                           column: int = 0) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(eta_r, violation, valid)`` of one cycle column of evaluator metrics."""
    valid = np.asarray(metrics['valid'])[:, column].astype(bool)
    feasible = np.asarray(metrics['feasible'])[:, column].astype(bool)
    eta = np.asarray(metrics['eta_r'], dtype=float)[:, column]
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

    def __init__(self, evaluator: Evaluator, cycle):
        self.evaluator = evaluator
        self.space = evaluator.space
        self.cycle = cycles_array([cycle])

    def evaluate_indices(self, indices):
        return self.evaluate_values(self.space.values(indices))

    def evaluate_values(self, values):
        m = self.evaluator.evaluate_values(values, self.cycle)
        return objective_from_metrics(m, self.evaluator.damping_bound)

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
