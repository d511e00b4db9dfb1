"""
Calibrate twin parameters on rig runs: bounded least squares on force and electrical signals.

:func:`calibrate` (``hesa calibrate`` is thin over it) fits the named TwinParameters fields
to one or more rig runs with ``scipy.optimize.least_squares`` (trust-region reflective,
within bounds):

* data: per run, the first ``fit_periods`` steady periods (:mod:`validation` detects and
  judges them); the twin starts each evaluation in the state that repeats over the first of
  them (so a changed parameter also changes the start state), driven with the measured
  displacement and its Savitzky-Golay velocity;
* residuals, every sample of those periods: (F_twin - F_meas) / range(F_meas), and
  (I_twin - I_meas) / range(I_meas), (U_twin - U_meas) / range(U_meas) each weighted
  1/sqrt(2) (one electrical signal in all, measured on two channels). Every run weighs the
  same whatever its force level;
* unknowns scaled by their start values; bounds from :data:`BOUNDS` where known, else
  generic from the field's kind (a positive constant within /10..x10 of its start, an
  efficiency within (0.05, 1]);
* uncertainty: covariance s^2 (J^T J)^-1 at the solution, s^2 = sum r^2 / (m - n). Samples
  are not independent (filtered velocity, noise correlated through the reversals), so the
  standard errors are optimistic: read them as identifiability, not as confidence;
* identifiability warnings: a rank-deficient Jacobian (singular value < 1e-6 of the largest,
  columns scaled), |correlation| > 0.95, relative standard error > 20 %, or a parameter on
  its bound.

:func:`hesa_twin_pkg.core.parameters.save_parameters` writes the result as a ROS parameter
file (``/hesa/twin: ros__parameters: {...}``), atomically; ``load_parameters`` reads
either that form or the twin's own YAML form.
"""

from dataclasses import dataclass
import math
import os
import time

import numpy as np

from .recording import DESIGN_FIELDS, load_runs
from .signals import VELOCITY_WINDOW_S
from .validation import design_row_for, periodic_state, prepare, run_design, STEADY_TOLERANCE, \
    ValidationError

#: Physical bounds of the commonly fitted parameters (SI).
BOUNDS = {
    'motor_mechanical_efficiency': (0.3, 1.0),
    'motor_volumetric_efficiency': (0.3, 1.0),
    'check_valve_slope_pa_s_per_m3': (1e6, 1e10),
    'local_loss_coefficient': (0.0, 20.0),
    'hpa_precharge_pressure_pa': (5e4, None),     # upper: initial_pressure_pa
    'lpa_precharge_pressure_pa': (1e4, None),     # upper: initial_pressure_pa
    'polytropic_index': (1.0, 1.67),
    'fluid_density_kg_per_m3': (700.0, 1100.0),
    'fluid_kinematic_viscosity_m2_per_s': (1e-7, 1e-3),
    'pipe_roughness_m': (0.0, 1e-3),
}
#: Fields that are numerical settings, tables or design limits (c+, rated pressure), never
#: fitted.
NOT_FITTABLE = ('rod_table_bores_m', 'rod_table_diameters_m', 'local_loss_count',
                'check_valves_in_series', 'steady_state_tolerance', 'max_steady_state_periods',
                'min_steps_per_period', 'max_step_s', 'max_step_stiffness',
                'max_grid_refinements', 'rated_pressure_pa', 'min_gas_volume_fraction',
                'damping_bound_ns_per_m')
#: Default number of steady periods per run used by the fit.
FIT_PERIODS = 8
#: Warning thresholds.
MAX_CORRELATION = 0.95
MAX_RELATIVE_STDERR = 0.2


class CalibrationError(ValueError):
    """The fit cannot be set up (unknown parameter, no usable run, ...)."""


def parameter_bounds(params, name):
    """Return (low, high) for fitting field ``name`` (SI); CalibrationError if not fittable."""
    from hesa_twin_pkg.core import parameters as P
    names = tuple(params.as_dict())
    if name not in names:
        raise CalibrationError('unknown parameter %r (fittable: numeric fields of '
                               'TwinParameters, e.g. %s)' % (name, ', '.join(sorted(BOUNDS))))
    value = getattr(params, name)
    if name in NOT_FITTABLE or not isinstance(value, float):
        raise CalibrationError('%s is a table, a count, a numerical setting or a design '
                               'limit: it is not fitted' % name)
    low, high = BOUNDS.get(name, (None, None))
    if name in ('hpa_precharge_pressure_pa', 'lpa_precharge_pressure_pa'):
        high = params.initial_pressure_pa
    if low is None or high is None:
        if name in getattr(P, '_UNIT_INTERVAL', ()):
            g_low, g_high = 0.05, 1.0
        elif name in getattr(P, '_NON_NEGATIVE', ()):
            g_low, g_high = 0.0, max(10.0 * abs(value), 1.0)
        else:   # positive constants
            g_low, g_high = abs(value) / 10.0, abs(value) * 10.0 if value else 1.0
        low = g_low if low is None else low
        high = g_high if high is None else high
    return float(low), float(high)


@dataclass
class _Run:
    prep: object
    bag: str
    first: int
    last: int
    idx: np.ndarray       # samples of the fitted periods, relative to the first period start
    f: np.ndarray
    i: np.ndarray
    u: np.ndarray
    scales: tuple


def _runs(bags, fit_periods, window_s, steady_tolerance):
    runs, skipped = [], []
    for bag in bags:
        for record in load_runs(bag):
            prep = prepare(record, window_s, steady_tolerance)
            if not prep.usable:
                skipped.append('%s run %d: no steady period' % (bag, record.info.run_id))
                continue
            chosen = prep.usable[:fit_periods]
            # keep consecutive periods only (the twin runs through them without a restart)
            cons = [chosen[0]]
            for k in chosen[1:]:
                if k != cons[-1] + 1:
                    break
                cons.append(k)
            a = prep.periods[cons[0]][0]
            b = prep.periods[cons[-1]][1]
            sl = slice(a, b + 1)
            f, i, u = prep.f[sl], prep.current[sl], prep.voltage[sl]
            scales = (float(np.ptp(f)) or 1.0, float(np.ptp(i)) or 1.0, float(np.ptp(u)) or 1.0)
            runs.append(_Run(prep, str(bag), cons[0], cons[-1], np.arange(b + 1 - a), f, i, u,
                             scales))
    if not runs:
        raise CalibrationError('no run with a steady period to fit (%s)'
                               % '; '.join(skipped) if skipped else 'no runs')
    return runs, skipped


def _simulate_run(params, run):
    from hesa_twin_pkg.core.model import simulate
    prep = run.prep
    row = design_row_for(prep.record.info, params)
    a, b = prep.periods[run.first]
    sl = slice(a, b + 1)
    state = periodic_state(params, row, prep.t[sl], prep.z[sl], prep.v[sl])
    stop = prep.periods[run.last][1] + 1
    ts = simulate(params, row, prep.t[a:stop], prep.z[a:stop], prep.v[a:stop],
                  initial_state=state)
    if not ts.valid:
        raise ValidationError(ts.reason_text)
    return ts, row


def _residuals(params, runs):
    parts = []
    w_e = 1.0 / math.sqrt(2.0)
    for run in runs:
        ts, row = _simulate_run(params, run)
        f_s, i_s, u_s = run.scales
        parts.append((ts.f_d_n - run.f) / f_s)
        parts.append(w_e * (ts.current_a - run.i) / i_s)
        parts.append(w_e * (ts.current_a * row[5] - run.u) / u_s)
    return np.concatenate(parts)


def _summary(params, runs):
    """Per-signal normalized RMS residuals over the fitted samples (all runs pooled)."""
    f2 = i2 = n = 0.0
    for run in runs:
        ts, row = _simulate_run(params, run)
        f2 += np.sum(((ts.f_d_n - run.f) / run.scales[0]) ** 2)
        i2 += np.sum(((ts.current_a - run.i) / run.scales[1]) ** 2)
        n += run.f.size
    return {'force_nrmse': math.sqrt(f2 / n), 'current_nrmse': math.sqrt(i2 / n)}


def calibrate(bags, names, params, fit_periods=FIT_PERIODS, window_s=VELOCITY_WINDOW_S,
              steady_tolerance=STEADY_TOLERANCE, max_nfev=200):
    """
    Fit ``names`` (TwinParameters fields) to every run of ``bags``, starting from ``params``.

    Returns a JSON-ready dict: parameters {name: {value, stderr, start, low, high}},
    correlation (list of rows, order of ``names``), residual_before / residual_after (RMS of
    the scaled residual vector) with per-signal detail, warnings (list of sentences),
    identifiable (bool), runs, evaluations, wall_s; and 'params' (the fitted
    TwinParameters object, not JSON).
    """
    from scipy.optimize import least_squares
    from hesa_twin_pkg.core.parameters import ParameterError
    names = list(dict.fromkeys(names))
    if not names:
        raise CalibrationError('name at least one parameter to fit (--fit NAME ...)')
    seen = {}
    for bag in bags:    # every run weighs the same: the same bag twice would weigh double
        key = os.path.realpath(bag)
        if key in seen:
            raise CalibrationError('%s is given twice (as %s and %s): each bag once'
                                   % (key, seen[key], bag))
        seen[key] = bag
    bounds = [parameter_bounds(params, n) for n in names]
    start = np.array([float(getattr(params, n)) for n in names])
    for n, x, (lo, hi) in zip(names, start, bounds):
        if not lo <= x <= hi:
            raise CalibrationError('%s starts at %g, outside its bounds [%g, %g]'
                                   % (n, x, lo, hi))
    scale = np.where(start != 0, np.abs(start), [max(hi, 1e-12) for lo, hi in bounds])
    runs, skipped = _runs(bags, fit_periods, window_s, steady_tolerance)
    for name in names:
        if name in DESIGN_FIELDS and all(run_design(run.prep.record.info)[name]
                                         for run in runs):
            raise CalibrationError(
                '%s is given by the design of every run (/hesa/rig/run), so no fit can change '
                'it; it is fitted only from runs that leave it 0 (not recorded)' % name)
    started = time.monotonic()
    count = [0]

    def make(x):
        return params.replace(**{n: float(v) for n, v in zip(names, x * scale)})

    def fun(x):
        count[0] += 1
        try:
            return _residuals(make(x), runs)
        except (ValidationError, ParameterError):
            return np.full(m_size, 10.0)

    r0 = _residuals(params, runs)
    m_size = r0.size
    lo = np.array([b[0] for b in bounds]) / scale
    hi = np.array([b[1] for b in bounds]) / scale
    x0 = np.clip(start / scale, lo + 1e-9 * (hi - lo), hi - 1e-9 * (hi - lo))
    fit = least_squares(fun, x0, bounds=(lo, hi), method='trf', x_scale=1.0,
                        diff_step=1e-5, max_nfev=max_nfev, xtol=1e-10, ftol=1e-10,
                        gtol=1e-10)
    fitted = make(fit.x)
    values = fit.x * scale
    jac = fit.jac / scale   # d r / d theta (physical units)
    dof = max(m_size - len(names), 1)
    s2 = float(np.sum(fit.fun ** 2) / dof)
    warnings = []
    # identifiability on the scaled Jacobian (columns normalised)
    col = np.linalg.norm(fit.jac, axis=0)
    sv = np.linalg.svd(fit.jac / np.where(col > 0, col, 1.0), compute_uv=False)
    rank_ok = bool(np.all(col > 0) and sv[-1] > 1e-6 * sv[0])
    if not rank_ok:
        dead = [n for n, c in zip(names, col) if not c > 0]
        warnings.append('the runs do not determine %s: the residuals do not change with them'
                        % ', '.join(dead) if dead else
                        'the Jacobian is rank-deficient: some combination of %s does not '
                        'change the residuals' % ', '.join(names))
    try:
        cov = s2 * np.linalg.pinv(jac.T @ jac) if not rank_ok else s2 * np.linalg.inv(
            jac.T @ jac)
    except np.linalg.LinAlgError:
        cov = np.full((len(names), len(names)), np.inf)
        rank_ok = False
    stderr = np.sqrt(np.clip(np.diag(cov), 0, None))
    with np.errstate(divide='ignore', invalid='ignore'):
        corr = cov / np.outer(stderr, stderr)
    corr = np.where(np.isfinite(corr), corr, 0.0)
    np.fill_diagonal(corr, 1.0)
    for a in range(len(names)):
        for b in range(a + 1, len(names)):
            if abs(corr[a, b]) > MAX_CORRELATION:
                warnings.append('%s and %s are not separately identifiable from these runs '
                                '(correlation %.3f)' % (names[a], names[b], corr[a, b]))
    for n, v, s, (blo, bhi) in zip(names, values, stderr, bounds):
        if v and s / abs(v) > MAX_RELATIVE_STDERR:
            warnings.append('%s is poorly determined (relative standard error %.0f %%)'
                            % (n, 100 * s / abs(v)))
        if np.isclose(v, blo, rtol=1e-6, atol=0) or np.isclose(v, bhi, rtol=1e-6, atol=0):
            warnings.append('%s ended on its bound (%g): the fit wants it beyond' % (n, v))
    before = _summary(params, runs)
    after = _summary(fitted, runs)
    return {
        'parameters': {n: {'value': float(v), 'stderr': float(s), 'start': float(x),
                           'low': b[0], 'high': b[1]}
                       for n, v, s, x, b in zip(names, values, stderr, start, bounds)},
        'correlation': [[float(c) for c in row] for row in corr],
        'correlation_names': names,
        'residual_before': float(np.sqrt(np.mean(r0 ** 2))),
        'residual_after': float(np.sqrt(np.mean(fit.fun ** 2))),
        'residual_detail_before': before, 'residual_detail_after': after,
        'identifiable': rank_ok and not any('identifiable' in w or 'poorly' in w
                                            for w in warnings),
        'warnings': warnings,
        'runs': [{'bag': r.bag, 'run_id': int(r.prep.record.info.run_id),
                  'test_name': r.prep.record.info.test_name,
                  'periods_fitted': r.last - r.first + 1, 'samples': int(r.f.size)}
                 for r in runs],
        'skipped': skipped,
        'evaluations': int(count[0]), 'optimizer_status': int(fit.status),
        'optimizer_message': str(fit.message), 'wall_s': time.monotonic() - started,
        'parameters_fingerprint': fitted.fingerprint(),
        'params': fitted,
    }
