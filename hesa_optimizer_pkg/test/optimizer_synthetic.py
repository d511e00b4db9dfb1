"""Synthetic problems for the optimizer tests (no twin needed)."""

from concurrent.futures import ProcessPoolExecutor
import multiprocessing
import os

from hesa_optimizer_pkg.core import oracle as orc
from hesa_optimizer_pkg.core import pso as P
from hesa_optimizer_pkg.core.space import LearningSpace, study_space, VARIABLES
import numpy as np


SYNTH_CYCLES = {
    'C1': (0.020, 0.5), 'C2': (0.020, 1.5), 'C3': (0.020, 2.0),
    'C4': (0.050, 0.5), 'C5': (0.010, 5.0), 'C6': (0.002, 10.0),
}


def small_space():
    """Build a 5 x 6 x 7 x 4 = 840-design space with unequal spacing."""
    return LearningSpace(
        candidates=(np.array([25.0, 32.0, 40.0, 50.0, 63.0]) * 1e-3,
                    np.array([8.0, 10.0, 12.5, 14.0, 16.0, 18.0]) * 1e-6,
                    np.linspace(2.0, 8.0, 7),
                    np.array([0.16, 0.18, 0.20, 0.22])),
        box=((25e-3, 63e-3), (8e-6, 18e-6), (2.0, 8.0), (0.16, 0.22)),
        names=VARIABLES)


class SyntheticEvaluator:
    """Closed-form stand-in for the twin: a cycle-dependent optimum and a c_pk bound."""

    damping_bound = 2.4e4

    def __init__(self, space=None):
        self.space = space if space is not None else study_space()
        self.calls = []            # (n_designs, cycles) of every call

    def _unit(self, values):
        return (np.asarray(values, float) - self.space.box_lower) / (
            self.space.box_upper - self.space.box_lower)

    def evaluate_values(self, values, cycles):
        values = np.atleast_2d(np.asarray(values, float))
        cyc = orc.cycles_array(cycles)
        self.calls.append((values.shape[0], [tuple(c) for c in cyc]))
        z = self._unit(values)[:, None, :]                     # (N, 1, 4)
        a = cyc[None, :, 0] / 0.05
        f = cyc[None, :, 1] / 10.0
        target = np.stack([0.2 + 0.5 * a, 0.3 + 0.4 * f, 0.8 - 0.3 * a, 0.6 + 0.2 * f], -1)
        eta = 0.65 - 0.4 * ((z - target) ** 2).sum(-1)
        c_pk = 2.4e4 * (0.7 + z[..., 2] + 0.5 * z[..., 0] - 0.6 * target[..., 2])
        valid = np.broadcast_to(~((z[..., 0] > 0.95) & (z[..., 1] < 0.05)), eta.shape)
        feasible = valid & (c_pk <= 2.4e4)
        shape = eta.shape
        return {
            'eta_r': np.where(valid, eta, 0.0), 'eta_load': np.where(valid, 0.8 * eta, 0.0),
            'e_mech_j': np.ones(shape), 'e_ele_j': eta, 'e_load_j': 0.8 * eta,
            'p_mech_mean_w': np.ones(shape), 'p_ele_mean_w': eta, 'p_load_mean_w': 0.8 * eta,
            'c_pk_ns_per_m': np.where(valid, c_pk, 0.0),
            'c_eq_ns_per_m': np.where(valid, 0.7 * c_pk, 0.0),
            'peak_force_n': np.where(valid, c_pk * 0.1, 0.0),
            'feasible': feasible, 'valid': valid, 'reason': np.where(valid, 0, 2),
        }

    def force_displacement(self, values, cycle, samples=200):
        a, f = orc.cycles_array([cycle])[0]
        t = np.linspace(0.0, 1.0 / f, samples, endpoint=False)
        z = a * np.sin(2 * np.pi * f * t)
        c = self.evaluate_values(np.atleast_2d(values), [(a, f)])['c_pk_ns_per_m'][0, 0]
        self.calls.pop()
        return z, c * a * 2 * np.pi * f * np.cos(2 * np.pi * f * t)


_WORKERS = None


def _workers():
    """Worker processes for the seeded runs: one per core, at most two, started once."""
    global _WORKERS
    if _WORKERS is None:
        n = min(2, os.cpu_count() or 1)
        # spawned: nothing of the test process (its threads, its locks) is copied into them
        _WORKERS = ProcessPoolExecutor(n, mp_context=multiprocessing.get_context('spawn')) \
            if n > 1 else False
    return _WORKERS


def _count_hits(table, variant, seeds, budget, overrides):
    k_opt, _ = table.optimum(0)
    hits = 0
    for seed in seeds:
        oracle = orc.CountingOracle(table.oracle(0), budget=budget)
        P.hi_pso(oracle, variant=variant, seed=seed, **overrides)
        hits += oracle.best_at(budget).key == k_opt
    return hits


def hits_at_budget(table, variant, seeds=range(10), budget=826, **overrides):
    """
    Count the seeded Hi-PSO runs whose best design at ``budget`` is column 0's optimum.

    Each run depends on its seed only, so the seeds are split between the worker processes
    (the count is the same as one process's).
    """
    seeds = list(seeds)
    workers = _workers()
    if not workers or len(seeds) < 2:
        return _count_hits(table, variant, seeds, budget, overrides)
    halves = [seeds[0::2], seeds[1::2]]
    return sum(workers.map(_count_hits, [table] * 2, [variant] * 2, halves, [budget] * 2,
                           [overrides] * 2))
