"""Time long Hi-PSO runs of several variants side by side, interleaved, on one synthetic instance.

The cost figure of each round in docs/optimizer-rounds.md ("a 20,000-evaluation run on
syn-multimodal s12"); the variants alternate run by run, so load on a shared machine
falls on all of them alike:

    python benchmarks/optimizer_run_cost.py --variants recommended-v22,recommended-v23,recommended
"""

import argparse
import time

from hesa_optimizer_pkg.core import landscapes as LS
from hesa_optimizer_pkg.core import oracle as orc
from hesa_optimizer_pkg.core import pso as P
import numpy as np


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--variants', default='recommended-v22,recommended-v23,recommended',
                    help='comma-separated Hi-PSO variants (pso.VARIANTS)')
    ap.add_argument('--family', default='multimodal', choices=LS.SYNTHETIC_FAMILIES)
    ap.add_argument('--instance', type=int, default=12, help='synthetic instance seed')
    ap.add_argument('--evaluations', type=int, default=20_000, help='budget of each run')
    ap.add_argument('--repeats', type=int, default=3, help='runs per variant (seeds 0..)')
    args = ap.parse_args()
    variants = [v.strip() for v in args.variants.split(',') if v.strip()]
    unknown = [v for v in variants if v not in P.VARIANTS]
    if unknown:
        ap.error('unknown variants %s; one of %s' % (unknown, ', '.join(P.VARIANTS)))
    table = LS.synthetic_table(args.family, [args.instance])
    times = {v: [] for v in variants}
    for seed in range(args.repeats):
        for v in variants:
            oracle = orc.CountingOracle(table.oracle(0), budget=args.evaluations)
            t = time.perf_counter()
            P.hi_pso(oracle, variant=v, seed=seed)
            times[v].append(time.perf_counter() - t)
    print('syn-%s s%d, %d evaluations per run, %d runs per variant (interleaved):'
          % (args.family, args.instance, args.evaluations, args.repeats))
    base = float(np.median(times[variants[0]]))
    for v in variants:
        med = float(np.median(times[v]))
        print('  %-16s median %6.2f s  (%.2fx %s)  runs %s' % (
            v, med, med / base, variants[0], ' '.join('%.2f' % x for x in times[v])))


if __name__ == '__main__':
    main()
