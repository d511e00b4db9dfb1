"""k-fold swarm learning (Fig. 3 of the study) with a persistent, resumable memory pool.

For every group k (one per duty cycle C_k): learn X_k* on C_k with Hi-PSO, test
it on all cycles (efficiency, damping c_pk and c_eq, peak force, the
force-displacement loop), store the group in the memory pool.  After the last
group, build the cross-test matrix (the study's Table V shape), the per-group
statistics (Table VI shape) and the global choice (rule in :func:`global_choice`).

The memory pool is one JSON file per run (format in docs/optimizer.md),
rewritten atomically (temporary file + ``os.replace``) after every finished
group, so a crash loses at most the group in progress.  Calling
:func:`kfold_learning` again with the same path and the same run settings skips
the finished groups; every group draws its randomness from its own child of
``numpy.random.SeedSequence(seed)``, so a resumed run ends with exactly the
result of an uninterrupted one.

Progress: ``progress(group, iteration, n_evaluations, best_objective)`` after every
optimizer iteration; returning ``False`` cancels: the group in progress is
dropped, the pool keeps the finished groups and :class:`~.errors.Cancelled` is
raised.

Results are typed (:mod:`.results`): :class:`~.results.KFoldGroup` per group,
:class:`~.results.KFoldChoice`, :class:`~.results.KFoldResult`; the pool keeps its JSON
format (``KFoldGroup.from_pool`` / ``to_pool``).  Statistics and the global choice are of
the run's objective (``eta_r`` or ``eta_load``); the eta_r columns are always there.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path
import time
from typing import Callable, Dict, List, Mapping, Optional, Sequence

import numpy as np
import pandas as pd

from .errors import Cancelled, PoolCorrupt, PoolMismatch
from .landscapes import read_sweep
from .oracle import CountingOracle, CycleOracle, cycles_array
from .pso import check_objective, config_differences, config_record, hi_pso, resolve_config
from .results import KFoldChoice, KFoldGroup, KFoldResult, KFoldTest
from .twin import atomic_output, robust_designs, study_cycles, STUDY_DUTY_CYCLES, \
    sweep_code_fingerprint, sweep_path, twin_code_fingerprint

POOL_FORMAT = 'hesa-kfold-memory-pool'
POOL_VERSION = 1

#: Metrics stored per test (design x cycle) in the pool.
TEST_METRICS = ('eta_r', 'eta_load', 'e_mech_j', 'e_ele_j', 'e_load_j', 'p_mech_mean_w',
                'p_ele_mean_w', 'p_load_mean_w', 'c_pk_ns_per_m', 'c_eq_ns_per_m',
                'peak_force_n', 'feasible', 'valid', 'reason')

KFoldProgress = Callable[[str, int, int, float], Optional[bool]]

GLOBAL_CHOICE_RULE = (
    'Among the local optima (one per cycle: six for the study), keep those valid on every '
    'cycle and feasible (c_pk <= c+) on the most cycles (on all when any is); among them '
    'pick the highest mean {objective} over its testing cycles (every cycle but its own); '
    'ties (1e-9) go to the lower standard deviation over the testing cycles, then to the '
    'lower largest c_pk, then to the earlier group.')


def choice_rule(objective: str = 'eta_r') -> str:
    """Return :data:`GLOBAL_CHOICE_RULE` for the run's objective."""
    return GLOBAL_CHOICE_RULE.format(objective=objective)


def robust_from_sweep(params, names: Sequence[str],
                      objective: str = 'eta_r') -> Optional[Dict[str, object]]:
    """Best mean and best worst-case ``objective`` over ``names`` from the cached sweep.

    The sweep is that of the six study cycles (``hesa sweep``) or else that of exactly
    ``names`` (``hesa sweep --cycles ...``).  None when neither, of the same parameters and
    made by this twin code (its recorded digest), exists: a sweep of an older model is not
    shown as this one's.  The entries keep the
    pool's keys ``mean_eta_r`` / ``min_eta_r`` for eta_r and add ``mean`` / ``min`` (of
    ``objective``).
    """
    if params is None:
        return None
    paths = [sweep_path(params)]
    if set(names) <= set(STUDY_DUTY_CYCLES):
        paths.append(sweep_path(params, names))
    for path in paths:
        if path.exists() and sweep_code_fingerprint(path) == twin_code_fingerprint():
            df, fingerprint = read_sweep(path)
            if fingerprint in (None, params.fingerprint()) and \
                    set(names) <= set(df['cycle'].astype(str)):
                break
    else:
        return None
    df = df[df['cycle'].astype(str).isin(list(names))].copy()
    df['cycle'] = pd.Categorical(df['cycle'].astype(str), categories=list(names))
    best_mean, best_worst, n_all = robust_designs(df, top=1, objective=objective)
    out = {'sweep': str(path), 'n_feasible_on_all': int(n_all), 'cycles': list(names),
           'objective': objective}
    for label, tab in (('best_mean', best_mean), ('best_worst_case', best_worst)):
        if tab.empty:
            continue
        r = tab.iloc[0]
        out[label] = {'D': float(r['bore_m'] * 1e3),
                      'D_m': float(r['motor_displacement_m3'] * 1e6),
                      'n_g': float(r['gear_ratio']),
                      'k_t': float(r['torque_constant_nm_per_a']),
                      'mean': float(r['mean_' + objective]),
                      'min': float(r['min_' + objective])}
        if objective == 'eta_r':
            out[label].update(mean_eta_r=out[label]['mean'], min_eta_r=out[label]['min'])
    return out


def _py(x):
    """Plain-Python (JSON) value of a numpy scalar."""
    x = np.asarray(x).item() if isinstance(x, (np.generic, np.ndarray)) else x
    if isinstance(x, float) and not np.isfinite(x):
        return None
    return x


def _cycle_dict(cycles: Mapping[str, object]) -> Dict[str, Dict[str, float]]:
    arr = cycles_array(list(cycles.values()))
    return {name: {'amplitude_m': float(a), 'frequency_hz': float(f)}
            for name, (a, f) in zip(cycles, arr)}


def _atomic_write_json(path: Path, data: dict) -> None:
    with atomic_output(path) as tmp:
        with open(tmp, 'w') as fh:
            json.dump(data, fh, indent=1, allow_nan=False)
            fh.flush()
            os.fsync(fh.fileno())


def load_pool(path, keep_aside: bool = False) -> dict:
    """
    Read a memory pool (plain JSON; ``pandas.json_normalize`` flattens its groups).

    A file that is not valid JSON or not a pool raises :class:`PoolCorrupt`; with
    ``keep_aside`` it is first renamed ``<name>.corrupt-<UTC time>`` so that a new run never
    overwrites it and the data stay for inspection.
    """
    try:
        with open(path) as fh:
            pool = json.load(fh)
        if not isinstance(pool, dict) or pool.get('format') != POOL_FORMAT:
            raise ValueError(f'not a {POOL_FORMAT} file')
    except (ValueError, UnicodeDecodeError) as err:
        moved = None
        if keep_aside:
            stamp = time.strftime('%Y%m%dT%H%M%SZ', time.gmtime())
            moved = Path(str(path) + '.corrupt-' + stamp)
            os.replace(path, moved)
        raise PoolCorrupt('memory pool %s is corrupt (%s)%s' % (
            path, err, '; kept aside as %s' % moved if moved else ''), moved_to=moved) from None
    return pool


def pool_tests_frame(pool: dict) -> pd.DataFrame:
    """One row per (learner group, test cycle) with every stored metric."""
    rows = []
    for g in pool['groups']:
        for t in g['tests']:
            row = {'group': g['group'], **{k: v for k, v in t.items()
                                           if k != 'force_displacement'}}
            rows.append(row)
    return pd.DataFrame(rows)


def run_settings(evaluator, *, cycles: Optional[Mapping[str, object]] = None, seed: int = 0,
                 variant: str = 'study', budget: Optional[int] = None,
                 optimizer_options: Optional[Mapping[str, object]] = None,
                 loop_samples: int = 200, objective: str = 'eta_r') -> dict:
    """Return the settings record a :func:`kfold_learning` run with these arguments stores."""
    cycles = study_cycles() if cycles is None else dict(cycles)
    space = evaluator.space
    params = getattr(evaluator, 'params', None)
    settings = {
        'seed': int(seed), 'method': 'hi-pso', 'variant': variant,
        'objective': check_objective(objective),
        'parameters_fingerprint': None if params is None else params.fingerprint(),
        'budget': None if budget is None else int(budget),
        'optimizer_options': {k: _py(v) for k, v in sorted((optimizer_options or {}).items())},
        # the variant's resolved swarm configuration, every field: a variant redefined by a
        # newer release (the same name, other values) must not resume a pool computed by the
        # old one, while a field added since (at its default) does not stop a resume
        'swarm_config': config_record(resolve_config(variant, **dict(optimizer_options or {}))),
        'cycles': _cycle_dict(cycles), 'space': space.describe(),
        'damping_bound_ns_per_m': float(evaluator.damping_bound),
        'loop_samples': int(loop_samples),
        'evaluator': getattr(evaluator, 'identity', lambda: type(evaluator).__name__)(),
        # a changed twin must not resume a pool computed by the old one
        'twin_code': getattr(evaluator, 'code_fingerprint', lambda: '')(),
    }
    return json.loads(json.dumps(settings, allow_nan=False, default=str))


def settings_digest(settings: Mapping[str, object]) -> str:
    """Return a short digest of a run's settings: pool names that never mix two runs."""
    text = json.dumps(settings, sort_keys=True, separators=(',', ':'))
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def check_resumable(pool: Mapping[str, object], settings: Mapping[str, object], path) -> None:
    """Raise :class:`PoolMismatch`, naming the settings, when ``pool`` is another run's."""
    changed = _changed_settings(pool.get('run'), settings)
    if changed:
        raise PoolMismatch(f'{path} holds a run with other settings ({", ".join(changed)}); '
                           'use another run name or path, or resume=False')


def _changed_settings(stored, settings) -> List[str]:
    """Name the settings in which a stored pool's run differs from this one (none: resume)."""
    stored = stored if isinstance(stored, dict) else {}
    changed = [k for k in sorted(set(settings) | set(stored))
               if k != 'swarm_config' and stored.get(k) != settings.get(k)]
    fields_changed = config_differences(stored.get('swarm_config'), settings['swarm_config'])
    if fields_changed:
        changed.append('swarm_config: ' + ', '.join(fields_changed))
    return sorted(changed)


def _learn_group(evaluator, cycles, names, k, seed_seq, variant, budget, optimizer_options,
                 loop_samples, progress, objective='eta_r'):
    name = names[k]
    space = evaluator.space
    oracle = CountingOracle(CycleOracle(evaluator, cycles[name], objective), budget=budget)

    def inner(iteration, n_eval, best):
        if progress is None:
            return True
        return progress(name, iteration, n_eval, best)

    try:
        result = hi_pso(oracle, variant=variant, rng=np.random.default_rng(seed_seq),
                        progress=inner, objective=objective, **(optimizer_options or {}))
    except Cancelled as err:
        raise Cancelled(f'k-fold cancelled in group {name}', result=err.result) from None
    values = np.asarray(result.best_values, dtype=float)
    all_cycles = cycles_array(list(cycles.values()))
    metrics = evaluator.evaluate_values(values[None, :], all_cycles)
    tests = []
    for m, test_name in enumerate(names):
        entry = {key: _py(np.asarray(metrics[key])[0, m]) for key in TEST_METRICS}
        entry['feasible'] = bool(entry['feasible'])
        entry['valid'] = bool(entry['valid'])
        entry['reason'] = int(entry['reason'])
        z = force = None
        if loop_samples:
            z, force = evaluator.force_displacement(values, all_cycles[m], samples=loop_samples)
            z, force = [float(v) for v in z], [float(v) for v in force]
        tests.append(KFoldTest(cycle=test_name, role='learning' if m == k else 'testing',
                               amplitude_m=float(all_cycles[m, 0]),
                               frequency_hz=float(all_cycles[m, 1]), metrics=entry,
                               z_m=z, force_n=force))
    # the pool keeps the key 'best_eta_r' in the history (its format); it holds the objective
    return KFoldGroup(
        group=name, index=k, learning_cycle=name,
        seed_spawn_key=[int(x) for x in seed_seq.spawn_key],
        design=space.design_dict(values), design_catalogue_units=space.to_catalogue_units(values),
        values=[float(v) for v in values], indices=[int(i) for i in result.best_indices],
        learning_objective=float(result.best_objective),
        learning_violation=_py(result.best_violation),
        learning_feasible=bool(result.best_feasible),
        n_evaluations=int(result.n_evaluations), n_requests=int(result.n_requests),
        n_iterations=int(result.n_iterations), stop_reason=result.stop_reason,
        history=[{'iteration': h.iteration, 'phase': h.phase,
                  'n_evaluations': h.n_evaluations, 'best_eta_r': _py(h.best_objective),
                  'best_violation': _py(h.best_violation), 'best_values': h.best_values}
                 for h in result.history],
        tests=tests)


def kfold_learning(evaluator, pool_path=None, *, cycles: Optional[Mapping[str, object]] = None,
                   seed: int = 0, variant: str = 'study', budget: Optional[int] = None,
                   optimizer_options: Optional[Mapping[str, object]] = None,
                   loop_samples: int = 200, resume: bool = True,
                   progress: Optional[KFoldProgress] = None,
                   objective: str = 'eta_r') -> KFoldResult:
    """
    Run (or resume) k-fold swarm learning and return its tables and global choice.

    evaluator: a :class:`~.oracle.TwinEvaluator` (or any evaluator with the same
    interface).  pool_path: the memory-pool JSON file of this run (None: keep in
    memory only).  cycles: ordered ``name -> DutyCycle``; default the study's
    C1..C6.  variant/budget/optimizer_options: passed to :func:`~.pso.hi_pso`
    for every group (budget in unique evaluations, None = ``n_iterations``).
    loop_samples: points per stored force-displacement loop (0: none).
    resume: skip groups already in an existing pool with the same settings
    (False: start the file afresh).
    """
    objective = check_objective(objective)
    cycles = study_cycles() if cycles is None else dict(cycles)
    names = list(cycles)
    settings = run_settings(evaluator, cycles=cycles, seed=seed, variant=variant,
                            budget=budget, optimizer_options=optimizer_options,
                            loop_samples=loop_samples, objective=objective)
    path = None if pool_path is None else Path(pool_path)
    pool = None
    if path is not None and resume and path.exists():
        pool = load_pool(path, keep_aside=True)
        check_resumable(pool, settings, path)
    if pool is None:
        pool = {'format': POOL_FORMAT, 'version': POOL_VERSION, 'run': settings,
                'groups': [], 'complete': False, 'summary': None}
        if path is not None:
            _atomic_write_json(path, pool)
    done = {g['group'] for g in pool['groups']}
    seeds = np.random.SeedSequence(int(seed)).spawn(len(names))
    computed = []
    for k, name in enumerate(names):
        if name in done:
            continue
        group = _learn_group(evaluator, cycles, names, k, seeds[k], variant, budget,
                             optimizer_options, loop_samples, progress, objective)
        pool['groups'].append(group.to_pool())
        pool['groups'].sort(key=lambda g: g['index'])
        computed.append(name)
        if path is not None:
            _atomic_write_json(path, pool)
    tables = summarize(pool)
    robust = robust_from_sweep(getattr(evaluator, 'params', None), names, objective)
    pool['complete'] = True
    pool['summary'] = {
        'cross_test_eta_r': tables['cross_test'].to_dict(orient='index'),
        'statistics': tables['statistics'].reset_index().to_dict(orient='records'),
        'choice': tables['choice'].to_pool(),
        'robust_optimum': robust,
    }
    if objective != 'eta_r':
        pool['summary']['cross_test_' + objective] = \
            tables['cross_test_objective'].to_dict(orient='index')
    pool = json.loads(json.dumps(pool, allow_nan=False))
    if path is not None:
        _atomic_write_json(path, pool)
    return KFoldResult(groups=[KFoldGroup.from_pool(g) for g in pool['groups']], path=path,
                       computed_groups=computed, cross_test=tables['cross_test'],
                       cross_test_c_pk=tables['cross_test_c_pk'],
                       statistics=tables['statistics'], choice=tables['choice'],
                       objective=objective, cross_test_objective=tables['cross_test_objective'],
                       robust_optimum=robust, pool=pool)


def pool_objective(pool: dict) -> str:
    """Return the objective a pool was learned for (pools before the field: eta_r)."""
    return pool['run'].get('objective') or 'eta_r'


def summarize(pool: dict) -> dict:
    """Cross-test matrices, per-group statistics and the global choice of a pool.

    Statistics are kept for eta_r (``testing_mean_eta_r``...) and, when the run's objective
    is another metric, for it too (``testing_mean_eta_load``...); the choice uses the
    objective's.
    """
    objective = pool_objective(pool)
    tests = pool_tests_frame(pool)
    order = list(pool['run']['cycles'])
    groups = [g['group'] for g in pool['groups']]
    cross = tests.pivot(index='group', columns='cycle', values='eta_r').reindex(
        index=groups, columns=order)
    cross_c = tests.pivot(index='group', columns='cycle', values='c_pk_ns_per_m').reindex(
        index=groups, columns=order)
    cross_o = tests.pivot(index='group', columns='cycle', values=objective).reindex(
        index=groups, columns=order)
    bound = float(pool['run']['damping_bound_ns_per_m'])
    rows = []
    for g in pool['groups']:
        t = pd.DataFrame(g['tests'])
        testing = t[t['role'] == 'testing']
        row = {'group': g['group'], **g['design_catalogue_units']}
        for metric in dict.fromkeys(('eta_r', objective)):
            row.update({
                'learning_' + metric: float(t.loc[t['role'] == 'learning', metric].iloc[0]),
                'testing_mean_' + metric: float(testing[metric].mean()),
                'testing_std_' + metric: float(testing[metric].std(ddof=1))
                if len(testing) > 1 else 0.0,
                'testing_min_' + metric: float(testing[metric].min()),
                'all_mean_' + metric: float(t[metric].mean())})
        rows.append({
            **row,
            'max_c_pk_ns_per_m': float(t['c_pk_ns_per_m'].max()),
            'max_c_eq_ns_per_m': float(t['c_eq_ns_per_m'].max()),
            'n_feasible_cycles': int(t['feasible'].sum()),
            'n_valid_cycles': int(t['valid'].sum()),
        })
    stats = pd.DataFrame(rows).set_index('group')
    return {'cross_test': cross, 'cross_test_c_pk': cross_c, 'cross_test_objective': cross_o,
            'statistics': stats, 'choice': global_choice(stats, pool, bound)}


def global_choice(stats: pd.DataFrame, pool: dict, bound: float) -> KFoldChoice:
    """Choose the global design by :data:`GLOBAL_CHOICE_RULE`, on the run's objective."""
    objective = pool_objective(pool)
    mean, std = 'testing_mean_' + objective, 'testing_std_' + objective
    n_cycles = len(pool['run']['cycles'])
    cand = stats[stats['n_valid_cycles'] == n_cycles]
    if cand.empty:
        cand = stats
    cand = cand[cand['n_feasible_cycles'] == cand['n_feasible_cycles'].max()]
    best_mean = cand[mean].max()
    cand = cand[cand[mean] >= best_mean - 1e-9]
    cand = cand.sort_values([std, 'max_c_pk_ns_per_m'], kind='stable')
    name = str(cand.index[0])
    group = next(g for g in pool['groups'] if g['group'] == name)
    row = stats.loc[name]
    return KFoldChoice(
        group=name, design=dict(group['design']),
        design_catalogue_units=dict(group['design_catalogue_units']), objective=objective,
        testing_mean=float(row[mean]), testing_std=float(row[std]),
        all_mean=float(row['all_mean_' + objective]),
        n_feasible_cycles=int(row['n_feasible_cycles']), damping_bound_ns_per_m=bound,
        rule=choice_rule(objective))


def direct_cross_test(evaluator, pool: dict, names: Optional[Sequence[str]] = None):
    """Re-evaluate the stored designs on the stored cycles (for verification)."""
    cycles = pool['run']['cycles']
    names = list(cycles) if names is None else list(names)
    arr = np.array([[cycles[n]['amplitude_m'], cycles[n]['frequency_hz']] for n in names])
    values = np.array([g['values'] for g in pool['groups']])
    metrics = evaluator.evaluate_values(values, arr)
    return pd.DataFrame(np.asarray(metrics['eta_r'], dtype=float),
                        index=[g['group'] for g in pool['groups']], columns=names)
