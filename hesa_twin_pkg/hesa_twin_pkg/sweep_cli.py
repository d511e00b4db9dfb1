"""
Evaluate the whole learning space on chosen duty cycles and print the optimum.

The command line of ``hesa sweep`` (also ``python -m hesa_twin_pkg.sweep_cli``):

    hesa sweep [--preset gear-motor] [--objective eta_load] [--params FILE]
        [--cycles C1 C2 ...] [--duty-cycle AMPLITUDE_MM FREQUENCY_HZ ...]
        [--output sweep.parquet] [--stride N] [--top N]

``--duty-cycle 30 1`` adds the sine cycle of 30 mm at 1 Hz, named ``30mm-1Hz`` in the table
(repeat it for more); with it, the study cycles are swept only when ``--cycles`` names them.

Writes the table of ``core.sweep.run_sweep`` to Parquet (without ``--output``: to
``data_dir('sweeps', '<fingerprint>.parquet')`` for the six study cycles, or a name with the
cycles' digest and the stride, ``core.paths.sweep_file``), then prints per cycle the true feasible
optimum and the most robust designs over the chosen cycles.  Units at this edge: bore in mm,
displacement in cc/rev.  The command line lives here, outside ``core``, so that a change to
it leaves the twin code's digest (and every cached sweep and k-fold pool) as it was.
"""

import argparse
import math
from pathlib import Path
import sys
import time

import pandas as pd

from .cli_arguments import bounded
from .core.catalogue import learning_space_grid, resolve_cycle, STUDY_DUTY_CYCLES
from .core.errors import CycleError
from .core.parameters import load_parameters, PRESET_RESOURCES
from .core.paths import check_output_file
from .core.sweep import default_output, OBJECTIVES, optimum_table, robust_designs, run_sweep


def _fmt_design(row):
    return ('D %5.1f mm  D_m %5.1f cc/rev  n_g %4.1f  k_t %.3f N m/A'
            % (row['bore_m'] * 1e3, row['motor_displacement_m3'] * 1e6, row['gear_ratio'],
               row['torque_constant_nm_per_a']))


def print_report(df, top=5, file=None, objective='eta_r'):
    """Print the optimum table, the robust designs and the validity counts."""
    file = sys.stdout if file is None else file
    tab = optimum_table(df, objective)
    print('Per-cycle feasible optimum (max %s s.t. c_pk <= c+):' % objective, file=file)
    with pd.option_context('display.width', 160, 'display.max_columns', 20,
                           'display.float_format', '{:.4f}'.format):
        print(tab.to_string(index=False, formatters={
            'bore_mm': '{:.1f}'.format, 'disp_cc': '{:.1f}'.format, 'n_g': '{:.1f}'.format,
            'k_t': '{:.3f}'.format, 'c_pk': '{:.0f}'.format, 'c_eq': '{:.0f}'.format}),
            file=file)
    best_mean, best_worst, n_all = robust_designs(df, top, objective)
    cycles = ', '.join(df['cycle'].cat.categories)
    print('\nRobust designs over %s (%d designs feasible on all), objective %s:'
          % (cycles, n_all, objective), file=file)
    print('  best mean %s:' % objective, file=file)
    for _, r in best_mean.iterrows():
        print('    %s  mean %.4f  worst %.4f'
              % (_fmt_design(r), r['mean_' + objective], r['min_' + objective]), file=file)
    print('  best worst-case %s:' % objective, file=file)
    for _, r in best_worst.iterrows():
        print('    %s  mean %.4f  worst %.4f'
              % (_fmt_design(r), r['mean_' + objective], r['min_' + objective]), file=file)
    counts = df['reason_name'].value_counts()
    print('\nValidity: ' + ', '.join('%s %d' % (k, v) for k, v in counts.items() if v),
          file=file)


def duty_cycles(ap, args):
    """Return {name: DutyCycle} of --cycles and --duty-cycle (catalogue units in, SI out)."""
    names = args.cycles if args.cycles is not None else (
        [] if args.duty_cycle else list(STUDY_DUTY_CYCLES))
    cycles = {name: STUDY_DUTY_CYCLES[name] for name in names}
    for amplitude_mm, frequency_hz in args.duty_cycle:
        if not (math.isfinite(amplitude_mm) and amplitude_mm > 0.0):
            ap.error('--duty-cycle %g %g: the amplitude must be a finite number > 0 mm'
                     % (amplitude_mm, frequency_hz))
        try:
            _, cycle = resolve_cycle('', amplitude_mm * 1e-3, frequency_hz)
        except CycleError as err:
            ap.error('--duty-cycle %g %g: %s' % (amplitude_mm, frequency_hz, err))
        cycles['%gmm-%gHz' % (amplitude_mm, frequency_hz)] = cycle
    return cycles


def main(argv=None):
    """Run the sweep the command line asks for, print its report; return the exit status."""
    ap = argparse.ArgumentParser(prog='hesa sweep', description=__doc__.split('\n\n')[0])
    ap.add_argument('--cycles', nargs='+', default=None, choices=list(STUDY_DUTY_CYCLES),
                    help='study duty cycles (default all six, or none with --duty-cycle)')
    ap.add_argument('--duty-cycle', nargs=2, action='append', default=[], type=float,
                    metavar=('AMPLITUDE_MM', 'FREQUENCY_HZ'),
                    help='another sine duty cycle, named like 30mm-1Hz (repeat for more)')
    ap.add_argument('--output', default=None,
                    help='Parquet file to write (default: sweeps/<parameters fingerprint>'
                    '.parquet in the data folder; other --cycles or a --stride add to the '
                    'name)')
    ap.add_argument('--params', default=None,
                    help='parameter file: packaged format, plain name: value, or a ROS '
                    'parameter file (its /hesa/twin section); default: the packaged preset')
    ap.add_argument('--preset', default=None, choices=list(PRESET_RESOURCES),
                    help="model preset (default: the file's, else study)")
    ap.add_argument('--objective', default='eta_r', choices=OBJECTIVES,
                    help='what the optimum table and the robust designs maximize')
    ap.add_argument('--top', type=bounded(int, 0), default=5, help='robust designs to list')
    ap.add_argument('--no-progress', action='store_true', help='no progress bar')
    ap.add_argument('--stride', type=bounded(int, 1), default=1,
                    help='evaluate every STRIDE-th design only (quick looks, tests)')
    args = ap.parse_args(argv)
    if args.output is not None:
        check_output_file(args.output)  # before the sweep, not after it
        if Path(args.output).suffix.lower() != '.parquet':
            # the table is Parquet whatever the name: a .csv name held Parquet bytes
            ap.error('--output %s: the sweep is written as Parquet, so its name ends in '
                     '.parquet (a CSV from it: pandas.read_parquet(F).to_csv(...))'
                     % args.output)
    cycles = duty_cycles(ap, args)
    params = load_parameters(args.params, preset=args.preset)
    stride = args.stride
    grid = learning_space_grid()[::stride]
    output = args.output
    if output is None:  # a sweep of fewer cycles or a stride never takes the full sweep's name
        output = default_output(params, cycles, stride)
    t0 = time.perf_counter()
    df = run_sweep(params, cycles, output, progress=not args.no_progress,
                   designs=grid, objective=args.objective)
    dt = time.perf_counter() - t0
    print('Evaluated %d design-cycles in %.1f s (preset %s, parameters %s) -> %s'
          % (len(df), dt, params.preset, params.fingerprint(), output))
    print_report(df, args.top, objective=args.objective)
    return 0


if __name__ == '__main__':
    sys.exit(main())
