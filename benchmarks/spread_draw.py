"""Time one spread restart draw (10 particles, 64 draws each) after many evaluations.

Prints the KD-tree draw (`operators.spread_indices`) against a brute-force search over
every evaluated design, side by side in one run, and checks that both pick the same
designs:

    python benchmarks/spread_draw.py --evaluated 80000
"""

import argparse
from pathlib import Path
import sys
import time

from hesa_optimizer_pkg.core import operators as ops
import numpy as np

# the brute-force reference the tests compare against (one definition for both)
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'hesa_optimizer_pkg' / 'test'))

from spread_reference import spread_brute_force  # noqa: E402,I100


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--evaluated', type=int, default=80_000, help='designs evaluated so far')
    ap.add_argument('--repeats', type=int, default=3)
    args = ap.parse_args()
    shape = np.array([6, 10, 81, 17])
    data = np.random.default_rng(0)
    taken = np.stack([data.integers(0, s, size=args.evaluated) for s in shape], axis=1)
    times = {'kd-tree': [], 'brute force': []}
    for r in range(args.repeats):
        t = time.perf_counter()
        a = ops.spread_indices(np.random.default_rng(r), shape, 10, taken, 64)
        times['kd-tree'].append(time.perf_counter() - t)
        t = time.perf_counter()
        b = spread_brute_force(np.random.default_rng(r), shape, 10, taken, 64)
        times['brute force'].append(time.perf_counter() - t)
        assert np.array_equal(a, b), 'the two draws differ'
    kd, bf = (min(times[k]) for k in ('kd-tree', 'brute force'))
    print('evaluated %d: kd-tree %.4f s, brute force %.3f s per restart draw (best of %d); '
          'ratio %.0fx; same picks' % (args.evaluated, kd, bf, args.repeats, bf / kd))


if __name__ == '__main__':
    main()
