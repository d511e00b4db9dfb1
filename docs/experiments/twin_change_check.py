r"""Does a twin change move any result of the benchmark's twin landscapes? Old sweeps against new.

Usage, the old code first (a worktree of the commit before the change, on PYTHONPATH), then
the current one::

    git worktree add /tmp/old <commit>
    PYTHONPATH=/tmp/old/hesa_optimizer_pkg:/tmp/old/hesa_twin_pkg:$PYTHONPATH \\
        python docs/experiments/twin_change_check.py --old-paths old.json
    python docs/experiments/twin_change_check.py --compare old.json [--part 0 --parts 2]

The first step writes where the old code keeps each twin landscape's cached sweep (the
benchmark's sweep cache; run the benchmark or this script's second step under the old code
first if they are missing).  The second computes each distinct sweep with the current code
(``cached_sweep``, which refreshes the cache) and prints, per landscape, the count of a
validity code (``--code``, default 8 = ENERGY_IMBALANCE) and whether validity, eta_r,
eta_load and c_pk are identical to the old sweep's.  ``--part/--parts`` split the sweeps
between processes.  The 2026-12-25 run (d73d1fd against the energy-balance guard): 30
distinct sweeps of the 55 twin landscapes, every one identical, no ENERGY_IMBALANCE.
"""

import argparse
import json
import time

from hesa_optimizer_pkg.core import landscapes as LS
from hesa_optimizer_pkg.core.twin import DutyCycle, load_parameters, STUDY_DUTY_CYCLES
import numpy as np
import pandas as pd

COLUMNS = ('reason', 'eta_r', 'eta_load', 'c_pk_ns_per_m')


def twin_landscapes():
    """Yield (name, parameters, cycles) of every twin landscape of the suite."""
    for name, ls in sorted(LS.LANDSCAPES.items()):
        if ls.synthetic is not None or ls.needs_sweep:
            continue
        cycles = dict(STUDY_DUTY_CYCLES) if ls.cycles is None else {
            n: DutyCycle(float(a), float(f)) for n, (a, f) in ls.cycles.items()}
        yield name, load_parameters(**dict(ls.overrides)), cycles


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--old-paths', metavar='JSON', help='write the cache paths of this code')
    ap.add_argument('--compare', metavar='JSON', help='compare this code with those sweeps')
    ap.add_argument('--code', type=int, default=8, help='validity code to count (default 8)')
    ap.add_argument('--part', type=int, default=0)
    ap.add_argument('--parts', type=int, default=1)
    args = ap.parse_args(argv)
    if args.old_paths:
        paths = {name: str(LS.sweep_path(params, cycles))
                 for name, params, cycles in twin_landscapes()}
        with open(args.old_paths, 'w') as fh:
            json.dump(paths, fh, indent=1)
        print('%d landscapes, %d distinct sweeps' % (len(paths), len(set(paths.values()))))
        return 0
    old = json.load(open(args.compare))
    mine = set(sorted(set(old.values()))[args.part::args.parts])
    done = set()
    for name, params, cycles in twin_landscapes():
        if old.get(name) not in mine or old[name] in done:
            continue
        done.add(old[name])
        t0 = time.perf_counter()
        new, _ = LS.cached_sweep(params, cycles)
        before = pd.read_parquet(old[name])
        same = {c: bool(np.array_equal(before[c].to_numpy(), new[c].to_numpy()))
                for c in COLUMNS}
        print('%-60s code %d: %d  identical %s  (%.0f s)'
              % (name, args.code, int((new['reason'] == args.code).sum()),
                 all(same.values()) or same, time.perf_counter() - t0), flush=True)
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
