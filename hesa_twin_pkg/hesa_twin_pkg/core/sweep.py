"""
Exhaustive sweep of the learning space (82,620 designs) on chosen duty cycles.

    python -m hesa_twin_pkg.core.sweep [--preset gear-motor] [--objective eta_load] \
        [--params FILE] [--cycles C1 C2 ...] [--output sweep.parquet]

Writes one row per design-cycle (design variables, cycle, every metric, validity
and its reason) to Parquet, then prints per cycle the true feasible optimum
(max objective subject to c_pk <= c+; the objective is eta_r, the study's, or
eta_load) and, over the chosen cycles, the most robust designs (best mean and
best worst-case objective among designs feasible on every chosen cycle).  Units
at the edges: bore in mm, displacement in cc/rev.  The Parquet schema metadata
holds the parameters' fingerprint (``hesa.parameters_fingerprint``), the preset
and the objective; without ``--output`` the table goes to
``data_dir('sweeps', '<fingerprint>.parquet')``.
"""

import argparse
from pathlib import Path
import sys
import time

import numpy as np
import pandas as pd

from .batch import evaluate
from .catalogue import learning_space_grid, STUDY_DUTY_CYCLES
from .design import DESIGN_FIELDS, grid_designs
from .parameters import load_parameters, PRESET_RESOURCES
from .paths import atomic_output, check_output_file, data_dir
from .revision import code_fingerprint, CODE_FINGERPRINT_KEY
from .validity import Validity

#: objectives a sweep can optimize (BatchResult metrics)
OBJECTIVES = ('eta_r', 'eta_load')
#: schema-metadata keys of a sweep's Parquet file
FINGERPRINT_KEY = 'hesa.parameters_fingerprint'
PRESET_KEY = 'hesa.preset'
OBJECTIVE_KEY = 'hesa.objective'

METRIC_COLUMNS = ('eta_r', 'eta_load', 'e_mech_j', 'e_ele_j', 'e_load_j', 'p_mech_mean_w',
                  'p_ele_mean_w', 'p_load_mean_w', 'c_pk_ns_per_m', 'c_eq_ns_per_m',
                  'peak_force_n', 'max_pressure_pa', 'periods')


def _progress_bar(total, enabled):
    if not enabled:
        return None, None
    from tqdm import tqdm
    bar = tqdm(total=total, unit='design-cycle', unit_scale=True, file=sys.stderr)
    state = {'done': 0}

    def cb(done, _total):
        bar.update(done - state['done'])
        state['done'] = done
    return cb, bar


def default_output(params):
    """Return where a sweep of ``params`` goes without --output (looked up by fingerprint)."""
    return data_dir('sweeps', '%s.parquet' % params.fingerprint())


def write_parquet(df, path, params, objective='eta_r'):
    """Write ``df`` atomically, with the parameters' fingerprint in the schema metadata."""
    import pyarrow as pa
    import pyarrow.parquet as pq
    table = pa.Table.from_pandas(df, preserve_index=False)
    meta = dict(table.schema.metadata or {})
    meta.update({FINGERPRINT_KEY.encode(): params.fingerprint().encode(),
                 CODE_FINGERPRINT_KEY.encode(): code_fingerprint().encode(),
                 PRESET_KEY.encode(): params.preset.encode(),
                 OBJECTIVE_KEY.encode(): objective.encode()})
    table = table.replace_schema_metadata(meta)
    path = Path(path)
    with atomic_output(path) as tmp:
        pq.write_table(table, tmp)
    return path


def read_fingerprint(path, key=FINGERPRINT_KEY):
    """
    Return the parameters fingerprint recorded in a sweep's Parquet file (or None).

    ``key=CODE_FINGERPRINT_KEY`` returns the twin code's digest that made it instead (None
    for a sweep written before sweeps recorded it).
    """
    import pyarrow.parquet as pq
    meta = pq.read_schema(path).metadata or {}
    value = meta.get(key.encode())
    return value.decode() if value is not None else None


def run_sweep(params, cycles, output_path=None, progress=True, designs=None,
              objective='eta_r'):
    """
    Evaluate every learning-space design on ``cycles``.

    ``cycles``: mapping name -> DutyCycle, or a sequence of names of
    STUDY_DUTY_CYCLES.  ``designs``: optional (N, 4) grid subset (default all).
    Returns the long-format DataFrame (also written to ``output_path`` as Parquet
    when given).
    """
    if not hasattr(cycles, 'items'):
        cycles = {name: STUDY_DUTY_CYCLES[name] for name in cycles}
    names = list(cycles)
    grid = learning_space_grid() if designs is None else np.asarray(designs, dtype=float)
    rows = grid_designs(params, grid)
    cb, bar = _progress_bar(rows.shape[0] * len(names), progress)
    try:
        res = evaluate(params, rows, [cycles[n] for n in names], progress=cb)
    finally:
        if bar is not None:
            bar.close()
    n = rows.shape[0]
    frames = []
    for j, name in enumerate(names):
        cyc = cycles[name]
        data = {'design_id': np.arange(n)}
        for k, field in enumerate(DESIGN_FIELDS):
            data[field] = rows[:, k]
        data['cycle'] = name
        data['amplitude_m'] = cyc.amplitude_m
        data['frequency_hz'] = cyc.frequency_hz
        for col in METRIC_COLUMNS:
            data[col] = getattr(res, col)[:, j]
        data['feasible'] = res.feasible[:, j]
        data['valid'] = res.valid[:, j]
        data['reason'] = res.reason[:, j]
        frames.append(pd.DataFrame(data))
    df = pd.concat(frames, ignore_index=True)
    df['cycle'] = pd.Categorical(df['cycle'], categories=names)
    df['reason_name'] = pd.Categorical([Validity(int(c)).name for c in df['reason']],
                                       categories=[v.name for v in Validity])
    if output_path is not None:
        write_parquet(df, output_path, params, objective)
    return df


def _fmt_design(row):
    return ('D %5.1f mm  D_m %5.1f cc/rev  n_g %4.1f  k_t %.3f N m/A'
            % (row['bore_m'] * 1e3, row['motor_displacement_m3'] * 1e6, row['gear_ratio'],
               row['torque_constant_nm_per_a']))


def optimum_table(df, objective='eta_r'):
    """Per cycle: the feasible design of max ``objective`` (a DataFrame, one row per cycle)."""
    out = []
    for name in df['cycle'].cat.categories:
        sub = df[(df['cycle'] == name) & df['feasible']]
        n_valid = int((df['valid'] & (df['cycle'] == name)).sum())
        if sub.empty:
            out.append({'cycle': name, 'n_valid': n_valid, 'n_feasible': 0})
            continue
        best = sub.loc[sub[objective].idxmax()]
        out.append({'cycle': name, 'bore_mm': best['bore_m'] * 1e3,
                    'disp_cc': best['motor_displacement_m3'] * 1e6,
                    'n_g': best['gear_ratio'], 'k_t': best['torque_constant_nm_per_a'],
                    'eta_r': best['eta_r'], 'eta_load': best['eta_load'],
                    'c_pk': best['c_pk_ns_per_m'], 'c_eq': best['c_eq_ns_per_m'],
                    'n_valid': n_valid, 'n_feasible': len(sub)})
    return pd.DataFrame(out)


def robust_designs(df, top=5, objective='eta_r'):
    """Designs feasible on every cycle of ``df``: best mean ``objective`` and best worst case."""
    piv = df.pivot_table(index='design_id', columns='cycle', values=objective, observed=True)
    feas = df.pivot_table(index='design_id', columns='cycle', values='feasible',
                          aggfunc='all', observed=True).astype(bool)
    ok = feas.all(axis=1)
    piv = piv[ok]
    stats = pd.DataFrame({'mean_eta_r': piv.mean(axis=1), 'min_eta_r': piv.min(axis=1)})
    first = df[df['cycle'] == df['cycle'].cat.categories[0]].set_index('design_id')
    stats = stats.join(first[['bore_m', 'motor_displacement_m3', 'gear_ratio',
                              'torque_constant_nm_per_a']])
    return (stats.sort_values('mean_eta_r', ascending=False).head(top),
            stats.sort_values('min_eta_r', ascending=False).head(top), int(ok.sum()))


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
              % (_fmt_design(r), r['mean_eta_r'], r['min_eta_r']), file=file)
    print('  best worst-case %s:' % objective, file=file)
    for _, r in best_worst.iterrows():
        print('    %s  mean %.4f  worst %.4f'
              % (_fmt_design(r), r['mean_eta_r'], r['min_eta_r']), file=file)
    counts = df['reason_name'].value_counts()
    print('\nValidity: ' + ', '.join('%s %d' % (k, v) for k, v in counts.items() if v),
          file=file)


def main(argv=None):
    ap = argparse.ArgumentParser(prog='hesa sweep', description=__doc__.split('\n\n')[0])
    ap.add_argument('--cycles', nargs='+', default=list(STUDY_DUTY_CYCLES),
                    choices=list(STUDY_DUTY_CYCLES), help='duty cycles (default all six)')
    ap.add_argument('--output', default=None,
                    help='Parquet file to write (default: sweeps/<parameters fingerprint>'
                    '.parquet in the data folder)')
    ap.add_argument('--params', default=None,
                    help='parameter file: packaged format, plain name: value, or a ROS '
                    'parameter file (its /hesa/twin section); default: the packaged preset')
    ap.add_argument('--preset', default=None, choices=list(PRESET_RESOURCES),
                    help="model preset (default: the file's, else study)")
    ap.add_argument('--objective', default='eta_r', choices=OBJECTIVES,
                    help='what the optimum table and the robust designs maximize')
    ap.add_argument('--top', type=int, default=5, help='robust designs to list')
    ap.add_argument('--no-progress', action='store_true', help='no progress bar')
    ap.add_argument('--stride', type=int, default=1,
                    help='evaluate every STRIDE-th design only (quick looks, tests)')
    args = ap.parse_args(argv)
    if args.output is not None:
        check_output_file(args.output)  # before the sweep, not after it
    params = load_parameters(args.params, preset=args.preset)
    stride = max(1, args.stride)
    grid = learning_space_grid()[::stride]
    output = args.output
    if output is None:
        output = default_output(params)
        if stride > 1:  # a partial table never takes the full sweep's name
            output = output.with_name('%s-stride%d.parquet' % (params.fingerprint(), stride))
    t0 = time.perf_counter()
    df = run_sweep(params, args.cycles, output, progress=not args.no_progress,
                   designs=grid, objective=args.objective)
    dt = time.perf_counter() - t0
    print('Evaluated %d design-cycles in %.1f s (preset %s, parameters %s) -> %s'
          % (len(df), dt, params.preset, params.fingerprint(), output))
    print_report(df, args.top, objective=args.objective)
    return 0


if __name__ == '__main__':
    sys.exit(main())
