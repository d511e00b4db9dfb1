"""
Reproduction of the study's optimization experiment on this project's twin.

(a) Hi-PSO (the study's rule) against conventional PSO, 10 trials on C2 with
    the same budget (p particles x n iterations); distributions of the best
    eta_r and of each design variable, and the mean difference in percent (the
    study reports +5.17 %).  The improved Hi-PSO runs alongside with the same
    number of unique evaluations as its budget.
(b) k-fold swarm learning: local optima, the cross-test matrix (Table V
    shape), the per-group statistics (Table VI shape) and the global choice,
    with the study's Table IV side by side and the true per-cycle optima of
    the exhaustive table.
(c) The k-fold pick against the exhaustive robust optimum (best mean and best
    worst case of eta_r over the six cycles, among designs feasible on all).

Run: ``python -m hesa_optimizer_pkg.core.reproduce`` (``hesa reproduce``).
Prints readable tables and writes a JSON file (``--output``) and the k-fold
memory pool (``--pool``).
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
import sys
import time
from typing import Dict, List

from hesa_twin_pkg.cli_arguments import bounded
import numpy as np

from . import kfold as KF
from . import lookup as L
from .oracle import (ContinuousCountingOracle, ContinuousCycleOracle, CountingOracle,
                     CycleOracle, TwinEvaluator)
from .pso import conventional_pso, hi_pso
from .twin import atomic_output, check_output_file, data_dir, load_parameters, study_cycles

#: The study's Table IV (local optima and their efficiency in the learning cycle).
STUDY_TABLE_IV = {
    'C1': {'D': 80, 'D_m': 14, 'n_g': 6.1, 'k_t': 0.20, 'eta_r': 0.5797},
    'C2': {'D': 63, 'D_m': 18, 'n_g': 8.1, 'k_t': 0.19, 'eta_r': 0.6080},
    'C3': {'D': 50, 'D_m': 10, 'n_g': 7.1, 'k_t': 0.23, 'eta_r': 0.6140},
    'C4': {'D': 50, 'D_m': 12.5, 'n_g': 5.6, 'k_t': 0.20, 'eta_r': 0.5757},
    'C5': {'D': 50, 'D_m': 12.5, 'n_g': 10, 'k_t': 0.18, 'eta_r': 0.6194},
    'C6': {'D': 80, 'D_m': 10, 'n_g': 10, 'k_t': 0.19, 'eta_r': 0.6209},
}
STUDY_MEAN_DIFFERENCE_PCT = 5.17
STUDY_GLOBAL = {'group': 'C2', 'testing_mean_eta_r': 0.5907}
LABELS = ('D', 'D_m', 'n_g', 'k_t')

WHY_DIFFERENT = (
    "The study's numbers come from its MATLAB/Simulink twin with constants it does not "
    'publish; this twin follows the spec decisions (constant motor efficiencies, Churchill '
    'friction, 20 Ohm load, ...). With constant efficiencies the best catalogue design sits '
    'near the corner of the space (smallest bore and motor, high gear ratio and k_t, at the '
    'damping bound), so local optima and efficiencies differ from Table IV.')


def _stats(x) -> Dict[str, float]:
    x = np.asarray(x, dtype=float)
    std = float(x.std(ddof=1)) if len(x) > 1 else 0.0
    if std < 1e-12 * max(1.0, abs(float(x.mean()))):
        std = 0.0                                  # identical values up to rounding
    return {'mean': float(x.mean()), 'std': std, 'min': float(x.min()), 'max': float(x.max())}


def experiment_a(evaluator, cycle, trials: int, particles: int, iterations: int, seed: int,
                 progress=None, cycle_name: str = 'C2') -> dict:
    """
    10 trials of Hi-PSO (study rule), conventional PSO and improved Hi-PSO on one cycle.

    ``cycle``: (amplitude [m], frequency [Hz]); ``cycle_name`` is what the report calls it.
    """
    space = evaluator.space
    budget = particles * (iterations + 1)
    runs: Dict[str, List[dict]] = {'hi-pso-study': [], 'pso': [], 'hi-pso-improved': []}
    seeds = np.random.SeedSequence(seed).spawn(trials)
    for t in range(trials):
        for method in runs:
            rng = np.random.default_rng(seeds[t])
            if method == 'pso':
                o = ContinuousCountingOracle(ContinuousCycleOracle(evaluator, cycle))
                r = conventional_pso(o, variant='study', rng=rng, n_particles=particles,
                                     n_iterations=iterations)
            elif method == 'hi-pso-study':
                o = CountingOracle(CycleOracle(evaluator, cycle))
                r = hi_pso(o, variant='study', rng=rng, n_particles=particles,
                           n_iterations=iterations)
            else:
                o = CountingOracle(CycleOracle(evaluator, cycle), budget=budget)
                r = hi_pso(o, variant='improved', rng=rng)
            runs[method].append({
                'trial': t, 'eta_r': r.best_objective, 'feasible': r.best_feasible,
                'c_pk_ns_per_m': r.metrics.get('c_pk_ns_per_m'),
                'design': space.to_catalogue_units(r.best_values),
                'n_evaluations': r.n_evaluations, 'n_requests': r.n_requests})
            if progress:
                progress(method, t)
    summary = {}
    for method, rs in runs.items():
        summary[method] = {'eta_r': _stats([r['eta_r'] for r in rs]),
                           'n_feasible': int(sum(r['feasible'] for r in rs)),
                           'unique_evaluations': _stats([r['n_evaluations'] for r in rs])}
        for label in LABELS:
            summary[method][label] = _stats([r['design'][label] for r in rs])
    m_hi = summary['hi-pso-study']['eta_r']['mean']
    m_pso = summary['pso']['eta_r']['mean']
    return {'cycle': [float(c) for c in cycle], 'cycle_name': cycle_name,
            'trials': trials, 'particles': particles,
            'iterations': iterations, 'particle_evaluations': budget, 'runs': runs,
            'summary': summary,
            'mean_difference_pct': 100.0 * (m_hi - m_pso) / m_pso if m_pso else None,
            'mean_difference_improved_pct':
                100.0 * (summary['hi-pso-improved']['eta_r']['mean'] - m_pso) / m_pso
                if m_pso else None,
            'study_mean_difference_pct': STUDY_MEAN_DIFFERENCE_PCT}


def print_a(res: dict, out=None):
    out = sys.stdout if out is None else out  # the stdout of the call, not of the import
    p = lambda *a: print(*a, file=out)  # noqa: E731
    p(f"\n(a) Hi-PSO vs conventional PSO, {res['trials']} trials on "
      f"{res.get('cycle_name', 'C2')} ({1e3 * res['cycle'][0]:g} mm, {res['cycle'][1]:g} Hz), "
      f"{res['particles']} particles x {res['iterations'] + 1} swarm evaluations "
      f"({res['particle_evaluations']} particle evaluations; improved Hi-PSO: as many "
      'unique evaluations)')
    p(f"{'method':<16} {'eta_r mean':>10} {'std':>9} {'min':>8} {'max':>8} {'feas':>5} "
      f"{'uniq.ev':>7}  " + '  '.join(f'{k + " mean+-std":>17}' for k in LABELS))
    for method, s in res['summary'].items():
        cols = '  '.join(f"{s[k]['mean']:8.4g}+-{s[k]['std']:<7.3g}" for k in LABELS)
        p(f"{method:<16} {s['eta_r']['mean']:10.5f} {s['eta_r']['std']:9.2e} "
          f"{s['eta_r']['min']:8.5f} {s['eta_r']['max']:8.5f} {s['n_feasible']:5d} "
          f"{s['unique_evaluations']['mean']:7.0f}  {cols}")
    p(f"mean difference Hi-PSO (study rule) vs PSO: {res['mean_difference_pct']:+.3f} % "
      f'(study: +{STUDY_MEAN_DIFFERENCE_PCT} %); improved Hi-PSO vs PSO: '
      f"{res['mean_difference_improved_pct']:+.3f} %")
    p('per trial best eta_r:')
    for method, rs in res['runs'].items():
        p(f'  {method:<16} ' + ' '.join(f"{r['eta_r']:.5f}" for r in rs))


def print_b(kres, table, out=None):
    out = sys.stdout if out is None else out  # the stdout of the call, not of the import
    p = lambda *a: print(*a, file=out)  # noqa: E731
    pool = kres.pool
    p('\n(b) k-fold swarm learning: local optima (this twin) | study Table IV | '
      'true optimum (exhaustive)')
    p(f"{'cycle':<5} {'D':>4} {'D_m':>5} {'n_g':>5} {'k_t':>6} {'eta_r':>8} {'evals':>6} | "
      f"{'D':>4} {'D_m':>5} {'n_g':>5} {'k_t':>6} {'eta_r':>7} | "
      f"{'D':>4} {'D_m':>5} {'n_g':>5} {'k_t':>6} {'eta_r':>8} {'found':>5}")
    for g in kres.groups:
        d = g.design_catalogue_units
        s = STUDY_TABLE_IV.get(g.group, {})
        line = (f"{g.group:<5} {d['D']:4.0f} {d['D_m']:5.1f} {d['n_g']:5.1f} {d['k_t']:6.3f} "
                f'{g.learning_objective:8.5f} {g.n_evaluations:6d} | ')
        line += (f"{s.get('D', 0):4.0f} {s.get('D_m', 0):5.1f} {s.get('n_g', 0):5.1f} "
                 f"{s.get('k_t', 0):6.3f} {s.get('eta_r', 0):7.4f} | ")
        if table is not None:
            m = table.cycle_names.index(g.group)
            k, eta = table.optimum(m)
            t = table.space.to_catalogue_units(table.space.values(table.space.unflat([k]))[0])
            found = k == int(table.space.flat(np.array([g.indices]))[0])
            line += (f"{t['D']:4.0f} {t['D_m']:5.1f} {t['n_g']:5.1f} {t['k_t']:6.3f} "
                     f"{eta:8.5f} {'yes' if found else 'no':>5}")
        p(line)
    p('\ncross-test matrix eta_r (rows: design learned on, columns: test cycle; Table V shape)')
    p(kres.cross_test.to_string(float_format=lambda v: f'{v:.5f}'))
    p('\ncross-test matrix c_pk / c+ (feasible <= 1)')
    bound = pool['run']['damping_bound_ns_per_m']
    p((kres.cross_test_c_pk / bound).to_string(float_format=lambda v: f'{v:.3f}'))
    p('\nper-group statistics (Table VI shape)')
    cols = ['learning_eta_r', 'testing_mean_eta_r', 'testing_std_eta_r', 'testing_min_eta_r',
            'max_c_pk_ns_per_m', 'n_feasible_cycles']
    p(kres.statistics[cols].to_string(float_format=lambda v: f'{v:.5g}'))
    c = kres.choice
    p(f'\nglobal choice: group {c.group} {c.design_catalogue_units}, testing mean '
      f'{c.objective} {c.testing_mean:.5f} (std {c.testing_std:.2e}), feasible on '
      f"{c.n_feasible_cycles} cycles; study: group {STUDY_GLOBAL['group']}, testing mean "
      f"{STUDY_GLOBAL['testing_mean_eta_r']}")
    p(f'rule: {c.rule}')


def experiment_c(kres, table) -> dict:
    """Compare the k-fold pick and the local optima with the exhaustive robust optima."""
    rob = table.robust_optima()
    mean_all, worst_all = rob.pop('_mean'), rob.pop('_worst')
    ok = np.isfinite(mean_all)
    out = {'robust': rob, 'local_optima': {}}
    for g in kres.groups:
        k = int(table.space.flat(np.array([g.indices]))[0])
        eta = table.metrics['eta_r'][k]
        out['local_optima'][g.group] = {
            'flat': k, 'design': g.design_catalogue_units,
            'mean_eta_r': float(eta.mean()), 'min_eta_r': float(eta.min()),
            'feasible_on_all': bool(ok[k]),
            'rank_by_mean': int((mean_all[ok] > mean_all[k]).sum()) + 1 if ok[k] else None,
            'rank_by_worst_case': int((worst_all[ok] > worst_all[k]).sum()) + 1 if ok[k]
            else None,
            'chosen': g.group == kres.choice.group}
    pick = out['local_optima'][kres.choice.group]
    out['pick'] = {
        'group': kres.choice.group, **pick,
        'mean_gap_to_best_mean': rob['best_mean']['mean_eta_r'] - pick['mean_eta_r'],
        'worst_gap_to_best_worst': rob['best_worst_case']['min_eta_r'] - pick['min_eta_r'],
        'is_best_mean': pick['flat'] == rob['best_mean']['flat'],
        'is_best_worst_case': pick['flat'] == rob['best_worst_case']['flat']}
    return out


def print_c(res, table, out=None):
    out = sys.stdout if out is None else out  # the stdout of the call, not of the import
    p = lambda *a: print(*a, file=out)  # noqa: E731
    rob = res['robust']
    p(f"\n(c) k-fold pick vs the exhaustive robust optimum ({rob['n_feasible_on_all']} of "
      f'{table.space.size} designs feasible on all six cycles)')
    p(f"{'design':<32} {'D':>4} {'D_m':>5} {'n_g':>5} {'k_t':>6} {'mean eta_r':>10} "
      f"{'worst eta_r':>11} {'rank(mean)':>10} {'rank(worst)':>11}")

    def row(label, d, mean, worst, r1, r2):
        p(f"{label:<32} {d['D']:4.0f} {d['D_m']:5.1f} {d['n_g']:5.1f} {d['k_t']:6.3f} "
          f'{mean:10.5f} {worst:11.5f} {str(r1):>10} {str(r2):>11}')
    for label in ('best_mean', 'best_worst_case'):
        b = rob[label]
        d = table.space.to_catalogue_units(b['values'])
        row(f'exhaustive {label}', d, b['mean_eta_r'], b['min_eta_r'], '', '')
    for g, v in res['local_optima'].items():
        row(f"local optimum {g}{' (k-fold pick)' if v['chosen'] else ''}", v['design'],
            v['mean_eta_r'], v['min_eta_r'], v['rank_by_mean'], v['rank_by_worst_case'])
    pk = res['pick']
    p(f"k-fold pick {pk['group']}: mean gap to best mean {pk['mean_gap_to_best_mean']:.2e}, "
      f"worst-case gap {pk['worst_gap_to_best_worst']:.2e}; is the best-mean design: "
      f"{pk['is_best_mean']}, is the best worst-case design: {pk['is_best_worst_case']}")


def _default_dir() -> Path:
    # never the caller's working folder: $HESA_RESULTS_DIR or data_dir('results')
    return Path(os.environ.get('HESA_RESULTS_DIR') or data_dir('results'))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog='hesa reproduce', description=__doc__.split('\n\n')[1])
    ap.add_argument('--trials', type=bounded(int, 1), default=10)
    ap.add_argument('--cycle', default='C2', help='study cycle of experiment (a)')
    ap.add_argument('--particles', type=bounded(int, 1), default=20)
    ap.add_argument('--iterations', type=bounded(int, 1), default=40)
    ap.add_argument('--seed', type=bounded(int, 0), default=0)
    ap.add_argument('--kfold-variant', default='study', choices=('study', 'standard',
                                                                 'improved'))
    ap.add_argument('--kfold-budget', type=bounded(int, 1), default=None,
                    help='unique evaluations per group (default: particles x iterations)')
    ap.add_argument('--loop-samples', type=bounded(int, 0), default=200,
                    help='points per stored force-displacement loop (0: none)')
    ap.add_argument('--pool', default=None,
                    help='memory-pool JSON (default: kfold_pool_<variant>_seed<seed>_<digest of '
                    'the run settings>.json in the results dir, so a changed twin or setting '
                    'starts its own pool and an unfinished run of the same settings resumes)')
    ap.add_argument('--output', default=None, help='results JSON (default in results dir)')
    ap.add_argument('--cache-dir', default=None, help='exhaustive-table cache')
    ap.add_argument('--skip-exhaustive', action='store_true',
                    help='no exhaustive table (no true optima, no part c)')
    ap.add_argument('--params', default=None, help='twin parameter YAML')
    ap.add_argument('--preset', default=None, help='twin model preset (study, gear-motor)')
    args = ap.parse_args(argv)

    t0 = time.time()
    evaluator = TwinEvaluator(params=load_parameters(args.params, preset=args.preset))
    cycles = study_cycles()
    if args.cycle not in cycles:
        ap.error('--cycle %s: one of %s' % (args.cycle, ', '.join(cycles)))
    cyc = cycles[args.cycle]
    outdir = _default_dir()

    options = {'n_particles': args.particles, 'n_iterations': args.iterations}
    if args.kfold_variant == 'improved':
        options = {}
    budget = args.kfold_budget
    if budget is None and args.kfold_variant == 'improved':
        budget = args.particles * (args.iterations + 1)
    kfold_args = {'cycles': cycles, 'seed': args.seed, 'variant': args.kfold_variant,
                  'budget': budget, 'optimizer_options': options,
                  'loop_samples': args.loop_samples}
    settings = KF.run_settings(evaluator, **kfold_args)
    # both outputs, and the pool's settings, are checked before the minutes of work
    pool_path = check_output_file(args.pool if args.pool else outdir / (
        f'kfold_pool_{args.kfold_variant}_seed{args.seed}_{KF.settings_digest(settings)}.json'))
    out_path = check_output_file(args.output if args.output else outdir / 'reproduce.json')
    if pool_path.exists():
        KF.check_resumable(KF.load_pool(pool_path, keep_aside=True), settings, pool_path)

    table = None
    if not args.skip_exhaustive:
        table = L.table_from_evaluator_cycles(evaluator, cycles, cache_dir=args.cache_dir)

    res_a = experiment_a(evaluator, (cyc.amplitude_m, cyc.frequency_hz), args.trials,
                         args.particles, args.iterations, args.seed, cycle_name=args.cycle)
    print_a(res_a)

    def progress(group, iteration, n_eval, best):
        return True

    kres = KF.kfold_learning(evaluator, pool_path, progress=progress, **kfold_args)
    print(f'\nmemory pool: {pool_path} (groups computed now: {kres.computed_groups or "none"})')
    print_b(kres, table)
    res_c = None
    if table is not None:
        res_c = experiment_c(kres, table)
        print_c(res_c, table)
    print('\nwhy the numbers differ from the study:', WHY_DIFFERENT)
    result = {
        'a': res_a,
        'b': {'pool': str(pool_path), 'local_optima': [
            {'group': g.group, 'design': g.design_catalogue_units,
             'learning_eta_r': g.learning_objective, 'n_evaluations': g.n_evaluations,
             'study': STUDY_TABLE_IV.get(g.group),
             'true_optimum': None if table is None else {
                 'flat': table.optimum(table.cycle_names.index(g.group))[0],
                 'eta_r': table.optimum(table.cycle_names.index(g.group))[1]}}
            for g in kres.groups],
            'cross_test_eta_r': kres.cross_test.to_dict(orient='index'),
            'statistics': kres.statistics.reset_index().to_dict(orient='records'),
            'choice': kres.choice.to_pool(), 'study_global': STUDY_GLOBAL},
        'c': res_c, 'why_different': WHY_DIFFERENT, 'wall_s': time.time() - t0,
    }
    with atomic_output(out_path) as tmp:
        with open(tmp, 'w') as fh:
            json.dump(result, fh, indent=1, default=float)
    print(f'results written to {out_path} ({time.time() - t0:.1f} s)')
    return 0


if __name__ == '__main__':
    sys.exit(main())
