#!/usr/bin/env python3
"""Hits of independent runs taken together (twenty-eighth round, docs/optimizer-rounds.md).

Reads ``optimizer_benchmark.py --output`` files. For every budget, column and group of k
consecutive trials (0-1, 2-3, ... for k = 2), the group hits if any of its runs hits: the
better of k independent runs, each with that budget and its own seed, and k times the
budget in all (at most: designs two runs share are counted twice).

    python docs/experiments/round28_union.py half.json b124.json
"""

import collections
import json
import sys


def main(paths):
    runs = collections.defaultdict(dict)           # (method, budget, column) -> {trial: hit}
    for path in paths:
        with open(path) as fh:
            for r in json.load(fh)['records']:
                runs[r['method'], r['budget'], r['landscape'] + ' ' + r['cycle']][
                    r['trial']] = bool(r['success'])
    for method, budget in sorted({key[:2] for key in runs}):
        columns = {c: t for (m, b, c), t in runs.items() if (m, b) == (method, budget)}
        single = sum(sum(t.values()) for t in columns.values())
        total = sum(len(t) for t in columns.values())
        print('%s at %d evaluations: %d of %d single runs hit' % (method, budget, single, total))
        for k in (2, 4):
            hits = groups = missed_columns = 0
            for trials in columns.values():
                order = sorted(trials)
                grouped = [order[i:i + k] for i in range(0, len(order) - k + 1, k)]
                hit = [any(trials[t] for t in g) for g in grouped]
                hits += sum(hit)
                groups += len(hit)
                missed_columns += not all(hit)
            print('  the better of %d runs: %d of %d hit (%.1f %%), %d columns with a miss'
                  % (k, hits, groups, 100.0 * hits / max(groups, 1), missed_columns))


if __name__ == '__main__':
    main(sys.argv[1:])
