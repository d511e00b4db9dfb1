"""
Exhaustive sweep of the learning space (82,620 designs) on chosen duty cycles.

``run_sweep`` makes one row per design-cycle (design variables, cycle, every metric,
validity and its reason), written to Parquet; ``optimum_table`` gives per cycle the true
feasible optimum (max objective subject to c_pk <= c+; the objective is eta_r, the study's,
or eta_load) and ``robust_designs``, over the chosen cycles, the most robust designs (best
mean and best worst-case objective among designs feasible on every chosen cycle).  The
Parquet schema metadata holds the parameters' fingerprint (``hesa.parameters_fingerprint``),
the twin code's digest, the preset and the objective; ``default_output`` names where a
sweep is kept when no path is given (``data_dir('sweeps', '<fingerprint>.parquet')`` for the
six study cycles, a name of its own for any other set of cycles or a stride).  The
command line (``hesa sweep``) is ``hesa_twin_pkg.sweep_cli``, outside the core.
"""

from pathlib import Path
import sys

import numpy as np
import pandas as pd

from .batch import evaluate
from .catalogue import learning_space_grid, STUDY_DUTY_CYCLES
from .design import DESIGN_FIELDS, grid_designs
from .paths import atomic_output, sweep_file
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


def default_output(params, cycles=None, stride=1):
    """Return where a sweep of ``params`` on ``cycles`` goes without --output (sweep_file)."""
    return sweep_file(params.fingerprint(), cycles, stride)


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
    """Designs feasible on every cycle of ``df``: best mean ``objective`` and best worst case.

    Returns the two top-``top`` tables (columns ``mean_<objective>``, ``min_<objective>`` and
    the design) and the count of designs feasible on every cycle.
    """
    piv = df.pivot_table(index='design_id', columns='cycle', values=objective, observed=True)
    feas = df.pivot_table(index='design_id', columns='cycle', values='feasible',
                          aggfunc='all', observed=True).astype(bool)
    ok = feas.all(axis=1)
    piv = piv[ok]
    mean, worst = 'mean_' + objective, 'min_' + objective
    stats = pd.DataFrame({mean: piv.mean(axis=1), worst: piv.min(axis=1)})
    first = df[df['cycle'] == df['cycle'].cat.categories[0]].set_index('design_id')
    stats = stats.join(first[['bore_m', 'motor_displacement_m3', 'gear_ratio',
                              'torque_constant_nm_per_a']])
    return (stats.sort_values(mean, ascending=False).head(top),
            stats.sort_values(worst, ascending=False).head(top), int(ok.sum()))
