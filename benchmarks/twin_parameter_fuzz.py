#!/usr/bin/env python3
r"""
Fuzz of the twin's parameters: each physical constant at extreme multiples, one at a time.

For every field of ``TwinParameters`` (the numerical settings and the rod table aside) at
each multiple (a zero field takes 1e-6 for 0.1 and 1.0 for 10), the twin evaluates a fixed
sample of learning-space designs on the six study cycles and prints: valid design-cycles,
the largest eta_r, the largest relative energy-balance residual of a valid result, the
counts of the numerical invalid codes, and ``<<<`` where a valid result has eta_r outside
[0, 1] or a residual above 1e-3 (a made-up result), or a numerical code appears (since the
energy-balance guard a made-up result shows as ENERGY_IMBALANCE).  Values the loader refuses
are printed with its reason.  The 2026-12-25 run found the Coulomb stall (docs/twin-model.md,
stiffness guard); after the guard, 0.1x / 3x / 10x of both presets flag no ENERGY_IMBALANCE
and the largest valid residual is 1.0e-5 (gear-motor, hpa_volume_m3 0.1x)::

    python benchmarks/twin_parameter_fuzz.py [--preset gear-motor] [--multiples 0.1,3,10]
        [--only NAME,...] [--designs 400] [--base NAME=VALUE ...]

``--base`` sets fields of the starting parameters (numerical settings too), e.g. the grid
loosened below the designs' stiffness that the energy-balance guard was measured on::

    python benchmarks/twin_parameter_fuzz.py --only gearbox_drag_torque_nm --multiples 10 \
        --base min_steps_per_period=16 max_step_s=0.05 max_step_stiffness=1000 \
        max_grid_refinements=0 [energy_balance_tolerance=1e9]
"""

import argparse
import dataclasses
import sys
import time

from hesa_twin_pkg.core import parameters as P
from hesa_twin_pkg.core.batch import evaluate
from hesa_twin_pkg.core.catalogue import learning_space_grid, STUDY_DUTY_CYCLES
from hesa_twin_pkg.core.design import grid_designs
from hesa_twin_pkg.core.validity import Validity
import numpy as np

#: numerical settings and tables: not physical constants to fuzz
SKIP = {'preset', 'rod_table_bores_m', 'rod_table_diameters_m', 'bore_m',
        'steady_state_tolerance', 'max_steady_state_periods', 'min_steps_per_period',
        'max_step_s', 'max_step_stiffness', 'max_grid_refinements', 'stiffness_check_threshold',
        'grid_convergence_tolerance', 'energy_balance_tolerance',
        'reference_torque_constant_nm_per_a',
        'reference_internal_resistance_ohm'}
NUMERICAL = ('NON_FINITE', 'NOT_CONVERGED', 'TOO_STIFF', 'ENERGY_IMBALANCE', 'INVALID_DESIGN')


def check(params, designs, cycles):
    """Return one line about ``params`` on the designs and cycles, and whether it is flagged."""
    t0 = time.perf_counter()
    res = evaluate(params, grid_designs(params, designs), cycles)
    ok = res.valid
    codes = {Validity(c).name: int((res.reason == c).sum()) for c in np.unique(res.reason)}
    numerical = {k: v for k, v in codes.items() if k in NUMERICAL}
    resid = np.abs(res.energy_residual()[ok]) if ok.any() else np.zeros(1)
    eta = res.eta_r[ok] if ok.any() else np.zeros(1)
    flagged = bool(numerical or resid.max() > 1e-3 or eta.max() > 1.0 or eta.min() < 0.0)
    line = 'valid %5d/%d  max eta_r %.4f (%d above 1)  max residual %.1e  %s  (%.1f s)%s' % (
        ok.sum(), ok.size, eta.max(), (eta > 1.0).sum(), resid.max(), numerical or '',
        time.perf_counter() - t0, '  <<<' if flagged else '')
    return line, flagged


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--preset', default='study')
    ap.add_argument('--multiples', default='0,0.1,10',
                    help='comma-separated factors applied to each field (default 0,0.1,10)')
    ap.add_argument('--only', default=None, help='comma-separated field names')
    ap.add_argument('--designs', type=int, default=400, help='sampled designs (seed 0)')
    ap.add_argument('--base', nargs='*', default=[], metavar='NAME=VALUE',
                    help='fields of the starting parameters (SI; numerical settings too)')
    args = ap.parse_args(argv)
    overrides = {}
    for item in args.base:
        name, _, text = item.partition('=')
        overrides[name] = float(text) if '.' in text or 'e' in text.lower() else int(text)
    grid = learning_space_grid()
    designs = grid[np.random.default_rng(0).choice(len(grid), args.designs, replace=False)]
    cycles = list(STUDY_DUTY_CYCLES.values())
    base = P.load_parameters(preset=args.preset, **overrides)
    only = set(args.only.split(',')) if args.only else None
    line, _ = check(base, designs, cycles)
    print('%-58s %s' % ('preset ' + args.preset, line), flush=True)
    flagged = 0
    for f in dataclasses.fields(base):
        if f.name in SKIP or (only and f.name not in only):
            continue
        value = getattr(base, f.name)
        for m in (float(x) for x in args.multiples.split(',')):
            new = value * m if value != 0 else {0.0: 0.0, 0.1: 1e-6, 10.0: 1.0}.get(m, m)
            if isinstance(value, int) and not isinstance(value, bool):
                new = int(round(new))
            label = '%s=%r' % (f.name, new)
            try:
                params = P.load_parameters(preset=args.preset, **{**overrides, f.name: new})
            except P.ParameterError as err:
                print('%-58s refused: %s' % (label, err), flush=True)
                continue
            line, bad = check(params, designs, cycles)
            flagged += bad
            print('%-58s %s' % (label, line), flush=True)
    print('%d flagged' % flagged)
    return 0


if __name__ == '__main__':
    sys.exit(main())
