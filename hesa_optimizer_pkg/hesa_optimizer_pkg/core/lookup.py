"""Exhaustive lookup table of the learning space (every design under every cycle).

Computed once through the evaluator (batched, in chunks, with a progress bar)
and cached as a compressed ``.npz`` whose name carries a digest of the
evaluator identity (twin parameters, fixed fields), the space and the cycles,
so a changed model never reuses a stale table.  Rows follow the flat order of
:class:`~.space.LearningSpace`; columns the cycles.
"""

from __future__ import annotations

from dataclasses import dataclass
import hashlib
import json
import os
from pathlib import Path
from typing import Dict, List, Mapping, Optional

import numpy as np

from .compare import argbest
from .oracle import cycles_array, objective_from_metrics, TableOracle
from .twin import atomic_output, study_cycles

#: Metrics kept in the table.
TABLE_METRICS = ('eta_r', 'eta_load', 'c_pk_ns_per_m', 'c_eq_ns_per_m', 'peak_force_n',
                 'feasible', 'valid', 'reason')


def default_cache_dir() -> Path:
    base = os.environ.get('HESA_CACHE_DIR') or os.path.join(
        os.environ.get('XDG_CACHE_HOME') or os.path.expanduser('~/.cache'), 'hesa')
    return Path(base)


@dataclass
class LookupTable:
    space: object
    cycle_names: List[str]
    cycles: np.ndarray                 # (M, 2)
    damping_bound: float
    metrics: Dict[str, np.ndarray]     # (size, M)

    def objective(self, m: int):
        """``(eta_r, violation, valid)`` columns of cycle ``m`` (Deb's rule inputs)."""
        sub = {k: v[:, m:m + 1] for k, v in self.metrics.items()}
        return objective_from_metrics(sub, self.damping_bound)

    def oracle(self, m: int) -> TableOracle:
        obj, viol, valid = self.objective(m)
        return TableOracle(self.space, obj, viol, valid)

    def optimum(self, m: int):
        """``(flat index, eta_r)`` of the true feasible optimum of cycle ``m``."""
        obj, viol, _ = self.objective(m)
        k = argbest(obj, viol)
        return k, float(obj[k])

    def robust_optima(self) -> dict:
        """Best mean and best worst-case eta_r over all cycles, among designs feasible on all."""
        ok = np.all(self.metrics['feasible'].astype(bool) & self.metrics['valid'].astype(bool),
                    axis=1)
        eta = self.metrics['eta_r']
        mean = np.where(ok, eta.mean(axis=1), -np.inf)
        worst = np.where(ok, eta.min(axis=1), -np.inf)
        out = {'n_feasible_on_all': int(ok.sum())}
        for label, score in (('best_mean', mean), ('best_worst_case', worst)):
            k = int(np.argmax(score))
            out[label] = {'flat': k, 'indices': [int(i) for i in self.space.unflat([k])[0]],
                          'values': [float(v) for v in self.space.values(
                              self.space.unflat([k]))[0]],
                          'mean_eta_r': float(eta[k].mean()), 'min_eta_r': float(eta[k].min()),
                          'eta_r': [float(x) for x in eta[k]], 'feasible_on_all': bool(ok[k])}
        out['_mean'] = mean
        out['_worst'] = worst
        return out


def _digest(evaluator, cycles: np.ndarray) -> str:
    ident = getattr(evaluator, 'identity', lambda: type(evaluator).__name__)()
    code = getattr(evaluator, 'code_fingerprint', lambda: '')()
    blob = json.dumps({'evaluator': ident, 'code': code, 'space': evaluator.space.describe(),
                       'cycles': cycles.tolist(), 'metrics': TABLE_METRICS},
                      sort_keys=True, default=str)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def exhaustive_table(evaluator, cycles: Mapping[str, object], cache_dir=None,
                     chunk: int = 4096, progress: bool = True,
                     use_cache: bool = True) -> LookupTable:
    """Every design of ``evaluator.space`` under every cycle (cached on disk)."""
    names = list(cycles)
    arr = cycles_array(list(cycles.values()))
    space = evaluator.space
    cache_dir = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    path = cache_dir / f'lookup-{_digest(evaluator, arr)}.npz'
    if use_cache and path.exists():
        with np.load(path) as data:
            metrics = {k: data[k] for k in TABLE_METRICS}
        return LookupTable(space, names, arr, float(evaluator.damping_bound), metrics)
    idx = space.grid_indices()
    # evaluate with the gear ratio varying fastest (neighbouring designs warm-start the twin)
    order = np.lexsort((idx[:, 2], idx[:, 3], idx[:, 1], idx[:, 0]))
    metrics = {k: np.zeros((space.size, len(names)),
                           dtype=bool if k in ('feasible', 'valid') else
                           (np.int16 if k == 'reason' else float)) for k in TABLE_METRICS}
    bar = None
    if progress:
        try:
            from tqdm import tqdm
            bar = tqdm(total=space.size, desc='exhaustive table', unit='design')
        except ImportError:  # pragma: no cover
            bar = None
    for s in range(0, space.size, chunk):
        rows = order[s:s + chunk]
        m = evaluator.evaluate_values(space.values(idx[rows]), arr)
        for k in TABLE_METRICS:
            metrics[k][rows] = np.asarray(m[k])
        if bar is not None:
            bar.update(len(rows))
    if bar is not None:
        bar.close()
    with atomic_output(path, suffix='.npz') as tmp:  # savez appends .npz to other names
        np.savez_compressed(tmp, **metrics)
    return LookupTable(space, names, arr, float(evaluator.damping_bound), metrics)


def table_from_evaluator_cycles(evaluator, cycles: Optional[Mapping[str, object]] = None,
                                **kwargs) -> LookupTable:
    """Exhaustive table over the study's cycles by default."""
    if cycles is None:
        cycles = study_cycles()
    return exhaustive_table(evaluator, cycles, **kwargs)
