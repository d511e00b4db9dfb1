#!/usr/bin/env python3
"""
Optimizer benchmark on the exhaustive lookup table of the learning space.

Every method searches the same 82,620-design catalogue space through the same
caching, counting oracle (hesa_optimizer_pkg.core.oracle.CountingOracle) over
the exhaustive table of one duty cycle, so it is judged by unique evaluations
against the true feasible optimum (Deb's rule).  Reported per method, budget
and cycle: the success rate (best design found == the true feasible optimum)
with its Wilson 95 % interval, and the median regret in eta_r (true optimum
minus best feasible found; a run without a feasible design counts the full
optimum as regret).

Budgets are fractions of the space in unique evaluations.  Each trial runs
once at the largest budget; its result at a smaller budget B is the anytime
best after its first B unique evaluations.  That equals a run with budget B,
because no method is told its budget (they stop when the oracle refuses), and
a batch crossing B is cut to its first new designs in batch order in both.

Conventional PSO moves in the continuous box; the table has no entry for a
non-catalogue design, so here each of its positions is scored as its nearest
catalogue design (SnappedContinuousOracle).  Outside this benchmark it
evaluates non-catalogue designs on the twin directly.

Run (from the workspace root):

    PYTHONPATH=hesa_twin_pkg:hesa_optimizer_pkg python benchmarks/optimizer_benchmark.py

Full size (the default: 8 methods, 5 budgets, 30 trials, 6 cycles) takes long
mostly because of Optuna (TPE costs ~10 ms per trial and grows with the
history); ``--methods``, ``--trials``, ``--cycles``, ``--budgets`` and
``--jobs`` cut it down, ``--merge`` prints one table from several result files.
"""

import argparse
from concurrent.futures import ProcessPoolExecutor
import json
import math
import os
import sys
import time

from hesa_optimizer_pkg.core import lookup as L
from hesa_optimizer_pkg.core import oracle as orc
from hesa_optimizer_pkg.core import peers
from hesa_optimizer_pkg.core import pso as P
import numpy as np

DEFAULT_BUDGETS = (0.25, 0.5, 1.0, 2.0, 5.0)

#: Hi-PSO variants and ablations: name -> (variant, overrides)
HI_PSO_METHODS = {
    'hi-pso-study': ('study', {}),
    'hi-pso-standard': ('standard', {}),
    'hi-pso-improved': ('improved', {}),
    # ablations of the improved variant
    'abl-no-trace': ('improved', {'boundary_trace': False}),
    'abl-no-trace-no-ls': ('improved', {'boundary_trace': False, 'local_search': False}),
    'abl-index-swarm-only': ('improved', {'boundary_trace': False, 'local_search': False,
                                          'restart_patience': None, 'stall_iterations': 10}),
    'abl-value-snapping': ('improved', {'coordinates': 'value', 'snap_positions': True}),
}
MAIN_METHODS = ('hi-pso-study', 'hi-pso-standard', 'hi-pso-improved', 'pso', 'scipy-de',
                'optuna-tpe', 'pymoo-pso', 'random')
ABLATION_METHODS = ('hi-pso-study', 'hi-pso-standard', 'abl-index-swarm-only',
                    'abl-no-trace-no-ls', 'abl-no-trace', 'abl-value-snapping',
                    'hi-pso-improved')
ALL_METHODS = tuple(dict.fromkeys(MAIN_METHODS + ABLATION_METHODS))

_TABLE = None


def wilson(k, n, z=1.959963984540054):
    """Wilson score interval of a binomial proportion k / n."""
    if n == 0:
        return (0.0, 1.0)
    p = k / n
    den = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return (max(0.0, centre - half), min(1.0, centre + half))


def _load_table(cache_dir):
    global _TABLE
    if _TABLE is None:
        _TABLE = L.table_from_evaluator_cycles(orc.TwinEvaluator(), cache_dir=cache_dir,
                                               progress=False)
    return _TABLE


def run_method(method, oracle, seed):
    """Run one method until the oracle's budget is spent (or it stops by itself)."""
    if method in HI_PSO_METHODS:
        variant, overrides = HI_PSO_METHODS[method]
        P.hi_pso(oracle, variant=variant, seed=seed, **overrides)
    elif method == 'pso':
        P.conventional_pso(orc.SnappedContinuousOracle(oracle), variant='study', seed=seed)
    elif method in peers.PEERS:
        peers.PEERS[method](oracle, seed)
    else:
        raise ValueError(f'unknown method {method!r}')


def task(args):
    method, m, trial, budgets_n, cache_dir = args
    table = _load_table(cache_dir)
    k_opt, eta_opt = table.optimum(m)
    oracle = orc.CountingOracle(table.oracle(m), budget=max(budgets_n))
    seed = 1_000_003 * m + trial
    t0 = time.perf_counter()
    run_method(method, oracle, seed)
    seconds = time.perf_counter() - t0
    out = []
    for b in budgets_n:
        best = oracle.best_at(b)
        feasible = best is not None and best.violation <= 0
        out.append({
            'method': method, 'cycle': table.cycle_names[m], 'trial': trial, 'seed': seed,
            'budget': b, 'success': bool(best is not None and best.key == k_opt),
            'regret': float(eta_opt - best.objective) if feasible else float(eta_opt),
            'best_flat': None if best is None else int(best.key),
            'used': int(min(b, oracle.n_evaluations)), 'seconds': seconds})
    return out


def summarize(records, cycles, budgets_n, methods):
    rows = []
    for b in budgets_n:
        for method in methods:
            per = {}
            for c in cycles:
                sel = [r for r in records if r['method'] == method and r['budget'] == b
                       and r['cycle'] == c]
                if not sel:
                    continue
                k, n = sum(r['success'] for r in sel), len(sel)
                lo, hi = wilson(k, n)
                per[c] = {'k': k, 'n': n, 'rate': k / n, 'wilson_lo': lo, 'wilson_hi': hi,
                          'median_regret': float(np.median([r['regret'] for r in sel])),
                          'median_used': float(np.median([r['used'] for r in sel]))}
            if not per:
                continue
            k = sum(v['k'] for v in per.values())
            n = sum(v['n'] for v in per.values())
            sel = [r for r in records if r['method'] == method and r['budget'] == b]
            lo, hi = wilson(k, n)
            rows.append({'budget': b, 'method': method, 'cycles': per, 'k': k, 'n': n,
                         'rate': k / n, 'wilson_lo': lo, 'wilson_hi': hi,
                         'min_cycle_rate': min(v['rate'] for v in per.values()),
                         'median_regret': float(np.median([r['regret'] for r in sel]))})
    return rows


def print_table(rows, cycles, size, file=sys.stdout):
    head = (f"{'budget':>13} {'method':<21}"
            + ''.join(f' {c + " %":>13}' for c in cycles)
            + f" {'all: % [Wilson 95%]':>22} {'med. regret':>11}")
    print(head, file=file)
    print('-' * len(head), file=file)
    last = None
    for r in rows:
        if last is not None and r['budget'] != last:
            print(file=file)
        last = r['budget']
        cells = ''
        for c in cycles:
            v = r['cycles'].get(c)
            cells += (f" {100 * v['rate']:3.0f} [{100 * v['wilson_lo']:2.0f},"
                      f"{100 * v['wilson_hi']:3.0f}]" if v else f" {'-':>13}")
        pct = 100 * r['budget'] / size
        print(f"{r['budget']:>5} ({pct:4.2f}%) {r['method']:<21}{cells}"
              f" {100 * r['rate']:5.1f} [{100 * r['wilson_lo']:4.1f},{100 * r['wilson_hi']:5.1f}]"
              f"   {r['median_regret']:9.2e}", file=file)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--methods', default=','.join(MAIN_METHODS),
                    help="comma list, or 'all' / 'main' / 'ablation' (default: main)")
    ap.add_argument('--trials', type=int, default=30)
    ap.add_argument('--cycles', default='C1,C2,C3,C4,C5,C6')
    ap.add_argument('--budgets', default=','.join(str(b) for b in DEFAULT_BUDGETS),
                    help='percent of the learning space, unique evaluations')
    ap.add_argument('--jobs', type=int, default=1, help='worker processes')
    ap.add_argument('--cache-dir', default=None, help='lookup-table cache (default ~/.cache/hesa)')
    ap.add_argument('--output', default='optimizer_benchmark.json',
                    help='machine-readable results (JSON)')
    ap.add_argument('--merge', nargs='*', default=None,
                    help='print one table from these result files instead of running')
    ap.add_argument('--show', default=None,
                    help="with --merge: methods to print, comma list or 'main' / 'ablation'")
    args = ap.parse_args(argv)

    if args.merge:
        records, meta = [], {'parts': []}
        for path in args.merge:
            with open(path) as fh:
                data = json.load(fh)
            records += data['records']
            meta['parts'].append({'file': path, **data['meta']})
            meta['space_size'] = data['meta']['space_size']
        cycles = list(dict.fromkeys(r['cycle'] for r in records))
        budgets_n = sorted({r['budget'] for r in records})
        methods = list(dict.fromkeys(r['method'] for r in records))
        if args.show:
            alias = {'main': MAIN_METHODS, 'ablation': ABLATION_METHODS}
            wanted = list(alias.get(args.show, args.show.split(',')))
            methods = [m for m in wanted if m in methods]
            records = [r for r in records if r['method'] in methods]
        rows = summarize(records, cycles, budgets_n, methods)
        print_table(rows, cycles, meta['space_size'])
        if args.output:
            _write(args.output, {'meta': meta, 'summary': rows, 'records': records})
        return 0

    alias = {'all': ALL_METHODS, 'main': MAIN_METHODS, 'ablation': ABLATION_METHODS}
    methods = list(alias.get(args.methods, args.methods.split(',')))
    table = L.table_from_evaluator_cycles(orc.TwinEvaluator(), cache_dir=args.cache_dir)
    cycles = args.cycles.split(',')
    idx = [table.cycle_names.index(c) for c in cycles]
    size = table.space.size
    budgets_n = sorted({int(round(float(b) / 100.0 * size)) for b in args.budgets.split(',')})
    meta = {'space_size': size, 'budgets': budgets_n, 'trials': args.trials, 'cycles': cycles,
            'methods': methods, 'versions': peers.versions(),
            'optima': {c: {'flat': table.optimum(m)[0], 'eta_r': table.optimum(m)[1],
                           'design': table.space.to_catalogue_units(table.space.values(
                               table.space.unflat([table.optimum(m)[0]]))[0])}
                       for c, m in zip(cycles, idx)}}
    print(f'space {size} designs; budgets {budgets_n}; {args.trials} trials; cycles {cycles}')
    print('versions', meta['versions'])
    for c in cycles:
        print(f"  true feasible optimum {c}: {meta['optima'][c]['design']} "
              f"eta_r = {meta['optima'][c]['eta_r']:.6f}")
    tasks = [(method, m, t, budgets_n, args.cache_dir)
             for method in methods for m in idx for t in range(args.trials)]
    records = []
    try:
        from tqdm import tqdm
        bar = tqdm(total=len(tasks), desc='benchmark runs', unit='run', mininterval=2.0)
    except ImportError:  # pragma: no cover
        bar = None
    t0 = time.time()
    global _TABLE
    _TABLE = table
    if args.jobs > 1:
        with ProcessPoolExecutor(max_workers=args.jobs) as pool:
            for out in pool.map(task, tasks, chunksize=4):
                records += out
                if bar is not None:
                    bar.update(1)
    else:
        for tk in tasks:
            records += task(tk)
            if bar is not None:
                bar.update(1)
    if bar is not None:
        bar.close()
    meta['wall_s'] = time.time() - t0
    meta['seconds_per_run'] = {
        mth: float(np.mean([r['seconds'] for r in records
                            if r['method'] == mth and r['budget'] == budgets_n[0]]))
        for mth in methods}
    rows = summarize(records, cycles, budgets_n, methods)
    print_table(rows, cycles, size)
    print('mean seconds per run (at the largest budget):',
          {k: round(v, 3) for k, v in meta['seconds_per_run'].items()})
    if args.output:
        _write(args.output, {'meta': meta, 'summary': rows, 'records': records})
        print('results written to', args.output)
    return 0


def _write(path, data):
    d = os.path.dirname(os.path.abspath(path))
    os.makedirs(d, exist_ok=True)
    tmp = path + '.tmp'
    with open(tmp, 'w') as fh:
        json.dump(data, fh, indent=1)
    os.replace(tmp, path)


if __name__ == '__main__':
    sys.exit(main())
