#!/usr/bin/env python3
"""Compare optimizer methods run for run from benchmark results (exact McNemar test).

Reads the per-run ``records`` of one or more ``optimizer_benchmark.py --output`` files.
Runs of two methods are paired when they share landscape, column, trial and budget (the
benchmark gives a trial the same seed for every method). For each method against the
base, per budget:

* exact hits and near hits (1e-5) of the paired runs, and the columns below the issue's
  target (fewer than 90 % exact or 99 % near hits in a column);
* the discordant runs: those only the base hits and those only the method hits;
* the two-sided exact McNemar p-value (a binomial test of the discordant counts), the
  chance of a split at least this uneven if both methods hit equally often; the same for
  near hits (1e-5), the target's second half;
* the paired runs with the same best design and the same anytime curve at its sample
  points: an option meant not to change runs must keep every run so, though a run can
  change between the sample points without showing here;
* the columns whose exact-hit count changed.

A difference in total hits says little by itself: two rules that trade columns move the
total by a few hits in either direction. The p-value says whether the split is more
than chance (docs/optimizer-rounds.md, twenty-third round).

    python benchmarks/optimizer_compare.py a.json b.json --base recommended

Identical records met twice (one method in two files) count once; two records of one
run that disagree are refused.
"""

import argparse
import collections
import json
import sys

from scipy.stats import binomtest

#: The issue's per-column targets at a 1 % budget: exact and near (1e-5) hit rates.
TARGET_EXACT, TARGET_NEAR = 0.90, 0.99
_OUTCOME = ('success', 'near_1e-05')


class ResultsError(ValueError):
    """Input the comparison cannot use (said why)."""


def load_runs(paths):
    """Return {method: {(landscape, cycle, trial, budget): (exact, near, path)}}.

    ``path``: (best design's flat key, anytime curve) where the records hold them, else
    (None, None).
    """
    runs = collections.defaultdict(dict)
    for path in paths:
        try:
            with open(path) as fh:
                records = json.load(fh)['records']
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise ResultsError('%s: not a benchmark result file with records (%s)'
                               % (path, exc)) from None
        for r in records:
            try:
                key = (r['landscape'], r['cycle'], int(r['trial']), int(r['budget']))
                curve = r.get('curve')
                path_ = (r.get('best_flat'), None if curve is None else tuple(curve))
                outcome = tuple(bool(r[k]) for k in _OUTCOME) + (path_,)
                method = r['method']
            except (KeyError, TypeError, ValueError) as exc:
                raise ResultsError('%s: a record lacks %s' % (path, exc)) from None
            held = runs[method].get(key)
            if held is not None and held != outcome:
                raise ResultsError('%s: %s %s %s trial %d budget %d is recorded twice with '
                                   'different outcomes (hits, best design or anytime curve)'
                                   % ((path, method) + key))
            runs[method][key] = outcome
    return dict(runs)


def mcnemar_p(base_only: int, other_only: int) -> float:
    """Two-sided exact McNemar p-value of the discordant counts (1.0 when there are none)."""
    n = base_only + other_only
    return float(binomtest(base_only, n).pvalue) if n else 1.0


def _columns(runs, keys):
    """{(landscape, cycle, budget): [runs, exact hits, near hits]} over keys."""
    cols = collections.defaultdict(lambda: [0, 0, 0])
    for k in keys:
        c = cols[(k[0], k[1], k[3])]
        c[0] += 1
        c[1] += runs[k][0]
        c[2] += runs[k][1]
    return cols


def below_target(cols):
    """Sorted (landscape, cycle, budget) of the columns below the exact or near target."""
    return sorted(k for k, (n, e, near) in cols.items()
                  if e < TARGET_EXACT * n or near < TARGET_NEAR * n)


def compare(runs, base):
    """One row per (method, budget) against base, over the runs both hold (base's own row too)."""
    if base not in runs:
        raise ResultsError('base method %r is not in the results; they hold %s'
                           % (base, ', '.join(sorted(runs))))
    rows = []
    a = runs[base]
    for method in [base] + sorted(m for m in runs if m != base):
        b = runs[method]
        for budget in sorted({k[3] for k in b}):
            keys = sorted(k for k in b if k[3] == budget and k in a)
            if not keys:
                continue
            base_only = sum(a[k][0] and not b[k][0] for k in keys)
            other_only = sum(b[k][0] and not a[k][0] for k in keys)
            near_base_only = sum(a[k][1] and not b[k][1] for k in keys)
            near_other_only = sum(b[k][1] and not a[k][1] for k in keys)
            cols, base_cols = _columns(b, keys), _columns(a, keys)
            rows.append({
                'method': method, 'budget': budget, 'runs': len(keys),
                'hits': sum(b[k][0] for k in keys), 'near_1e-05': sum(b[k][1] for k in keys),
                'base_hits': sum(a[k][0] for k in keys),
                'base_only': base_only, 'method_only': other_only,
                'p': mcnemar_p(base_only, other_only),
                'near_base_only': near_base_only, 'near_method_only': near_other_only,
                'near_p': mcnemar_p(near_base_only, near_other_only),
                'same_path': sum(a[k][2][0] is not None and a[k][2] == b[k][2] for k in keys),
                'below_target': ['%s %s' % k[:2] for k in below_target(cols)],
                'changed': ['%s %s %d->%d' % (k[0], k[1], base_cols[k][1], v[1])
                            for k, v in sorted(cols.items()) if v[1] != base_cols[k][1]],
            })
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('results', nargs='+', help='optimizer_benchmark.py --output files')
    ap.add_argument('--base', default='recommended',
                    help='the method the others are compared with (default: recommended)')
    ap.add_argument('--columns', action='store_true',
                    help='also list the columns below target and those that changed')
    args = ap.parse_args(argv)
    try:
        rows = compare(load_runs(args.results), args.base)
    except ResultsError as exc:
        ap.error(str(exc))
    print('%-28s %6s %5s %9s %9s %9s %9s %7s %6s %6s %9s %7s %6s' % (
        'method', 'budget', 'runs', 'hits', 'base', 'base-only', 'only-it', 'p', 'below',
        'near', 'near-disc', 'near-p', 'same'))
    for r in rows:
        print('%-28s %6d %5d %9d %9d %9d %9d %7.3f %6d %6d %9s %7.3f %6d' % (
            r['method'], r['budget'], r['runs'], r['hits'], r['base_hits'], r['base_only'],
            r['method_only'], r['p'], len(r['below_target']), r['near_1e-05'],
            '%d:%d' % (r['near_base_only'], r['near_method_only']), r['near_p'],
            r['same_path']))
        if args.columns:
            if r['below_target']:
                print('    below target: ' + ', '.join(r['below_target']))
            if r['changed']:
                print('    changed: ' + ', '.join(r['changed']))
    return 0


if __name__ == '__main__':
    sys.exit(main())
