"""
Twin vs rig: drive the twin with a measured displacement and compare, per steady period.

Pipeline for one run (:func:`validate_record`, the verb ``hesa validate`` is thin over it):

1. velocity v from the measured displacement by the Savitzky-Golay derivative of
   :mod:`~hesa_rig_pkg.core.signals` (the same filter everywhere); periods that touch its
   one-sided end windows are not compared;
2. periods detected from the displacement (:func:`detect_periods`): zero up-crossings of
   z - median(z) with hysteresis for a sine (intervals within 25 % of the command's period
   when the command is known), else the repetition period of z from its autocorrelation;
3. steadiness judged from the measured force (:func:`steady_flags`): a period is steady when
   its force loop, resampled on a phase grid, repeats in its neighbours (relative RMS
   difference below ``steady_tolerance``) and its energy changes by less than it;
4. the twin starts in a consistent state (:func:`periodic_state`): the state (V_h, Q_m) that
   repeats over the first steady period (Newton on the twin's period map, driven with the
   measured z and v), then runs through the rest of the record; a run without periods starts
   the twin at rest if the record starts at rest, else from the initial state fitted to its
   first seconds of force. A from-rest transient is never compared with a steady measurement;
5. metrics per steady period (:func:`period_metrics`) and per run.

Metrics (per period, and per run over its steady periods):

* ``force_nrmse``: RMS(F_twin - F_meas) / (max F_meas - min F_meas);
* ``peak_force_error``: (max|F_twin| - max|F_meas|) / max|F_meas|;
* ``energy_per_cycle_error``: (E_twin - E_meas) / E_meas, E = loop area = integral F v dt;
* ``c_pk_measured``, ``c_pk_twin``: max|F| / max|v| (N s/m);
* ``eta_measured``, ``eta_twin``: integral of the load power U I (twin: I^2 R_ex) over the
  integral of F v (eta_load of the twin).

Reusable by the tracking twin and the Rerun bridge: :func:`period_metrics`,
:func:`detect_periods`, :func:`steady_flags`, :func:`periodic_state`, :func:`design_row_for`.
"""

from dataclasses import dataclass, field
import math

import numpy as np

from .recording import DESIGN_FIELDS, load_runs
from .signals import sample_rate_hz, SignalError, velocity, VELOCITY_POLYORDER, \
    VELOCITY_WINDOW_S, window_samples

#: Default steadiness tolerance (relative RMS difference of consecutive force loops).
STEADY_TOLERANCE = 0.01
#: Phase points on which consecutive force loops are compared.
PHASE_POINTS = 256


class ValidationError(ValueError):
    """A run cannot be compared with the twin (no steady period, the twin left validity...)."""


def run_design(info):
    """
    Return {DESIGN_FIELDS name: SI value} a RunInfo itself sets; 0.0 where it sets none.

    A non-zero ``info.external_resistance_ohm`` is the load of the test (over the Design's).
    """
    design = info.design if info is not None else {}
    given = {name: float(design.get(name, 0.0) or 0.0) for name in DESIGN_FIELDS}
    if info is not None and info.external_resistance_ohm > 0:
        given['external_resistance_ohm'] = float(info.external_resistance_ohm)
    return given


def design_row_for(info, params):
    """
    Return the (8,) SI design row of a RunInfo: its own values, the others from ``params``.

    R_i at 0 follows k_t by the spec's coupling (``params``' own R_i at its own k_t).
    """
    from hesa_twin_pkg.core.design import coupled_internal_resistance_ohm
    given = run_design(info)
    row = np.array([given[name] or getattr(params, name) for name in DESIGN_FIELDS],
                   dtype=float)
    if not given['internal_resistance_ohm']:
        kt = row[DESIGN_FIELDS.index('torque_constant_nm_per_a')]
        row[DESIGN_FIELDS.index('internal_resistance_ohm')] = (
            params.internal_resistance_ohm if kt == params.torque_constant_nm_per_a
            else coupled_internal_resistance_ohm(kt, params))
    return row


def smoothed_displacement(t, z, window_s=VELOCITY_WINDOW_S, polyorder=VELOCITY_POLYORDER):
    """
    Return z smoothed by the velocity's own Savitzky-Golay filter (deriv 0).

    The twin interpolates z between samples by a cubic Hermite spline through (z, v); its
    mid-step slope is 1.5 (z1 - z0) / h - (v0 + v1) / 4, so raw LVDT noise (3 um at 1 kHz)
    would reach the RK4 mid stages as ~6 mm/s of velocity noise, which |Q_p| = A |v|
    rectifies into a +0.3 % flow bias. Smoothing z with the same filter as v keeps the two
    consistent (the filter passes the 0.5-10 Hz motion unchanged).
    """
    from scipy.signal import savgol_filter
    n = window_samples(sample_rate_hz(t), window_s, polyorder)
    return savgol_filter(np.asarray(z, dtype=float), n, polyorder, mode='interp')


#: Half-width of the local cubic fit that places stroke reversals [s] (at most 20 % of
#: the time between reversals).
REVERSAL_HALF_WINDOW_S = 0.08


def refine_reversals(t, z, v, half_window_s=REVERSAL_HALF_WINDOW_S):
    """
    Return v with each stroke reversal placed by a local cubic fit of the raw displacement.

    The force of the model jumps at a reversal (A_out and sign(v) switch), so a sample whose
    filtered velocity has the wrong sign costs the full jump (a 1 kN residual on one sample
    is 1.7 % NRMSE over a 1000-sample period). Near each sign change of v, a cubic fitted to
    z over +/- ``half_window_s`` (shortened to 20 % of the time between reversals) places the
    reversal some 15 times more precisely than the 51 ms derivative; within half that window
    v is replaced by the cubic's slope. Where the window would be shorter than the velocity
    filter's own (fast cycles), v is left as it is.
    """
    t = np.asarray(t, dtype=float)
    v = np.array(v, dtype=float)
    z = np.asarray(z, dtype=float)
    dt = (t[-1] - t[0]) / (t.size - 1)
    sign = np.sign(v)
    changes = np.flatnonzero(sign[1:] * sign[:-1] < 0) + 1
    if changes.size < 2:
        return v
    # clusters: sign chatter around one reversal counts once
    gap = max(int(0.5 * half_window_s / dt), 1)
    clusters = [[changes[0]]]
    for k in changes[1:]:
        if k - clusters[-1][-1] <= gap:
            clusters[-1].append(k)
        else:
            clusters.append([k])
    centres = np.array([int(round(np.mean(c))) for c in clusters])
    spacing = np.median(np.diff(centres)) * dt if centres.size > 1 else np.inf
    half = min(half_window_s, 0.2 * spacing)
    if half < 0.5 * VELOCITY_WINDOW_S:
        return v
    m = int(round(half / dt))
    for c in centres:
        a, b = c - m, c + m + 1
        if a < 0 or b > t.size:
            continue
        tau = t[a:b] - t[c]
        coef = np.polyfit(tau, z[a:b], 3)
        slope = np.polyder(coef)
        roots = np.roots(slope)
        roots = roots[np.isreal(roots)].real
        roots = roots[np.abs(roots) < 0.5 * half]
        if roots.size != 1:
            continue
        inner = slice(c - m // 2, c + m // 2 + 1)
        v[inner] = np.polyval(slope, t[inner] - t[c])
    return v


# -- periods ----------------------------------------------------------------------------------

def _up_crossings(t, x, hysteresis):
    """Interpolated times and sample indices of up-crossings of 0 armed below -hysteresis."""
    below = x < -hysteresis
    above = x >= 0.0
    times, index = [], []
    armed = False
    candidates = np.flatnonzero(below | above)
    for k in candidates:
        if below[k]:
            armed = True
        elif armed and k > 0:
            j = k
            while j > 0 and x[j - 1] >= 0.0:
                j -= 1
            if j == 0:
                armed = False
                continue
            frac = -x[j - 1] / (x[j] - x[j - 1])
            times.append(t[j - 1] + frac * (t[j] - t[j - 1]))
            index.append(j)
            armed = False
    return np.array(times), np.array(index, dtype=int)


def _autocorrelation_period(t, z, min_s=0.05):
    """Return the repetition period of z (s) from its autocorrelation peak, or None."""
    x = z - np.mean(z)
    n = x.size
    if n < 16 or not np.any(x):
        return None
    spec = np.fft.rfft(x, 2 * n)
    ac = np.fft.irfft(spec * np.conj(spec))[:n]
    ac /= ac[0] * (n - np.arange(n)) / n
    dt = (t[-1] - t[0]) / (n - 1)
    lo = max(1, int(min_s / dt))
    hi = n // 2
    if hi <= lo + 2:
        return None
    # first peak after the autocorrelation falls below 0, of height > 0.9
    seg = ac[lo:hi]
    neg = np.flatnonzero(seg < 0)
    if not neg.size:
        return None
    start = lo + neg[0]
    high = np.flatnonzero(ac[start:hi] > 0.9)
    if not high.size:
        return None
    a = start + high[0]   # the first peak above 0.9 (not the highest: every multiple repeats)
    b = a
    while b + 1 < hi and ac[b + 1] > 0.9:
        b += 1
    k = a + int(np.argmax(ac[a:b + 1]))
    if 0 < k < n - 1:   # parabolic refinement between lags
        den = ac[k - 1] - 2 * ac[k] + ac[k + 1]
        if den < 0:
            return (k + 0.5 * (ac[k - 1] - ac[k + 1]) / den) * dt
    return k * dt


def detect_periods(t, z, frequency_hz=None):
    """
    Return the periods of a measured displacement as (start, stop) sample index pairs.

    The expected period is 1 / ``frequency_hz`` (the command's, when a sine) or else the
    repetition period of z (autocorrelation peak > 0.9, refined between lags). Periods run
    between up-crossings of z - median(z) (hysteresis 10 % of the amplitude) whose interval
    is within 25 % of the expected period; when most intervals are not (a multi-sine crosses
    zero several times a period), periods are stepped by the expected period from the
    first up-crossing. Returns [] when z does not repeat.
    """
    t = np.asarray(t, dtype=float)
    z = np.asarray(z, dtype=float)
    if t.size < 8:
        return []
    x = z - np.median(z)
    amp = 0.5 * (np.percentile(x, 99.5) - np.percentile(x, 0.5))
    if not amp > 0:
        return []
    period = 1.0 / frequency_hz if frequency_hz else _autocorrelation_period(t, z)
    if period is None:
        return []
    times, index = _up_crossings(t, x, 0.1 * amp)
    if len(times) < 2:
        return []
    out = [(int(index[a]), int(index[a + 1])) for a in range(len(times) - 1)
           if abs(times[a + 1] - times[a] - period) <= 0.25 * period]
    if frequency_hz or len(out) >= 0.8 * (len(times) - 1):
        return out
    dt = (t[-1] - t[0]) / (t.size - 1)
    step = period / dt
    start = float(index[0])
    out = []
    while start + step <= t.size - 1 + 1e-9:
        out.append((int(round(start)), int(round(start + step))))
        start += step
    return out


def _phase_resample(f, i0, i1, points=PHASE_POINTS):
    seg = f[i0:i1 + 1]
    return np.interp(np.linspace(0, seg.size - 1, points), np.arange(seg.size), seg)


def steady_flags(t, v, f, periods, tolerance=STEADY_TOLERANCE):
    """
    Return a bool per period: its measured force loop repeats in its neighbours.

    Loops are compared on a phase grid (relative RMS difference / force range, the 5 %
    largest differences left out: the force jumps at reversals) and by their
    energy per cycle (relative change); both must stay below ``tolerance`` with the period
    before and after it (where there is one). Once steady, a later period that changes
    again (the test stopped, the amplitude changed) is not steady.
    """
    if not periods:
        return np.zeros(0, dtype=bool)
    loops = [_phase_resample(f, a, b) for a, b in periods]
    energy = [np.trapezoid(f[a:b + 1] * v[a:b + 1], t[a:b + 1]) for a, b in periods]
    similar = []
    for k in range(len(periods) - 1):
        rng = max(np.ptp(loops[k]), 1e-12)
        diff = np.sort(np.abs(loops[k + 1] - loops[k]))
        diff = diff[:int(0.95 * diff.size)]   # a reversal a sample off is not a change
        shape = np.sqrt(np.mean(diff ** 2)) / rng
        e_ref = max(abs(energy[k]), 1e-12)
        similar.append(shape < tolerance and abs(energy[k + 1] - energy[k]) / e_ref < tolerance)
    flags = np.zeros(len(periods), dtype=bool)
    for k in range(len(periods)):
        before = similar[k - 1] if k > 0 else None
        after = similar[k] if k < len(similar) else None
        checks = [c for c in (before, after) if c is not None]
        flags[k] = bool(checks) and all(checks)
    return flags


# -- the twin on measured motion ----------------------------------------------------------

def _simulate(params, row, t, z, v, state):
    from hesa_twin_pkg.core.model import simulate
    return simulate(params, row, t, z, v, initial_state=state)


def _guess_state(params, row, t, z, v):
    """First guess of the periodic state: the twin's sine steady state at phase 0."""
    from hesa_twin_pkg.core.catalogue import DutyCycle
    from hesa_twin_pkg.core.model import simulate_periodic
    amp = 0.5 * (np.max(z) - np.min(z))
    freq = 1.0 / (t[-1] - t[0])
    try:
        ts = simulate_periodic(params, row, DutyCycle(float(amp), float(freq)))
    except ValueError:
        return (0.0, 0.0)
    if not ts.valid:
        return (0.0, 0.0)
    return (float(ts.v_h_m3[0]), float(ts.q_m_m3_per_s[0]))


def periodic_state(params, row, t, z, v, guess=None, tol=1e-7, max_iter=8):
    """
    Return the twin state (V_h, Q_m) that repeats over one measured period (t, z, v).

    Newton on x -> Phi(x) - x with a finite-difference Jacobian of the twin's period map
    (driven with the measured z, v); fixed-point steps where Newton fails. ``tol`` is relative
    to the scales V_H1 (V_h) and max |Q_p| (Q_m).
    """
    x = np.array(_guess_state(params, row, t, z, v) if guess is None else guess, dtype=float)
    s_v = params.hpa_installed_gas_volume_m3
    bore = row[0]
    s_q = max(math.pi * bore * bore / 4.0 * float(np.max(np.abs(v))), 1e-12)
    scale = np.array([s_v, s_q])

    def phi(state):
        ts = _simulate(params, row, t, z, v, tuple(state))
        if not ts.valid:
            return None
        return np.array(ts.metrics['final_state'])

    for _ in range(max_iter):
        fx = phi(x)
        if fx is None:
            raise ValidationError('the twin leaves its validity over a measured period from '
                                  'state %s' % (tuple(x),))
        r = (fx - x) / scale
        if np.max(np.abs(r)) < tol:
            return tuple(fx)
        jac = np.empty((2, 2))
        ok = True
        for j in range(2):
            h = 1e-6 * scale[j]
            xp = x.copy()
            xp[j] += h
            fp = phi(xp)
            if fp is None:
                ok = False
                break
            jac[:, j] = ((fp - xp) - (fx - x)) / h
        step = None
        if ok:
            try:
                step = np.linalg.solve(jac, -(fx - x))
            except np.linalg.LinAlgError:
                step = None
        if step is None or not np.all(np.isfinite(step)):
            x = fx
            continue
        # keep V_h inside the accumulator (backtrack)
        lam = 1.0
        while lam > 1e-3 and not (-s_v < x[0] + lam * step[0] < 0.95 * s_v):
            lam *= 0.5
        x = x + lam * step
    fx = phi(x)
    if fx is None:
        raise ValidationError('no periodic twin state found over the first steady period')
    return tuple(fx)


def period_metrics(t, z, v, f_meas, f_twin, p_load_meas, p_load_twin):
    """
    Compare one period of measurement and twin (arrays over the period, both ends included).

    Returns force_nrmse, peak_force_error, energy_per_cycle_error (relative), the loop
    energies e_cycle_measured_j / e_cycle_twin_j, c_pk_measured / c_pk_twin (N s/m),
    eta_measured / eta_twin (load energy over F v energy) and the peak forces. ``z`` is
    kept for the signature's symmetry with the loop (F over z) and for the amplitude.
    """
    t = np.asarray(t, dtype=float)
    f_meas = np.asarray(f_meas, dtype=float)
    f_twin = np.asarray(f_twin, dtype=float)
    res = f_twin - f_meas
    rng = float(np.ptp(f_meas)) or 1e-12
    peak_m = float(np.max(np.abs(f_meas)))
    peak_t = float(np.max(np.abs(f_twin)))
    e_m = float(np.trapezoid(f_meas * v, t))
    e_t = float(np.trapezoid(f_twin * v, t))
    l_m = float(np.trapezoid(p_load_meas, t))
    l_t = float(np.trapezoid(p_load_twin, t))
    vmax = float(np.max(np.abs(v))) or 1e-12
    return {
        't_start_s': float(t[0]), 'period_s': float(t[-1] - t[0]),
        'amplitude_m': 0.5 * float(np.ptp(z)),
        'force_nrmse': float(np.sqrt(np.mean(res * res)) / rng),
        'force_rms_residual_n': float(np.sqrt(np.mean(res * res))),
        'force_range_n': rng,
        'peak_force_measured_n': peak_m, 'peak_force_twin_n': peak_t,
        'peak_force_error': (peak_t - peak_m) / peak_m if peak_m else 0.0,
        'e_cycle_measured_j': e_m, 'e_cycle_twin_j': e_t,
        'energy_per_cycle_error': (e_t - e_m) / e_m if e_m else 0.0,
        'c_pk_measured': peak_m / vmax, 'c_pk_twin': peak_t / vmax,
        'e_load_measured_j': l_m, 'e_load_twin_j': l_t,
        'eta_measured': l_m / e_m if e_m else 0.0, 'eta_twin': l_t / e_t if e_t else 0.0,
    }


# -- one run ----------------------------------------------------------------------------------

@dataclass
class PreparedRun:
    """A run ready for the twin: signals, periods, steadiness, the design row."""

    record: object
    t: np.ndarray
    z: np.ndarray      # smoothed displacement (what drives the twin)
    v: np.ndarray
    f: np.ndarray
    p_load: np.ndarray
    current: np.ndarray
    voltage: np.ndarray
    periods: list
    steady: np.ndarray
    usable: list = field(default_factory=list)   # indices of steady periods inside the filter

    @property
    def first(self):
        return self.usable[0] if self.usable else None


def prepare(record, window_s=VELOCITY_WINDOW_S, steady_tolerance=STEADY_TOLERANCE):
    """Filter velocity, detect periods and judge their steadiness for a RigRecord."""
    t = np.asarray(record.t_s, dtype=float)
    z = np.asarray(record.displacement_m, dtype=float)
    if t.size < 3:
        raise SignalError('run %d has %d samples: too few to analyse'
                          % (record.info.run_id, t.size))
    for name, arr in (('displacement', z), ('force', record.force_n),
                      ('voltage', record.load_voltage_v), ('current', record.load_current_a)):
        if not np.all(np.isfinite(arr)):
            raise SignalError('run %d: the %s channel holds NaN or infinity'
                              % (record.info.run_id, name))
    for name, arr in (('displacement', z), ('force', record.force_n)):
        # a record of a rig at rest, or of a sensor not connected: every metric would come out
        # 0 (a "perfect" match) for nothing compared
        if np.ptp(arr) == 0.0:
            raise SignalError('run %d: the %s channel never changes (%g throughout): nothing '
                              'to compare (was the actuator moving and the sensor connected?)'
                              % (record.info.run_id, name, float(np.asarray(arr)[0])))
    v = refine_reversals(t, z, velocity(t, z, window_s=window_s))
    z_twin = smoothed_displacement(t, z, window_s)
    f = np.asarray(record.force_n, dtype=float)
    cmd = record.info.command
    freq = cmd.frequency_hz if cmd.is_sine else None
    periods = detect_periods(t, z, freq)
    steady = steady_flags(t, v, f, periods, steady_tolerance)
    half = window_samples(1.0 / np.median(np.diff(t)), window_s) // 2
    usable = [k for k, (a, b) in enumerate(periods)
              if steady[k] and a >= half and b <= t.size - 1 - half]
    return PreparedRun(record, t, z_twin, v, f, record.load_voltage_v * record.load_current_a,
                       np.asarray(record.load_current_a, dtype=float),
                       np.asarray(record.load_voltage_v, dtype=float), periods, steady, usable)


def twin_over_run(params, prep, row=None, last_period=None):
    """
    Run the twin from a consistent state over the steady part of a prepared run.

    Returns (i0, TimeSeries from sample i0 on). With periods: i0 = start of the first steady
    period and the state repeats over it; up to ``last_period`` (an index into
    ``prep.periods``) when given, else to the end of the record.
    """
    row = design_row_for(prep.record.info, params) if row is None else row
    if prep.first is None:
        raise ValidationError('run %d: no steady period detected' % prep.record.info.run_id)
    a, b = prep.periods[prep.first]
    sl = slice(a, b + 1)
    state = periodic_state(params, row, prep.t[sl], prep.z[sl], prep.v[sl])
    stop = prep.t.size if last_period is None else prep.periods[last_period][1] + 1
    ts = _simulate(params, row, prep.t[a:stop], prep.z[a:stop], prep.v[a:stop], state)
    if not ts.valid:
        raise ValidationError('run %d: the twin leaves its validity: %s'
                              % (prep.record.info.run_id, ts.reason_text))
    return a, ts


def _from_rest_or_fitted(params, prep, row):
    """Twin over a run without periods: from rest if the record starts at rest, else fitted."""
    from scipy.optimize import least_squares
    t, z, v, f = prep.t, prep.z, prep.v, prep.f
    n0 = max(3, int(0.05 * t.size))
    at_rest = (np.max(np.abs(f[:n0])) < 0.02 * np.ptp(f)
               and np.max(np.abs(z[:n0])) < 0.02 * np.ptp(z))
    if at_rest:
        state = (0.0, 0.0)
    else:
        m = min(t.size, int(3.0 / np.median(np.diff(t))))
        rng = np.ptp(f) or 1.0
        s_v = params.hpa_installed_gas_volume_m3
        s_q = math.pi * row[0] ** 2 / 4 * (np.max(np.abs(v)) or 1e-3)

        def resid(x):
            ts = _simulate(params, row, t[:m], z[:m], v[:m], (x[0] * s_v, x[1] * s_q))
            return (ts.f_d_n - f[:m]) / rng if ts.valid else np.full(m, 10.0)

        fit = least_squares(resid, [0.2, 0.5], bounds=([-0.5, 0.0], [0.9, 5.0]),
                            diff_step=1e-4)
        state = (fit.x[0] * s_v, fit.x[1] * s_q)
    ts = _simulate(params, row, t, z, v, state)
    if not ts.valid:
        raise ValidationError('run %d: the twin leaves its validity: %s'
                              % (prep.record.info.run_id, ts.reason_text))
    return 0, ts, ('rest' if at_rest else 'fitted')


def validate_record(record, params, window_s=VELOCITY_WINDOW_S,
                    steady_tolerance=STEADY_TOLERANCE):
    """
    Compare one RigRecord with the twin under ``params``; return a JSON-ready dict.

    Keys: run_id, test_name, periods_detected, periods_steady, periods_compared, initial_state
    ('periodic', 'rest' or 'fitted'), the run metrics (force_nrmse, peak_force_error,
    energy_per_cycle_error, c_pk_measured, c_pk_twin, eta_measured, eta_twin) and 'periods'
    (the per-period detail, :func:`period_metrics` each).
    """
    prep = prepare(record, window_s, steady_tolerance)
    info = record.info
    row = design_row_for(info, params)
    base = {'run_id': int(info.run_id), 'test_name': info.test_name, 'rig_id': info.rig_id,
            'source': info.source, 'samples': int(prep.t.size),
            'duration_s': float(prep.t[-1] - prep.t[0]),
            'design': {name: float(row[i]) for i, name in enumerate(DESIGN_FIELDS)},
            'periods_detected': len(prep.periods), 'periods_steady': int(np.sum(prep.steady)),
            'parameters_fingerprint': params.fingerprint()}
    if prep.periods and prep.first is None:
        raise ValidationError('run %d (%s): %d periods detected but none is steady (the force '
                              'loop does not repeat within %.0f %%)'
                              % (info.run_id, info.test_name, len(prep.periods),
                                 100 * steady_tolerance))
    if not prep.periods:
        i0, ts, how = _from_rest_or_fitted(params, prep, row)
        half = window_samples(1.0 / np.median(np.diff(prep.t)), window_s) // 2
        sl = slice(half, prep.t.size - half)
        m = period_metrics(prep.t[sl], prep.z[sl], prep.v[sl], prep.f[sl], ts.f_d_n[sl],
                           prep.p_load[sl], ts.p_load_w[sl])
        base.update({'initial_state': how, 'periods_compared': 0, 'periods': []})
        base.update({k: m[k] for k in RUN_KEYS})
        return base
    i0, ts = twin_over_run(params, prep, row)
    details = []
    for k in prep.usable:
        a, b = prep.periods[k]
        s = slice(a, b + 1)
        st = slice(a - i0, b + 1 - i0)
        m = period_metrics(prep.t[s], prep.z[s], prep.v[s], prep.f[s], ts.f_d_n[st],
                           prep.p_load[s], ts.p_load_w[st])
        m['index'] = int(k)
        details.append(m)
    base.update({'initial_state': 'periodic', 'periods_compared': len(details),
                 'periods': details})
    base.update(aggregate(details))
    return base


#: The per-run metrics of ``--json``.
RUN_KEYS = ('force_nrmse', 'peak_force_error', 'energy_per_cycle_error', 'c_pk_measured',
            'c_pk_twin', 'eta_measured', 'eta_twin')


def aggregate(details):
    """Run metrics over periods: pooled NRMSE, energy-weighted errors and eta, mean c_pk."""
    rms = math.sqrt(np.mean([d['force_rms_residual_n'] ** 2 for d in details]))
    rng = float(np.mean([d['force_range_n'] for d in details]))
    e_m = sum(d['e_cycle_measured_j'] for d in details)
    e_t = sum(d['e_cycle_twin_j'] for d in details)
    l_m = sum(d['e_load_measured_j'] for d in details)
    l_t = sum(d['e_load_twin_j'] for d in details)
    return {'force_nrmse': rms / rng,
            'peak_force_error': float(np.mean([d['peak_force_error'] for d in details])),
            'energy_per_cycle_error': (e_t - e_m) / e_m if e_m else 0.0,
            'c_pk_measured': float(np.mean([d['c_pk_measured'] for d in details])),
            'c_pk_twin': float(np.mean([d['c_pk_twin'] for d in details])),
            'eta_measured': l_m / e_m if e_m else 0.0,
            'eta_twin': l_t / e_t if e_t else 0.0}


def validate_bags(paths, params, window_s=VELOCITY_WINDOW_S,
                  steady_tolerance=STEADY_TOLERANCE):
    """Validate every run of every bag; return [{'bag': path, **validate_record(...)}]."""
    out = []
    for path in paths:
        for record in load_runs(path):
            result = validate_record(record, params, window_s, steady_tolerance)
            out.append({'bag': str(path), **result})
    return out
