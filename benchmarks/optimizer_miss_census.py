"""Census of a Hi-PSO variant's misses: what each missed run did with the optimum's basin.

The optimum's *ascent basin* is the set of feasible designs from which a steepest ascent
over axis neighbours ends at the optimum (``LandscapeTable.ascent_ends``). Each run is
one of the benchmark's (its seed, ``optimizer_benchmark.run_seed``, and budget). A run
that misses the optimum falls into one of these classes:

* ``climbed-left``: a basin climb started from a design of the optimum's ascent basin
  and ended somewhere else (the climb left the basin; a climb the budget cut short
  does not count);
* ``seen-not-climbed``: the run evaluated designs of that basin and climbed from none
  of them (no basin seed there, or one ranked too low to be reached);
* ``never-seen``: the run evaluated no design of the basin;
* ``stopped-early``: the run stopped before the budget was spent. The benchmark would
  restart it with another seed, so it is not classified here.

    python benchmarks/optimizer_miss_census.py --landscapes syn-multimodal-t3,syn-multimodal-t4

Diagnosis for choosing the next rule: run it on the tuning half (docs/optimizer-rounds.md,
twenty-first round).
"""

import argparse
import collections
import sys

from hesa_optimizer_pkg.core import landscapes as LS
from hesa_optimizer_pkg.core import oracle as orc
from hesa_optimizer_pkg.core import pso as P
from optimizer_benchmark import exact_hit, run_seed, write_results  # seeds, hit rule, writer

CLASSES = ('climbed-left', 'seen-not-climbed', 'never-seen', 'stopped-early')


def census_run(table, m, variant, seed, budget, ends=None):
    """Run ``variant`` on column m with this seed and budget; return the run's record.

    ``ends``: ``table.ascent_ends(m)`` when already computed.
    """
    ends = table.ascent_ends(m) if ends is None else ends
    k_opt, opt = table.optimum(m)
    oracle = orc.CountingOracle(table.oracle(m), budget=budget)
    engine = P.hi_pso_engine(oracle, variant=variant, seed=seed)
    engine.solve()
    best = oracle.best_key
    hit = bool(best is not None and table.violation[best, m] <= 0
               and exact_hit(table.objective[best, m], opt))
    basin = ends == k_opt
    flat = oracle.evaluated_designs()[0]
    seen = int(basin[flat].sum())
    # climbs the budget cut short did not leave the basin: they did not end
    climbed_in = [(s, e) for s, e, finished in engine.climb_log if finished and basin[s]]
    if hit:
        kind = 'hit'
    elif not oracle.exhausted:
        kind = 'stopped-early'
    elif climbed_in:
        kind = 'climbed-left'
    elif seen:
        kind = 'seen-not-climbed'
    else:
        kind = 'never-seen'
    return {'cycle': table.cycle_names[m], 'seed': seed, 'class': kind,
            'basin_size': int(basin.sum()), 'basin_evaluated': seen,
            'climbs': len(engine.climb_log), 'climbs_from_basin': len(climbed_in),
            'distinct_climb_ends': len({e for _, e, _ in engine.climb_log}),
            'climb_ends_from_basin': sorted({int(e) for _, e in climbed_in})}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--landscapes', required=True,
                    help='comma-separated suite landscapes (core/landscapes.py)')
    ap.add_argument('--variant', default='recommended', help='Hi-PSO variant (pso.VARIANTS)')
    ap.add_argument('--trials', type=int, default=10, help='runs per column (trials 0..)')
    ap.add_argument('--budget', type=int, default=826,
                    help="unique evaluations per run (826: the benchmark's 1 %%)")
    ap.add_argument('--output', default=None, help='write every record to this JSON file')
    args = ap.parse_args(argv)
    names = [n.strip() for n in args.landscapes.split(',') if n.strip()]
    unknown = [n for n in names if n not in LS.LANDSCAPES]
    if unknown:
        ap.error('unknown landscapes %s; one of %s' % (unknown, ', '.join(LS.LANDSCAPES)))
    if args.variant not in P.VARIANTS:
        ap.error('unknown variant %r; one of %s' % (args.variant, ', '.join(P.VARIANTS)))
    if args.trials < 1 or args.budget < 1:
        ap.error('--trials and --budget must be positive')
    records, counts = [], collections.Counter()
    for name in names:
        table = LS.build(name)
        for m in range(len(table.cycle_names)):
            ends = table.ascent_ends(m)
            for trial in range(args.trials):
                rec = dict(census_run(table, m, args.variant, run_seed(m, trial),
                                      args.budget, ends), landscape=name, trial=trial)
                records.append(rec)
                counts[rec['class']] += 1
                if rec['class'] != 'hit':
                    print('%-22s %-6s trial %2d  %-16s basin %6d designs, %3d evaluated; '
                          '%2d of %2d climbs from it; %2d distinct climb ends'
                          % (name, rec['cycle'], trial, rec['class'], rec['basin_size'],
                             rec['basin_evaluated'], rec['climbs_from_basin'], rec['climbs'],
                             rec['distinct_climb_ends']), flush=True)
    misses = len(records) - counts['hit']
    print('%s: %d runs, %d hits, %d misses: %s' % (
        args.variant, len(records), counts['hit'], misses,
        ', '.join('%s %d' % (c, counts[c]) for c in CLASSES)))
    if args.output:
        write_results(args.output, {'variant': args.variant, 'budget': args.budget,
                                    'records': records})
    return 0


if __name__ == '__main__':
    sys.exit(main())
