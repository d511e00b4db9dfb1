#!/usr/bin/env python3
"""
Optimizer benchmark on exhaustive landscapes of the catalogue learning space.

Every method searches the same 82,620-design space through the same caching, counting
oracle (hesa_optimizer_pkg.core.oracle.CountingOracle) over the exhaustive table of one
landscape column (a duty cycle of a twin variant, or a synthetic instance), so it is judged
by unique evaluations against the column's exhaustive optimum (Deb's rule).

Landscapes (hesa_optimizer_pkg.core.landscapes): the suite's tuning and evaluation halves
(``--landscapes tuning|evaluation|all|NAME,...``) or any sweep parquet written by
``hesa sweep`` (``--sweep FILE``, with ``--damping-bound`` and ``--objective``).

Equal budgets: every method runs until the budget is spent.  A method that stops by
itself (the study rule's stall stop, a converged peer) is restarted with a new seed on
the same oracle (its cache is kept, so a revisited design costs nothing); no stopping rule
depends on the budget.  Each trial runs once at the largest budget; its result at a
smaller budget B is the anytime best after its first B unique evaluations, which equals a
run with budget B because no method is told its budget.

Statistics per landscape, column, method and budget (never pooled over columns): exact
hits (best feasible objective equals the optimum's), near hits within 1e-6 and 1e-5
(the twin's accuracy is about 1e-6), median and 90th-percentile regret, Wilson 95 %
intervals, and anytime curves (best-so-far regret against evaluations).  A column
without any feasible design (a sweep re-thresholded below every design's c_pk) is said so
when it is built and scored against its least-violating design, Deb's optimum: a hit
reaches that violation, and regret is the violation above it.  A sweep that does not
hold every design (``hesa sweep --stride``) is said so as well: the designs it lacks count
as invalid, so its optimum is over the swept designs only.

Run (from the workspace root, ``source scripts/env.sh``):

    python benchmarks/optimizer_benchmark.py --landscapes evaluation --trials 10
    python benchmarks/optimizer_benchmark.py --sweep /tmp/s.parquet --methods recommended
    python benchmarks/optimizer_benchmark.py --merge a.json b.json

With ``--output FILE.json``, every finished run is also appended to ``FILE.json.runs.jsonl``
at once; a run stopped part way (Ctrl-C, a crash, a reboot) is resumed by the same command,
which reuses the journal's runs made by the same code (the optimizer core, this script and
the twin core) on the same landscape columns and runs only the others.  The journal is
removed once FILE.json is written; runs of another command with the same ``--output``
(other methods, landscapes or trials) stay in it for that command, which then resumes them.
"""

import argparse
from concurrent.futures import ProcessPoolExecutor
import fcntl
import json
import math
import os
from pathlib import Path
import sys
import time

from hesa_optimizer_pkg.core import landscapes as LS
from hesa_optimizer_pkg.core import oracle as orc
from hesa_optimizer_pkg.core import peers
from hesa_optimizer_pkg.core import pso as P
from hesa_twin_pkg.cli_arguments import bounded
from hesa_twin_pkg.core.paths import atomic_output, check_output_file
import numpy as np

DEFAULT_BUDGETS = (0.25, 0.5, 1.0, 2.0)
NEAR = (1e-6, 1e-5)
#: An exact hit may fall short of the optimum by this fraction of it: rounding, not a worse
#: design.  Designs of the same physics tie only up to rounding (in the study preset, equal
#: D_m / n_g: 10 cc/rev at 4.0 and 12.5 cc/rev at 5.0 differ by 3.3e-16 in eta_r); designs
#: that differ physically differ by far more (1e-9 and up on the twins).
EXACT_TIE_RTOL = 1e-12


def exact_hit(objective, optimum):
    """Return whether a feasible best ``objective`` is the optimum (up to rounding)."""
    return float(objective) >= float(optimum) - EXACT_TIE_RTOL * abs(float(optimum))


#: Points of the anytime curves (unique evaluations).
CURVE_POINTS = (10, 20, 50, 100, 200, 300, 413, 600, 826, 1200, 1652, 2500, 4131)


def _peak(probe, sample=128, climbs=16, **more):
    """Return an eleventh-round method's overrides: the interior-peak settings, and more."""
    return {'peak_probe_climbs': probe, 'peak_sample': sample, 'peak_climbs': climbs, **more}


#: Hi-PSO variants and ablations: name -> (variant, overrides)
HI_PSO_METHODS = {
    'hi-pso-study': ('study', {}),
    'hi-pso-standard': ('standard', {}),
    'hi-pso-improved': ('improved', {}),
    'recommended': ('recommended', {}),
    'recommended-v1': ('recommended-v1', {}),
    'recommended-v2': ('recommended-v2', {}),
    'recommended-v3': ('recommended-v3', {}),
    'recommended-v4': ('recommended-v4', {}),
    'recommended-v5': ('recommended-v5', {}),
    'recommended-v6': ('recommended-v6', {}),
    'recommended-v7': ('recommended-v7', {}),
    'recommended-v8': ('recommended-v8', {}),
    'recommended-v9': ('recommended-v9', {}),
    'recommended-v10': ('recommended-v10', {}),
    'recommended-v11': ('recommended-v11', {}),
    'recommended-v12': ('recommended-v12', {}),
    'recommended-v13': ('recommended-v13', {}),
    'recommended-v14': ('recommended-v14', {}),
    # seventeenth round (docs/optimizer-rounds.md): a boundary trace after a basin climb once a
    # peak is known (recommended-v15 = v14 + patience 1 + rank 3); the target's slice
    # walked before the survey (recommended = v15 + try-walk-first)
    'try-ctrace-1': ('recommended-v14', {'climb_trace_patience': 1}),
    'try-ctrace-2': ('recommended-v14', {'climb_trace_patience': 2}),
    'try-ctrace-1-r2': ('recommended-v14', {'climb_trace_patience': 1, 'climb_trace_rank': 2}),
    'try-ctrace-1-r3': ('recommended-v14', {'climb_trace_patience': 1, 'climb_trace_rank': 3}),
    'try-ctrace-2-r3': ('recommended-v14', {'climb_trace_patience': 2, 'climb_trace_rank': 3}),
    'recommended-v15': ('recommended-v15', {}),
    'try-walk-first': ('recommended-v15', {'survey_walks_target': True}),
    'recommended-v16': ('recommended-v16', {}),
    # eighteenth round: the best design so far polished before the swarm's best when it is
    # better (recommended = v16 + try-best-first)
    'try-best-first': ('recommended-v16', {'polish_best_first': True}),
    'recommended-v17': ('recommended-v17', {}),
    # nineteenth round: once a peak is known, a climb end whose infeasible neighbour beats
    # the best so far is traced too, with pairs (recommended = v17 + try-blocked-better)
    'try-blocked-better': ('recommended-v17', {'climb_trace_blocked_better': True}),
    'recommended-v18': ('recommended-v18', {}),
    # twentieth round: a climb end whose axis neighbours are all worse, infeasible ones
    # included, is a peak too (recommended = v18 + try-peak-beside-boundary)
    'try-peak-beside-boundary': ('recommended-v18', {'peak_beside_boundary': True}),
    'recommended-v19': ('recommended-v19', {}),
    # twenty-fourth round: climbs from the best predictions of a thin-plate-spline surrogate
    # of every evaluation, Gauss-Southwell (recommended = v19 + try-surrogate-picks)
    'try-surrogate-picks': ('recommended-v19', {'surrogate_picks': 4}),
    'recommended-v20': ('recommended-v20', {}),
    # twenty-fifth round: the surrogate asked again only once the evaluations have grown
    # by a quarter (recommended = v20 + try-surrogate-growth) or by half
    'try-surrogate-growth': ('recommended-v20', {'surrogate_growth': 0.25}),
    'try-surrogate-growth-50': ('recommended-v20', {'surrogate_growth': 0.5}),
    # ablations of the improved variant
    'abl-no-trace': ('improved', {'boundary_trace': False}),
    'abl-no-trace-no-ls': ('improved', {'boundary_trace': False, 'local_search': False}),
    'abl-index-swarm-only': ('improved', {'boundary_trace': False, 'local_search': False,
                                          'restart_patience': None, 'stall_iterations': 10}),
    'abl-value-snapping': ('improved', {'coordinates': 'value', 'snap_positions': True}),
    # options tried on the tuning half in the second round, not adopted (docs/optimizer-rounds.md)
    'try-trace-pairs': ('recommended-v1', {'trace_pairs': True}),
    'try-pairs-alternate': ('recommended-v1', {'trace_pairs': True, 'init': 'alternate'}),
    'try-pairs-p20': ('recommended-v1', {'trace_pairs': True, 'n_particles': 20}),
    # the fourth round's steps from recommended-v2, and options not adopted
    'try-v2-edge': ('recommended-v2', {'slice_interior_edge': True}),
    'try-v2-edge-spread': ('recommended-v2', {'slice_interior_edge': True, 'init': 'spread'}),
    'try-v2-no-interior': ('recommended-v2', {'slice_interior': False}),
    'try-spread-256': ('recommended-v3', {'spread_draws': 256}),
    'try-patience-4': ('recommended-v3', {'restart_patience': 4}),
    'try-particles-12': ('recommended-v3', {'n_particles': 12}),
    'try-survey-2': ('recommended-v3', {'slice_survey': 2}),
    # fifth round (docs/optimizer-rounds.md): the number of basin climbs and their radius
    'try-climbs-2': ('recommended-v4', {'basin_climbs': 2}),
    'try-climbs-8': ('recommended-v4', {'basin_climbs': 8}),
    'try-radius-0.15': ('recommended-v4', {'basin_radius': 0.15}),
    'try-radius-0.35': ('recommended-v4', {'basin_radius': 0.35}),
    # sixth round (docs/optimizer-rounds.md): the survey's miss limit, the basin seed pool and the
    # number of climbs (recommended = v4 + limit 16 + pool 2,000 + 16 climbs)
    'try-miss-4': ('recommended-v4', {'survey_miss_limit': 4}),
    'try-miss-8': ('recommended-v4', {'survey_miss_limit': 8}),
    'try-miss-16': ('recommended-v4', {'survey_miss_limit': 16}),
    'try-pool-2000': ('recommended-v4', {'survey_miss_limit': 16, 'basin_pool': 2000}),
    'try-pool-2000-climbs-8': ('recommended-v4', {'survey_miss_limit': 16, 'basin_pool': 2000,
                                                  'basin_climbs': 8}),
    # seventh round (docs/optimizer-rounds.md): neighbour-slice probes (recommended = v5 + probes)
    'try-probe': ('recommended-v5', {'slice_probe_neighbours': True}),
    # eighth round (docs/optimizer-rounds.md): cross lines from an interior target's blocked sides
    'try-cross-lines': ('recommended-v6', {'cross_lines': True}),
    # ninth round (docs/optimizer-rounds.md): a quadratic response-surface step from each target
    'try-model': ('recommended-v7', {'model_step': True}),
    'try-model-wide': ('recommended-v7', {'model_step': True, 'model_margin': 100}),
    # tenth round (docs/optimizer-rounds.md): a Sobol sample before the first swarm, some basin
    # climbs before each polish (options, not adopted)
    'try-sample-128': ('recommended-v8', {'initial_sample': 128,
                                          'climbs_before_polish': 16}),
    'try-sample-64': ('recommended-v8', {'initial_sample': 64,
                                         'climbs_before_polish': 16}),
    'try-climbs-first': ('recommended-v8', {'climbs_before_polish': 16}),
    'try-sample-only-64': ('recommended-v8', {'initial_sample': 64}),
    'try-sample-only-128': ('recommended-v8', {'initial_sample': 128}),
    'try-sample-128-early-4': ('recommended-v8', {'initial_sample': 128,
                                                  'climbs_before_polish': 4}),
    'try-sample-128-early-2': ('recommended-v8', {'initial_sample': 128,
                                                  'climbs_before_polish': 2}),
    'try-sample-64-early-4': ('recommended-v8', {'initial_sample': 64,
                                                 'climbs_before_polish': 4}),
    'try-sample-64-early-2': ('recommended-v8', {'initial_sample': 64,
                                                 'climbs_before_polish': 2}),
    # eleventh round (docs/optimizer-rounds.md): a sample and early climbs only once a basin climb
    # has ended at an interior peak, looked for by peak_probe_climbs climbs before the
    # first polish; try-survey-climb (try-peak-3 whose survey line-climbs from its best
    # probe) became `recommended`
    'try-peak-0': ('recommended-v8', _peak(0)),
    'try-peak-1': ('recommended-v8', _peak(1)),
    'try-peak-2': ('recommended-v8', _peak(2)),
    'try-peak-3': ('recommended-v8', _peak(3)),
    'try-peak-4': ('recommended-v8', _peak(4)),
    'try-peak-8': ('recommended-v8', _peak(8)),
    'try-peak-4-s64': ('recommended-v8', _peak(4, sample=64)),
    'try-peak-2-s256': ('recommended-v8', _peak(2, sample=256)),
    'try-peak-2-c32': ('recommended-v8', _peak(2, climbs=32)),
    'try-survey-climb': ('recommended-v8', _peak(3, survey_line_climb=True)),
    # twelfth round (docs/optimizer-rounds.md): a cap on each swarm's iterations, the descent's
    # pattern move (not adopted) and a walk of a target the cross lines moved;
    # try-rewalk (try-swarm-10 + the walk) became `recommended`
    **{'try-swarm-%d' % n: ('recommended-v9', {'swarm_max_iterations': n})
       for n in (4, 6, 8, 10, 12, 16, 24)},
    'try-pattern': ('recommended-v9', {'swarm_max_iterations': 10, 'descent_pattern': True}),
    'try-pattern-v9': ('recommended-v9', {'descent_pattern': True}),
    'try-rewalk': ('recommended-v9', {'swarm_max_iterations': 10, 'cross_lines_rewalk': True}),
    # thirteenth round (docs/optimizer-rounds.md): the pass after the cross lines walks without
    # the trace; it became `recommended`
    'try-rewalk-no-trace': ('recommended-v10', {'rewalk_trace': False}),
    # fourteenth round: every boundary walk of a slice ends with a line climb from its
    # best design; it became `recommended`
    'try-walk-line-climb': ('recommended-v11', {'walk_line_climb': True}),
    # fifteenth round (docs/optimizer-rounds.md): a blocked target inside the plane keeps the
    # survey when its line's boundary is at most 3 (81: any number of) n_g steps away;
    # try-survey-blocked-3 became `recommended`.  The trace that leaves the plane's
    # boundary to the walk was not adopted
    **{'try-survey-blocked-%d' % n: ('recommended-v12', {'survey_blocked_steps': n})
       for n in (3, 81)},
    'try-trace-leaves-plane': ('recommended-v12', {'trace_leaves_plane': True}),
    'try-survey-3-trace-leaves-plane': ('recommended-v12', {'survey_blocked_steps': 3,
                                                            'trace_leaves_plane': True}),
    # sixteenth round (docs/optimizer-rounds.md): an interior peak may sit on a face of the box;
    # with no slice survey after a peak (try-peak-edge-no-survey) it became `recommended`
    'try-peak-edge': ('recommended-v13', {'peak_at_box_edge': True}),
    'try-peak-edge-s256': ('recommended-v13', {'peak_at_box_edge': True, 'peak_sample': 256}),
    'try-peak-edge-c32': ('recommended-v13', {'peak_at_box_edge': True, 'peak_climbs': 32}),
    'try-peak-edge-s64': ('recommended-v13', {'peak_at_box_edge': True, 'peak_sample': 64}),
    'try-peak-edge-no-survey': ('recommended-v13', {'peak_at_box_edge': True,
                                                    'peak_skips_survey': True}),
    # thirtieth round (docs/optimizer-rounds.md): secant steps in the boundary searches became
    # `recommended`
    'recommended-v21': ('recommended-v21', {}),
    'try-secant': ('recommended-v21', {'boundary_secant': True}),
    # thirty-first round (docs/optimizer-rounds.md): four of the survey's slices walked
    # (try-survey-4) became `recommended`
    'recommended-v22': ('recommended-v22', {}),
    'try-survey-4': ('recommended-v22', {'slice_survey': 4}),
    'try-survey-5': ('recommended-v22', {'slice_survey': 5}),
    # thirty-second round: five walks (try-survey-5, the same configuration as v23 with
    # slice_survey 5) became `recommended`
    'recommended-v23': ('recommended-v23', {}),
    # thirty-third round: an invalid neighbour makes no peak (try-peak-valid became
    # `recommended`)
    'recommended-v24': ('recommended-v24', {}),
    'try-peak-valid': ('recommended-v24', {'peak_needs_valid_neighbours': True}),
    # thirty-fourth round: a cross line between two invalid neighbours searched both ways
    'recommended-v25': ('recommended-v25', {}),
    'try-both-ways': ('recommended-v25', {'cross_line_both_ways_on_tie': True}),
    # thirty-fifth round: the ratio ridge of the study preset (only n_g / D_m matters;
    # try-ratio-ridge, recommended-v26 with ratio_ridge, became `recommended`)
    'recommended-v26': ('recommended-v26', {}),
    'try-ratio-ridge': ('recommended-v26', {'ratio_ridge': True}),
}
MAIN_METHODS = ('recommended', 'hi-pso-improved', 'hi-pso-study', 'pso', 'scipy-de',
                'pymoo-pso', 'optuna-tpe', 'random')
FAST_METHODS = tuple(m for m in MAIN_METHODS if m != 'optuna-tpe')
ABLATION_METHODS = ('hi-pso-study', 'hi-pso-standard', 'abl-index-swarm-only',
                    'abl-no-trace-no-ls', 'abl-no-trace', 'abl-value-snapping',
                    'hi-pso-improved', 'recommended')
ALL_METHODS = tuple(dict.fromkeys(MAIN_METHODS + ABLATION_METHODS))
ALIASES = {'all': ALL_METHODS, 'main': MAIN_METHODS, 'fast': FAST_METHODS,
           'ablation': ABLATION_METHODS}

_TABLES = {}


def wilson(k, n, z=1.959963984540054):
    """Wilson score interval of a binomial proportion k / n."""
    if n == 0:
        return (0.0, 1.0)
    p = k / n
    den = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return (max(0.0, centre - half), min(1.0, centre + half))


def landscape_table(spec):
    """Build (once per process) the table of a landscape spec."""
    key = json.dumps(spec, sort_keys=True)
    if key not in _TABLES:
        if spec['kind'] == 'suite':
            _TABLES[key] = LS.build(spec['name'])
        else:
            df, _ = LS.read_sweep(spec['path'])
            _TABLES[key] = LS.table_from_sweep(df, spec['name'], spec['objective'],
                                               spec['damping_bound'])
    return _TABLES[key]


def run_once(method, oracle, seed):
    """Run one method until the oracle's budget is spent or it stops by itself."""
    if method in HI_PSO_METHODS:
        variant, overrides = HI_PSO_METHODS[method]
        P.hi_pso(oracle, variant=variant, seed=seed, **overrides)
    elif method == 'pso':
        P.conventional_pso(orc.SnappedContinuousOracle(oracle), variant='study', seed=seed)
    elif method in peers.PEERS:
        peers.PEERS[method](oracle, seed)
    else:
        raise ValueError('unknown method %r' % method)


def run_to_budget(method, oracle, seed):
    """Run, restarting with a new seed whenever the method stops early; return restarts."""
    restarts, idle = 0, 0
    while not oracle.exhausted and oracle.n_evaluations < oracle.space.size:
        before = oracle.n_evaluations
        run_once(method, oracle, seed + 7919 * restarts)
        restarts += 1
        idle = idle + 1 if oracle.n_evaluations == before else 0
        if idle >= 3:
            break
    return restarts - 1


def run_seed(column, trial):
    """Seed of one run: trial ``trial`` of a landscape's column ``column`` (0-based)."""
    return 1_000_003 * column + trial


def task(args):
    """Run one trial; return one record per budget."""
    method, spec, m, trial, budgets_n = args
    table = landscape_table(spec)
    k_opt, opt = table.optimum(m)
    oracle = orc.CountingOracle(table.oracle(m), budget=max(budgets_n))
    seed = run_seed(m, trial)
    t0 = time.perf_counter()
    restarts = run_to_budget(method, oracle, seed)
    seconds = time.perf_counter() - t0

    least_violation = float(table.violation[k_opt, m])
    if least_violation > 0:
        # no feasible design: the optimum (Deb's rule) is the least-violating design;
        # regret is the violation above it (no valid design yet: the worst one's), and a
        # hit is reaching its violation
        col = table.violation[:, m]
        worst = float(col[np.isfinite(col)].max()) - least_violation

        def regret_at(b):
            best = oracle.best_at(b)
            if best is None or not np.isfinite(best.violation):
                return best, worst
            return best, max(0.0, float(best.violation) - least_violation)

        def hits(best, regret):
            hit = best is not None and regret <= 0
            return hit, hit, hit
    else:
        def regret_at(b):
            best = oracle.best_at(b)
            if best is None or best.violation > 0:
                return best, float(opt)
            return best, max(0.0, float(opt - best.objective))

        def hits(best, regret):
            feasible = best is not None and best.violation <= 0
            return (feasible and exact_hit(best.objective, opt),
                    feasible and regret <= NEAR[0],
                    feasible and regret <= NEAR[1])

    curve = [regret_at(b)[1] for b in CURVE_POINTS if b <= max(budgets_n)]
    out = []
    for b in budgets_n:
        best, regret = regret_at(b)
        exact, near6, near5 = hits(best, regret)
        out.append({
            'method': method, 'landscape': spec['name'], 'cycle': table.cycle_names[m],
            'trial': trial, 'seed': seed, 'budget': b,
            'success': bool(exact), 'near_1e-06': bool(near6), 'near_1e-05': bool(near5),
            'regret': regret, 'best_flat': None if best is None else int(best.key),
            'used': int(min(b, oracle.n_evaluations)), 'restarts': restarts,
            'seconds': seconds, 'curve': curve if b == max(budgets_n) else None})
    return out


def _cell(sel):
    n = len(sel)
    out = {'n': n}
    for key, label in (('success', ''), ('near_1e-06', 'near_1e-06_'),
                       ('near_1e-05', 'near_1e-05_')):
        k = sum(r[key] for r in sel)
        lo, hi = wilson(k, n)
        out[label + 'k'] = k
        out[label + 'rate'] = k / n
        out[label + 'wilson_lo'] = lo
        out[label + 'wilson_hi'] = hi
    reg = np.array([r['regret'] for r in sel])
    out['median_regret'] = float(np.median(reg))
    out['p90_regret'] = float(np.quantile(reg, 0.9))
    out['median_used'] = float(np.median([r['used'] for r in sel]))
    out['median_restarts'] = float(np.median([r['restarts'] for r in sel]))
    return out


def summarize(records, budgets_n, methods):
    """One row per (budget, method, landscape): per-column cells, never pooled."""
    rows = []
    landscapes = list(dict.fromkeys(r['landscape'] for r in records))
    for b in budgets_n:
        for ls in landscapes:
            cycles = list(dict.fromkeys(r['cycle'] for r in records if r['landscape'] == ls))
            for method in methods:
                per = {}
                for c in cycles:
                    sel = [r for r in records if r['method'] == method and r['budget'] == b
                           and r['landscape'] == ls and r['cycle'] == c]
                    if sel:
                        per[c] = _cell(sel)
                if not per:
                    continue
                rows.append({
                    'budget': b, 'method': method, 'landscape': ls, 'cycles': per,
                    'min_cycle_rate': min(v['rate'] for v in per.values()),
                    'min_cycle_near_1e-05_rate': min(v['near_1e-05_rate'] for v in per.values()),
                    'max_cycle_p90_regret': max(v['p90_regret'] for v in per.values())})
    return rows


def anytime_curves(records, methods):
    """Median and 90th-percentile best-so-far regret at CURVE_POINTS, per landscape column."""
    out = []
    keys = dict.fromkeys((r['landscape'], r['cycle']) for r in records)
    for ls, c in keys:
        for method in methods:
            curves = [r['curve'] for r in records if r['curve'] is not None
                      and r['method'] == method and r['landscape'] == ls and r['cycle'] == c]
            if not curves:
                continue
            arr = np.array(curves)
            out.append({'landscape': ls, 'cycle': c, 'method': method,
                        'evaluations': list(CURVE_POINTS[:arr.shape[1]]),
                        'median_regret': np.median(arr, axis=0).tolist(),
                        'p90_regret': np.quantile(arr, 0.9, axis=0).tolist()})
    return out


def print_table(rows, size, file=sys.stdout):
    """Print exact / near(1e-5) hit rates per column, one line per method and landscape."""
    last = None
    for r in rows:
        key = (r['budget'], r['landscape'])
        if key != last:
            cycles = list(r['cycles'])
            print('\n%s, budget %d (%.2f%%): exact %% / near-1e-5 %% [Wilson 95%% of exact], '
                  'p90 regret' % (r['landscape'], r['budget'], 100 * r['budget'] / size),
                  file=file)
            print('%-18s' % 'method' + ''.join(' %21s' % c for c in cycles)
                  + ' %10s' % 'p90 reg', file=file)
            last = key
        cells = ''
        for c in cycles:
            v = r['cycles'].get(c)
            cells += (' %3.0f/%3.0f [%3.0f,%3.0f]   ' % (
                100 * v['rate'], 100 * v['near_1e-05_rate'], 100 * v['wilson_lo'],
                100 * v['wilson_hi']) if v else ' %21s' % '-')
        print('%-18s%s %10.1e' % (r['method'], cells, r['max_cycle_p90_regret']), file=file)


def resolve_landscapes(args):
    """Return the landscape specs of the command line."""
    specs = []
    if args.sweep:
        for path in args.sweep:
            specs.append({'kind': 'sweep', 'name': Path(path).stem, 'path': str(path),
                          'objective': args.objective, 'damping_bound': args.damping_bound})
    if args.landscapes or not specs:
        names = []
        for item in (args.landscapes or 'evaluation').split(','):
            halves = LS.halves()
            names += halves[item] if item in ('tuning', 'evaluation') else (
                [n for n in LS.LANDSCAPES if LS.LANDSCAPES[n].half != 'extra']
                if item == 'all' else [item])
        for n in names:
            if n not in LS.LANDSCAPES:
                raise SystemExit('unknown landscape %r; one of %s' % (n, ', '.join(LS.LANDSCAPES)))
            if LS.LANDSCAPES[n].needs_sweep:
                raise SystemExit('%s: %s' % (n, LS.LANDSCAPES[n].description))
            specs.append({'kind': 'suite', 'name': n})
    return specs


def percent_list(text):
    """Argparse type: a comma list of percents of the learning space, each in (0, 100]."""
    try:
        values = [float(v) for v in text.split(',')]
    except ValueError:
        raise argparse.ArgumentTypeError('%r is not a comma list of numbers' % text) from None
    bad = [v for v in values if not 0 < v <= 100]
    if bad:
        raise argparse.ArgumentTypeError('%s: a budget is a percent of the learning space, '
                                         'in (0, 100]' % ', '.join('%g' % v for v in bad))
    return values


#: Seconds between two progress lines of a long run.
PROGRESS_EVERY_S = 30.0


def code_digest():
    """Digest of what makes a run's record: the optimizer core, this script, the twin core."""
    from hesa_twin_pkg.core.revision import code_fingerprint, files_digest
    core = Path(P.__file__).resolve().parent
    return files_digest(sorted(core.glob('*.py')) + [Path(__file__).resolve()],
                        prefix=code_fingerprint().encode())


def journal_key(tk, column):
    """Identity of one run: its task and the column's optimum (a changed sweep changes it)."""
    mth, spec, m, trial, budgets_n = tk
    return json.dumps([mth, spec, m, trial, budgets_n, column], sort_keys=True, default=str)


class Journal:
    """The finished runs of one ``--output``, a JSON line each, kept until the results are."""

    def __init__(self, output):
        self.path = Path(str(output) + '.runs.jsonl')
        self.code = code_digest()
        self.fh = None
        self.others = {}     # runs of another command on this output, kept for it
        # one command per output at a time: a second one would mix its runs into this one's
        self.lock_path = Path(str(output) + '.runs.lock')
        self.lock_path.parent.mkdir(parents=True, exist_ok=True)
        self.lock = open(self.lock_path, 'w')
        try:
            fcntl.flock(self.lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            self.lock.close()
            raise SystemExit('error: another benchmark command is writing %s (its journal %s '
                             'is locked); wait for it, or give another --output'
                             % (output, self.path))

    def load(self):
        """
        Return the runs of an earlier, unfinished command by this code: {key: records}.

        A line cut short by a crash ends the read.
        """
        done = {}
        if not self.path.exists():
            return done
        with open(self.path) as fh:
            lines = fh.read().split('\n')
        try:
            header = json.loads(lines[0])
        except ValueError:
            header = {}
        if header.get('code') != self.code:
            print('journal %s: runs of other code or an unreadable one; not reused'
                  % self.path, file=sys.stderr)
            return done
        for line in lines[1:]:
            try:
                entry = json.loads(line)
                done[entry['key']] = entry['records']
            except (ValueError, KeyError, TypeError):
                break
        return done

    def start(self, done, others=None):
        """
        Start the journal afresh with the runs kept from the last one.

        ``others``: runs of another command on this output, kept for it (not used here).
        """
        self.others = dict(others or {})
        self._rewrite({**self.others, **done})
        self.fh = open(self.path, 'a')

    def _rewrite(self, runs):
        tmp = self.path.with_name(self.path.name + '.part')
        with open(tmp, 'w') as fh:
            fh.write(json.dumps({'journal': 1, 'code': self.code}) + '\n')
            for key, records in runs.items():
                fh.write(json.dumps({'key': key, 'records': records}) + '\n')
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, self.path)

    def add(self, key, records):
        """Append one finished run, on disk before the next one starts."""
        self.fh.write(json.dumps({'key': key, 'records': records}) + '\n')
        self.fh.flush()
        os.fsync(self.fh.fileno())

    def close(self, remove=False):
        """
        Close the journal; ``remove``: the results are written, so this command's runs go.

        Another command's runs stay in it (the journal is removed when there are none).
        """
        if self.fh is not None:
            self.fh.close()
            self.fh = None
        if remove:
            if self.others:
                # this command's runs are in its results now; another command's stay
                self._rewrite(self.others)
                print('journal %s kept: %d runs of another command with this --output '
                      '(other methods, landscapes or trials); that command resumes them'
                      % (self.path, len(self.others)), file=sys.stderr)
            elif self.path.exists():
                self.path.unlink()
            if self.lock_path.exists():
                self.lock_path.unlink()
            self.lock.close()


def run_tasks(tasks, keys, jobs, journal=None):
    """Run the tasks not in the journal, keeping each in it; every task's records, in order."""
    loaded = journal.load() if journal is not None else {}
    wanted = set(keys)
    done = {k: loaded[k] for k in keys if k in loaded}
    others = {k: v for k, v in loaded.items() if k not in wanted}
    if done:
        print('resuming: %d of %d runs already in %s' % (len(done), len(tasks), journal.path))
    if others:
        print('journal %s: %d runs of another command with this --output are kept for it, '
              'not used here' % (journal.path, len(others)), file=sys.stderr)
    if journal is not None:
        journal.start(done, others)
    todo = [(tk, key) for tk, key in zip(tasks, keys) if key not in done]
    last, t0, n0 = time.monotonic(), time.monotonic(), len(done)

    def finished(key, out):
        nonlocal last
        done[key] = out
        if journal is not None:
            journal.add(key, out)
        if time.monotonic() - last >= PROGRESS_EVERY_S:
            last = time.monotonic()
            print('  %d / %d runs (%.0f s)' % (len(done), len(tasks), last - t0),
                  file=sys.stderr, flush=True)

    try:
        if jobs > 1 and todo:
            with ProcessPoolExecutor(max_workers=jobs) as pool:
                results = pool.map(task, [tk for tk, _ in todo], chunksize=2)
                for (_, key), out in zip(todo, results):
                    finished(key, out)
        else:
            for tk, key in todo:
                finished(key, task(tk))
    except BaseException:        # Ctrl-C, or a worker that died (BrokenProcessPool)
        if journal is not None:
            print('\nstopped: %d of %d runs kept in %s (%d this time); the same command '
                  'resumes them' % (len(done), len(tasks), journal.path, len(done) - n0),
                  file=sys.stderr)
        raise
    finally:
        if journal is not None:
            journal.close()
    return [rec for key in keys for rec in done[key]], n0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--landscapes', default=None,
                    help="'tuning', 'evaluation', 'all' or a comma list of suite names "
                         '(default: evaluation, unless --sweep is given)')
    ap.add_argument('--sweep', nargs='*', default=None,
                    help='sweep parquet files (hesa sweep --output ...) as landscapes')
    ap.add_argument('--damping-bound', type=float, default=None,
                    help='with --sweep: re-threshold feasibility at this c+ [N s/m]')
    ap.add_argument('--objective', default='eta_r', choices=('eta_r', 'eta_load'),
                    help='with --sweep: the metric maximized')
    ap.add_argument('--methods', default='fast',
                    help="comma list, or 'all' / 'main' / 'fast' (main without Optuna, the "
                         "default) / 'ablation'")
    ap.add_argument('--trials', type=bounded(int, 1), default=10,
                    help='seeds per landscape column')
    ap.add_argument('--cycles', default=None, help='comma list: only these columns')
    ap.add_argument('--budgets', type=percent_list,
                    default=','.join(str(b) for b in DEFAULT_BUDGETS),
                    help='comma list of percents of the learning space (0-100], unique '
                         'evaluations')
    ap.add_argument('--jobs', type=bounded(int, 1), default=1, help='worker processes')
    ap.add_argument('--output', default=None,
                    help='machine-readable results (JSON; default: none written)')
    ap.add_argument('--merge', nargs='*', default=None,
                    help='print one table from these result files instead of running')
    args = ap.parse_args(argv)

    if args.merge:
        records, meta = [], {'parts': []}
        for path in args.merge:
            with open(path) as fh:
                data = json.load(fh)
            records += data['records']
            meta['parts'].append({'file': path, **data['meta']})
            meta['space_size'] = data['meta']['space_size']
        budgets_n = sorted({r['budget'] for r in records})
        methods = list(dict.fromkeys(r['method'] for r in records))
        rows = summarize(records, budgets_n, methods)
        print_table(rows, meta['space_size'])
        if args.output:
            write_results(args.output, {'meta': meta, 'summary': rows,
                                        'anytime': anytime_curves(records, methods),
                                        'records': records})
        return 0

    if args.output:
        try:
            check_output_file(args.output)    # before the runs, not after their minutes
        except OSError as err:
            raise SystemExit('error: --output %s: %s' % (args.output, err.strerror))
    methods = list(ALIASES.get(args.methods, args.methods.split(',')))
    for mth in methods:
        if mth not in HI_PSO_METHODS and mth != 'pso' and mth not in peers.PEERS:
            raise SystemExit('unknown method %r' % mth)
    specs = resolve_landscapes(args)
    size = LS.study_space().size
    budgets_n = sorted({max(1, int(round(b / 100.0 * size))) for b in args.budgets})
    meta = {'space_size': size, 'budgets': budgets_n, 'trials': args.trials,
            'methods': methods, 'versions': peers.versions(), 'landscapes': {},
            'command': ' '.join(sys.argv)}
    wanted = set(args.cycles.split(',')) if args.cycles else None
    tasks, columns = [], []
    skipped, seen = [], set()
    for spec in specs:
        t0 = time.time()
        table = landscape_table(spec)
        seen.update(table.cycle_names)
        cols = [c for c in table.cycle_names if wanted is None or c in wanted]
        half = LS.LANDSCAPES[spec['name']].half if spec['kind'] == 'suite' else 'sweep'
        info = {'half': half, 'cycles': {},
                'info': {k: v for k, v in table.info.items() if k != 'overrides'}}
        print('%s (%s half, built in %.0f s):' % (spec['name'], half, time.time() - t0))
        swept = table.info.get('swept_designs')
        if swept is not None and swept < table.space.size:
            print('  NOT EXHAUSTIVE: the sweep holds %d of the %d designs (made with --stride?); '
                  'the others count as invalid, so each optimum below is over the swept designs '
                  "only and a method's evaluations of the others are spent for nothing"
                  % (swept, table.space.size))
        for c in cols:
            m = table.cycle_names.index(c)
            k, opt = table.optimum(m)
            least_violation = float(table.violation[k, m])
            if not np.isfinite(least_violation):
                # every design invalid (no model result): no optimum to find, nothing to score
                info['cycles'][c] = {'feasible': False, 'valid': False, 'left_out': True}
                skipped.append('%s %s' % (spec['name'], c))
                print('  %-5s NO VALID DESIGN: the twin gave no design a result (hesa sweep '
                      'prints why: its validity counts); column left out' % c)
                continue
            design = table.space.to_catalogue_units(table.space.values(table.space.unflat([k]))[0])
            gap = table.second_best_gap(m)
            info['cycles'][c] = {'flat': k, 'objective': opt, 'design': design,
                                 'second_best_gap': gap, 'feasible': least_violation <= 0}
            if least_violation > 0:
                info['cycles'][c]['least_violation'] = least_violation
                print('  %-5s NO FEASIBLE DESIGN: scored against the least-violating design '
                      '%s (violation %.3e; regret = violation above it)'
                      % (c, design, least_violation))
            else:
                print('  %-5s optimum %s objective %.6f (runner-up %.1e below)'
                      % (c, design, opt, gap))
            tasks += [(mth, spec, m, t, budgets_n) for mth in methods
                      for t in range(args.trials)]
            columns += [info['cycles'][c]] * (len(methods) * args.trials)
        meta['landscapes'][spec['name']] = info
    unknown = sorted(wanted - seen) if wanted else []
    if unknown:
        print('error: --cycles names %s, which no landscape here has (its columns: %s); '
              'nothing run' % (', '.join(unknown), ', '.join(sorted(seen))), file=sys.stderr)
        return 2
    if skipped:
        meta['left_out'] = skipped
    if not tasks:
        print('error: no column to run (%s: no valid design); nothing written'
              % ', '.join(skipped), file=sys.stderr)
        return 2
    print('%d runs: %s; budgets %s; %d trials' % (len(tasks), methods, budgets_n, args.trials))
    t0 = time.time()
    journal = Journal(args.output) if args.output else None
    keys = [journal_key(tk, column) for tk, column in zip(tasks, columns)]
    try:
        records, resumed = run_tasks(tasks, keys, args.jobs, journal)
    except KeyboardInterrupt:
        return 130
    meta['wall_s'] = time.time() - t0
    if resumed:
        meta['resumed_runs'] = resumed    # wall_s is then this command's part only
    meta['seconds_per_run'] = {
        mth: float(np.mean([r['seconds'] for r in records
                            if r['method'] == mth and r['budget'] == budgets_n[0]]))
        for mth in methods}
    rows = summarize(records, budgets_n, methods)
    print_table(rows, size)
    print('\nwall %.0f s; mean seconds per run: %s' % (
        meta['wall_s'], {k: round(v, 3) for k, v in meta['seconds_per_run'].items()}))
    if args.output:
        write_results(args.output, {'meta': meta, 'summary': rows,
                                    'anytime': anytime_curves(records, methods),
                                    'records': records})
        journal.close(remove=True)
        print('results written to', args.output)
    return 0


def write_results(path, data):
    """Write data as JSON to path whole or not at all (temp file + rename)."""
    with atomic_output(path) as tmp:
        with open(tmp, 'w') as fh:
            json.dump(data, fh, indent=1)


if __name__ == '__main__':
    sys.exit(main())
