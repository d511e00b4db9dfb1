"""Result objects of the optimizer core (shaped like scipy's OptimizeResult).

* :class:`StopReason` -- why a run ended (an Enum, like nav2's ``TaskResult``); its values
  are the strings earlier results and memory pools stored ('budget', 'converged'...).
* :class:`OptimizationResult` -- one optimizer run: ``success``, ``message``,
  ``stop_reason``, the best design and one name per quantity (``best_objective``, the
  value of ``objective``; there is no second name for it).
* :class:`KFoldTest`, :class:`KFoldGroup`, :class:`KFoldChoice` -- typed views of the
  memory pool's groups and global choice (the pool's JSON format is unchanged:
  ``KFoldGroup.from_pool`` / ``to_pool`` convert); :class:`KFoldResult` holds them.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
import enum
from pathlib import Path
from typing import Dict, List, Optional

import numpy as np
import pandas as pd

__all__ = ['IterationRecord', 'KFoldChoice', 'KFoldGroup', 'KFoldResult', 'KFoldTest',
           'OptimizationResult', 'StopReason']


class StopReason(str, enum.Enum):
    """Why a run ended; compares equal to its stored string (``StopReason.BUDGET == 'budget'``)."""

    #: the configured number of swarm iterations was made
    ITERATIONS_DONE = 'iterations'
    #: the budget of unique evaluations is spent
    BUDGET_EXHAUSTED = 'budget'
    #: the swarm asked only for designs it had seen for ``stall_iterations`` iterations
    CONVERGED = 'converged'
    #: every design of the space was evaluated: the result is the true optimum
    SPACE_SEARCHED = 'space'
    #: the progress callback asked to stop (carried by ``errors.Cancelled.result``)
    CANCELED = 'cancelled'

    def __str__(self):
        return self.value


_MESSAGES = {
    StopReason.ITERATIONS_DONE: 'the configured iterations are done',
    StopReason.BUDGET_EXHAUSTED: 'the budget of unique evaluations is spent',
    StopReason.CONVERGED: 'the swarm converged (no new design for a while)',
    StopReason.SPACE_SEARCHED: 'every design of the space was evaluated',
    StopReason.CANCELED: 'cancelled by the progress callback',
}


@dataclass
class IterationRecord:
    """One recorded iteration (swarm update, local phase, trace or restart)."""

    iteration: int
    phase: str                     # 'sample', 'swarm', 'local', 'trace', 'climb' or 'restart'
    n_evaluations: int             # unique evaluations so far
    best_objective: float          # objective of the best design so far (Deb's rule)
    best_violation: float
    best_values: List[float]       # best design so far, SI
    positions: List[List[float]]   # designs evaluated this iteration, SI


@dataclass
class OptimizationResult:
    """One optimizer run (like scipy's ``OptimizeResult``).

    ``success``: a feasible design was found (c_pk <= c+) and the run was not cancelled;
    ``message``: why it stopped and what it found, in words.
    """

    method: str
    variant: str
    best_values: np.ndarray                  # (4,) SI
    best_indices: Optional[np.ndarray]       # (4,) candidate indices (None: continuous)
    best_design: Dict[str, float]            # variables and fixed fields, SI
    best_objective: float                    # value of ``objective`` of the best design
    best_violation: float                    # relative constraint violation (0 = feasible)
    best_feasible: bool
    metrics: Dict[str, float]                # twin metrics of the best design ({} if none)
    n_evaluations: int                       # unique evaluations
    n_requests: int                          # designs asked for, repeats included
    n_iterations: int
    n_restarts: int
    stop_reason: StopReason
    history: List[IterationRecord] = field(default_factory=list)
    config: Dict[str, object] = field(default_factory=dict)
    seed: Optional[int] = None
    #: the twin metric maximized ('eta_r', 'eta_load'); None for an unnamed oracle
    objective: Optional[str] = None

    @property
    def success(self) -> bool:
        """Whether a feasible design was found by a run that was not cancelled."""
        return bool(self.best_feasible) and self.stop_reason != StopReason.CANCELED

    @property
    def message(self) -> str:
        """Why the run stopped and what it found."""
        name = self.objective or 'objective'
        if self.best_feasible:
            found = 'best feasible %s %.6f' % (name, self.best_objective)
        elif np.isfinite(self.best_violation):
            found = 'no feasible design (least violation %.3g)' % self.best_violation
        else:
            found = 'no valid design'
        return '%s after %d unique evaluations and %d iterations; %s' % (
            _MESSAGES[StopReason(self.stop_reason)], self.n_evaluations, self.n_iterations,
            found)

    def to_dict(self, history: bool = True) -> dict:
        """JSON-friendly copy."""
        out = {
            'method': self.method, 'variant': self.variant, 'objective': self.objective,
            'success': self.success, 'message': self.message,
            'best_values': [float(x) for x in self.best_values],
            'best_indices': None if self.best_indices is None
            else [int(x) for x in self.best_indices],
            'best_design': dict(self.best_design), 'best_objective': float(self.best_objective),
            'best_violation': json_float(self.best_violation),
            'best_feasible': bool(self.best_feasible), 'metrics': dict(self.metrics),
            'n_evaluations': int(self.n_evaluations), 'n_requests': int(self.n_requests),
            'n_iterations': int(self.n_iterations), 'n_restarts': int(self.n_restarts),
            'stop_reason': StopReason(self.stop_reason).value, 'config': dict(self.config),
            'seed': self.seed,
        }
        if history:
            out['history'] = [
                {**asdict(h), 'best_violation': json_float(h.best_violation)}
                for h in self.history]
        return out


def json_float(x):
    """Return a finite float, or None for inf/NaN (JSON has no infinities)."""
    x = float(x)
    return x if np.isfinite(x) else None


# ----------------------------------------------------------------------------
# k-fold
# ----------------------------------------------------------------------------
@dataclass
class KFoldTest:
    """The design of one group tested on one cycle (all twin metrics, the loop)."""

    cycle: str
    role: str                                # 'learning' or 'testing'
    amplitude_m: float
    frequency_hz: float
    metrics: Dict[str, object]               # eta_r, eta_load, energies, c_pk, ... reason
    z_m: Optional[List[float]] = None        # force-displacement loop (None: not stored)
    force_n: Optional[List[float]] = None

    @property
    def feasible(self) -> bool:
        return bool(self.metrics.get('feasible'))

    @property
    def valid(self) -> bool:
        return bool(self.metrics.get('valid'))

    @classmethod
    def from_pool(cls, entry: dict) -> 'KFoldTest':
        """Build from one ``tests`` entry of a memory pool."""
        loop = entry.get('force_displacement') or {}
        skip = ('cycle', 'role', 'amplitude_m', 'frequency_hz', 'force_displacement')
        return cls(cycle=entry['cycle'], role=entry['role'],
                   amplitude_m=float(entry['amplitude_m']),
                   frequency_hz=float(entry['frequency_hz']),
                   metrics={k: v for k, v in entry.items() if k not in skip},
                   z_m=loop.get('z_m'), force_n=loop.get('force_n'))

    def to_pool(self) -> dict:
        """Return the ``tests`` entry of the memory pool (its stored format)."""
        out = {'cycle': self.cycle, 'role': self.role, 'amplitude_m': self.amplitude_m,
               'frequency_hz': self.frequency_hz, **self.metrics}
        if self.z_m is not None:
            out['force_displacement'] = {'z_m': list(self.z_m), 'force_n': list(self.force_n)}
        return out


@dataclass
class KFoldGroup:
    """One k-fold group: the design learned on its cycle and its tests on every cycle."""

    group: str
    index: int
    learning_cycle: str
    seed_spawn_key: List[int]
    design: Dict[str, float]                 # every design field, SI
    design_catalogue_units: Dict[str, float]  # D mm, D_m cc/rev, n_g, k_t
    values: List[float]                      # the 4 variables, SI
    indices: List[int]
    learning_objective: float                # objective on the learning cycle (stored as
    learning_violation: Optional[float]      # 'learning_eta_r' in the pool, whatever the
    learning_feasible: bool                  # objective)
    n_evaluations: int
    n_requests: int
    n_iterations: int
    stop_reason: StopReason
    history: List[dict]                      # iteration, phase, n_evaluations, best_eta_r...
    tests: List[KFoldTest]

    def test(self, cycle: str) -> KFoldTest:
        """The test of this group's design on ``cycle``."""
        for t in self.tests:
            if t.cycle == cycle:
                return t
        raise KeyError(cycle)

    @property
    def learning(self) -> KFoldTest:
        """The test on the learning cycle."""
        return self.test(self.learning_cycle)

    @property
    def objective_history(self) -> List[float]:
        """Best objective so far after every recorded iteration (0.0 where none yet)."""
        return [h.get('best_eta_r') or 0.0 for h in self.history]

    @classmethod
    def from_pool(cls, g: dict) -> 'KFoldGroup':
        """Build from one ``groups`` entry of a memory pool."""
        return cls(group=g['group'], index=int(g['index']), learning_cycle=g['learning_cycle'],
                   seed_spawn_key=list(g['seed_spawn_key']), design=dict(g['design']),
                   design_catalogue_units=dict(g['design_catalogue_units']),
                   values=list(g['values']), indices=list(g['indices']),
                   learning_objective=g['learning_eta_r'],
                   learning_violation=g['learning_violation'],
                   learning_feasible=bool(g['learning_feasible']),
                   n_evaluations=int(g['n_evaluations']), n_requests=int(g['n_requests']),
                   n_iterations=int(g['n_iterations']),
                   stop_reason=StopReason(g['stop_reason']), history=list(g['history']),
                   tests=[KFoldTest.from_pool(t) for t in g['tests']])

    def to_pool(self) -> dict:
        """Return the ``groups`` entry of the memory pool (its stored format)."""
        return {
            'group': self.group, 'index': self.index, 'learning_cycle': self.learning_cycle,
            'seed_spawn_key': list(self.seed_spawn_key), 'design': dict(self.design),
            'design_catalogue_units': dict(self.design_catalogue_units),
            'values': list(self.values), 'indices': list(self.indices),
            'learning_eta_r': self.learning_objective,
            'learning_violation': self.learning_violation,
            'learning_feasible': self.learning_feasible,
            'n_evaluations': self.n_evaluations, 'n_requests': self.n_requests,
            'n_iterations': self.n_iterations,
            'stop_reason': StopReason(self.stop_reason).value, 'history': list(self.history),
            'tests': [t.to_pool() for t in self.tests],
        }


@dataclass
class KFoldChoice:
    """The global design chosen among the groups (rule in ``kfold.GLOBAL_CHOICE_RULE``)."""

    group: str
    design: Dict[str, float]
    design_catalogue_units: Dict[str, float]
    objective: str                           # the objective the statistics are of
    testing_mean: float                      # mean objective over the testing cycles
    testing_std: float                       # their standard deviation (ddof 1)
    all_mean: float                          # mean objective over every cycle
    n_feasible_cycles: int
    damping_bound_ns_per_m: float
    rule: str

    def to_pool(self) -> dict:
        """Return the pool's ``summary.choice`` entry (eta_r keys kept for eta_r runs)."""
        out = {'group': self.group, 'design': dict(self.design),
               'design_catalogue_units': dict(self.design_catalogue_units),
               'objective': self.objective,
               'testing_mean_%s' % self.objective: self.testing_mean,
               'testing_std_%s' % self.objective: self.testing_std,
               'all_mean_%s' % self.objective: self.all_mean,
               'n_feasible_cycles': self.n_feasible_cycles,
               'damping_bound_ns_per_m': self.damping_bound_ns_per_m, 'rule': self.rule}
        return out


@dataclass
class KFoldResult:
    """A k-fold run: typed groups, cross-test tables, statistics and the global choice."""

    groups: List[KFoldGroup]                 # in cycle order
    path: Optional[Path]                     # where the pool is stored (None: not persisted)
    computed_groups: List[str]               # groups learned by this call (others resumed)
    cross_test: pd.DataFrame                 # eta_r, rows: learner group, columns: test cycle
    cross_test_c_pk: pd.DataFrame            # c_pk, same shape
    statistics: pd.DataFrame                 # one row per group (Table VI shape)
    choice: KFoldChoice
    objective: str = 'eta_r'
    #: the cross-test matrix of the objective (equal to ``cross_test`` for eta_r)
    cross_test_objective: Optional[pd.DataFrame] = None
    #: the exhaustive robust optima over the run's cycles, from the sweep of the same
    #: parameters (data_dir('sweeps', '<fingerprint>.parquet')); None when no sweep exists
    robust_optimum: Optional[Dict[str, object]] = None
    #: the memory pool as stored (plain JSON data)
    pool: dict = field(default_factory=dict, repr=False)

    @property
    def success(self) -> bool:
        """Whether every group was learned and the chosen design is feasible on every cycle."""
        return len(self.groups) == len(self.cross_test.columns) and \
            self.choice.n_feasible_cycles == len(self.cross_test.columns)

    @property
    def message(self) -> str:
        """What the run chose, in words."""
        n = len(self.cross_test.columns)
        return ('%d groups (%d learned by this call); chose %s: testing mean %s %.6f, '
                'feasible on %d of %d cycles' % (
                    len(self.groups), len(self.computed_groups), self.choice.group,
                    self.objective, self.choice.testing_mean, self.choice.n_feasible_cycles,
                    n))
