"""Where a sweep's time goes: design-rows solved per RK4 grid size, for a sample of designs.

Usage: python docs/experiments/grid_refinement_work.py PARAMS.yaml [--designs 4000]

The twin solves every design-cycle on its base grid, then again on doubled grids while its
step stiffness is above ``max_step_stiffness`` (and once more near that limit, the grid
convergence check).  This script counts the rows each grid size solved, over a random
sample of the learning space on the study's cycles, and prints the work in base-grid rows
(a row on a grid k times finer counts k).  Row counts are deterministic; the seconds are
wall time and depend on the machine's load.
"""
import argparse
import collections
import time

from hesa_twin_pkg.core import batch
from hesa_twin_pkg.core import sweep
from hesa_twin_pkg.core.parameters import load_parameters
from hesa_twin_pkg.core.physics import steps_per_period
import numpy as np


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('params', help='a hesa sweep --params YAML file')
    ap.add_argument('--designs', type=int, default=4000, help='designs sampled (seed 0)')
    args = ap.parse_args(argv)
    params = load_parameters(args.params)
    rows = collections.Counter()
    solve = batch._run

    def counting(p, designs, bidx, tab, out, rc, block):
        rows[tab.n_steps] += designs.shape[0]
        return solve(p, designs, bidx, tab, out, rc, block)

    grid = sweep.learning_space_grid()
    pick = np.random.default_rng(0).choice(len(grid), min(args.designs, len(grid)),
                                           replace=False)
    batch._run = counting
    try:
        t0 = time.perf_counter()
        sweep.run_sweep(params, list(sweep.STUDY_DUTY_CYCLES), progress=False,
                        designs=grid[pick])
        seconds = time.perf_counter() - t0
    finally:
        batch._run = solve
    # the first pass solves every sampled design once per cycle on that cycle's base grid
    first = sum(len(pick) * steps_per_period(params, c.frequency_hz)
                for c in sweep.STUDY_DUTY_CYCLES.values())
    work = sum(n * r for n, r in rows.items())
    print('%s (R_ex %g Ohm): rows per grid size %s' % (
        args.params, params.external_resistance_ohm, {n: rows[n] for n in sorted(rows)}))
    print('work: %.2f x the first pass; %.1f s wall' % (work / first, seconds))


if __name__ == '__main__':
    main()
