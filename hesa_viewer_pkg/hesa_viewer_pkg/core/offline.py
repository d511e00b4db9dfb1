"""
Log offline data to Rerun: twin periods, rig bags with the twin's prediction, sweeps, k-fold.

Also a bag of the twin's own samples, and an optimizer run with its trace; everything goes
through :mod:`.views`.

A rig bag is read by the rig core (``hesa_rig_pkg.core.recording.load_runs``) and the twin's
prediction for it and the per-period metrics come from the rig core's validation
(``hesa_rig_pkg.core.validation``), so ``hesa view BAG`` shows the numbers ``hesa validate BAG``
prints: :func:`twin_prediction` only calls it.
"""

from dataclasses import dataclass, field
import time

import numpy as np
import rerun as rr

from . import views


# --- twin time series ---------------------------------------------------------------------
def log_twin_periods(rec, series, periods=3, keep=views.DEFAULT_KEEP, bound_ns_per_m=None,
                     t0_s=0.0):
    """
    Log ``periods`` repetitions of a steady period (core ``TimeSeries`` on N + 1 nodes).

    The twin node publishes exactly this: the steady period repeated. Returns the number of
    loop points logged per period (N + 1: the loop closes on the next period's first node).
    """
    t = np.asarray(series.t_s)
    period = float(t[-1])
    n = len(t) - 1
    for k in range(periods):
        tk = t0_s + k * period + t[:-1]
        views.log_series(rec, 'twin', tk, z_m=series.z_m[:-1], v_m_per_s=series.v_m_per_s[:-1],
                         f_n=series.f_d_n[:-1],
                         power_w={'electrical': series.p_ele_w[:-1],
                                  'mechanical': series.p_mech_w[:-1],
                                  'load': series.p_load_w[:-1]})
        views.log_loop(rec, 'twin', series.z_m, series.f_d_n, k, t0_s + (k + 1) * period,
                       keep=keep)
    m = series.metrics
    idx = np.arange(periods)
    views.log_period_metrics(
        rec, 'twin', t0_s + (idx + 1) * period, idx,
        eta=np.full(periods, float(m.get('eta_r', np.nan))),
        c_pk_ns_per_m=np.full(periods, float(m.get('c_pk_ns_per_m', np.nan))),
        bound_ns_per_m=None if bound_ns_per_m is None else np.full(periods, bound_ns_per_m))
    return n + 1


# --- rig bag + prediction -----------------------------------------------------------------
@dataclass
class Prediction:
    """
    The twin's prediction for one rig run and its validation (the rig core's, as hesa validate).

    ``prep``: :class:`hesa_rig_pkg.core.validation.PreparedRun` (velocity, smoothed z, periods
    as (start, stop) sample pairs, steadiness); ``series``: the twin's TimeSeries from sample
    ``i0`` on (None when the twin could not be run, ``reason`` says why); ``periods``: the
    per-period metrics (``validation.period_metrics`` each, with its ``index`` into
    ``prep.periods``) of the steady periods compared; ``run``: the run metrics
    (``validation.aggregate``, or over the whole record for a run without periods).
    """

    record: object
    prep: object
    row: np.ndarray
    i0: int = 0
    series: object = None
    periods: list = field(default_factory=list)
    run: dict = field(default_factory=dict)
    initial_state: str = ''
    reason: str = ''

    @property
    def valid(self):
        return self.series is not None


def load_rig_run(path, run_id=None):
    """Return (RigRecord, runs in the bag) of run ``run_id`` (default: the first) of a bag."""
    from hesa_rig_pkg.core.bags import BagError
    from hesa_rig_pkg.core.recording import load_runs
    runs = load_runs(path)
    if run_id is None:
        return runs[0], len(runs)
    for record in runs:
        if record.info.run_id == run_id:
            return record, len(runs)
    raise BagError('%s has no run %d (runs: %s)' % (path, run_id, ', '.join(
        str(r.info.run_id) for r in runs)))


def twin_prediction(params, record):
    """
    Drive the twin with a measured run the way ``hesa validate`` does; return a Prediction.

    Calls the rig core's validation (``hesa_rig_pkg.core.validation``): ``prepare`` (velocity,
    periods, steadiness), ``design_row_for``, ``twin_over_run`` (the twin from the state that
    repeats over the first steady period) and ``period_metrics`` / ``aggregate`` over the
    steady periods inside the velocity filter, the same periods ``validate_record`` compares
    (a test checks that the numbers are equal). A run without periods starts the twin as
    ``validate_record`` does (at rest, or fitted). A run whose periods are never steady, or
    where the twin leaves its validity, gets no series and a reason.
    """
    from hesa_rig_pkg.core import validation as V
    from hesa_rig_pkg.core.signals import window_samples
    prep = V.prepare(record)
    row = V.design_row_for(record.info, params)
    out = Prediction(record, prep, row)
    try:
        if not prep.periods:
            out.i0, out.series, out.initial_state = V._from_rest_or_fitted(params, prep, row)
            half = window_samples(1.0 / np.median(np.diff(prep.t)), V.VELOCITY_WINDOW_S) // 2
            sl = slice(half, prep.t.size - half)
            m = V.period_metrics(prep.t[sl], prep.z[sl], prep.v[sl], prep.f[sl],
                                 out.series.f_d_n[sl], prep.p_load[sl],
                                 out.series.p_load_w[sl])
            out.run = {k: m[k] for k in V.RUN_KEYS}
            return out
        out.i0, out.series = V.twin_over_run(params, prep, row)
    except V.ValidationError as err:
        out.reason = str(err)
        return out
    out.initial_state = 'periodic'
    i0, ts = out.i0, out.series
    for k in prep.usable:
        a, b = prep.periods[k]
        s, st = slice(a, b + 1), slice(a - i0, b + 1 - i0)
        m = V.period_metrics(prep.t[s], prep.z[s], prep.v[s], prep.f[s], ts.f_d_n[st],
                             prep.p_load[s], ts.p_load_w[st])
        m['index'] = int(k)
        out.periods.append(m)
    if out.periods:
        out.run = V.aggregate(out.periods)
    return out


def log_rig_and_prediction(rec, prediction, keep=views.DEFAULT_KEEP, bound_ns_per_m=None,
                           batch_s=1.0):
    """
    Log a rig run and the twin's prediction: loops per period, series, per-period figures.

    Rig: every sample (z, the validation's velocity, F, U I and F v), a loop per detected
    period. Twin: force and powers from its start sample ``i0`` on (the residual rig - twin
    with it), a loop per period from there. Per steady period compared: eta and c_pk measured
    and twin, force NRMSE, peak force and loop energy errors (``/hesa/validation/*``).
    Returns ``{'periods': n, 'points': [rig loop points per period], 'twin_periods': n,
    'compared': n}``.
    """
    record, prep, ts, i0 = prediction.record, prediction.prep, prediction.series, prediction.i0
    t = prep.t
    stamp = record.start_ns * 1e-9 + t
    z, f, v = record.displacement_m, prep.f, prep.v
    p_load_rig, p_mech_rig = prep.p_load, f * v
    n = t.size
    step = max(1, int(round(batch_s / max(np.median(np.diff(t)), 1e-9))))
    for a in range(0, n, step):
        s = slice(a, min(n, a + step))
        views.log_series(rec, 'rig', t[s], stamp_s=stamp[s], z_m=z[s], v_m_per_s=v[s],
                         f_n=f[s], power_w={'mechanical': p_mech_rig[s], 'load': p_load_rig[s]})
    if ts is not None:
        m = len(ts.t_s)
        for a in range(0, m, step):
            s, sr = slice(a, min(m, a + step)), slice(i0 + a, i0 + min(m, a + step))
            views.log_series(rec, 'twin', t[sr], stamp_s=stamp[sr], z_m=ts.z_m[s],
                             v_m_per_s=ts.v_m_per_s[s], f_n=ts.f_d_n[s],
                             f_residual_n=f[sr] - ts.f_d_n[s],
                             power_w={'electrical': ts.p_ele_w[s], 'mechanical': ts.p_mech_w[s],
                                      'load': ts.p_load_w[s]})
    points, twin_periods = [], 0
    for k, (a, b) in enumerate(prep.periods):
        views.log_loop(rec, 'rig', z[a:b + 1], f[a:b + 1], k, t[b], stamp_s=stamp[b],
                       keep=keep)
        points.append(b + 1 - a)
        if ts is not None and a >= i0 and b + 1 - i0 <= len(ts.t_s):
            st = slice(a - i0, b + 1 - i0)
            views.log_loop(rec, 'twin', ts.z_m[st], ts.f_d_n[st], k, t[b], stamp_s=stamp[b],
                           keep=keep)
            twin_periods += 1
    rows = prediction.periods
    if rows:
        ends = np.array([prep.periods[r['index']][1] for r in rows])
        idx = [r['index'] for r in rows]
        col = lambda key: np.array([r[key] for r in rows], dtype=float)  # noqa: E731
        bound = None if bound_ns_per_m is None else np.full(len(rows), bound_ns_per_m)
        views.log_period_metrics(rec, 'rig', t[ends], idx, eta=col('eta_measured'),
                                 c_pk_ns_per_m=col('c_pk_measured'), bound_ns_per_m=bound,
                                 stamp_s=stamp[ends])
        views.log_period_metrics(rec, 'twin', t[ends], idx, eta=col('eta_twin'),
                                 c_pk_ns_per_m=col('c_pk_twin'), stamp_s=stamp[ends])
        views.log_validation(rec, t[ends], idx, force_nrmse=col('force_nrmse'),
                             peak_force_error=col('peak_force_error'),
                             energy_per_cycle_error=col('energy_per_cycle_error'),
                             stamp_s=stamp[ends])
    return {'periods': len(prep.periods), 'points': points, 'twin_periods': twin_periods,
            'compared': len(rows)}


def bag_to_recording(rec, bag_path, params=None, keep=views.DEFAULT_KEEP, run_id=None):
    """Turn a rig bag's run and the twin's prediction for it into ``rec``; return a summary."""
    from hesa_twin_pkg.core import load_parameters
    params = params if params is not None else load_parameters()
    t0 = time.perf_counter()
    record, runs = load_rig_run(bag_path, run_id)
    prediction = twin_prediction(params, record)
    summary = log_rig_and_prediction(rec, prediction, keep=keep,
                                     bound_ns_per_m=params.damping_bound_ns_per_m)
    summary.update(samples=len(record), runs=runs, run_id=record.info.run_id,
                   valid=prediction.valid, reason=prediction.reason,
                   initial_state=prediction.initial_state, run=prediction.run,
                   seconds=time.perf_counter() - t0, test_name=record.info.test_name,
                   prediction=prediction)
    return summary


# --- a bag of the twin's own samples --------------------------------------------------------
def twin_bag_to_recording(rec, bag_path, keep=views.DEFAULT_KEEP, bound_ns_per_m=None):
    """
    Log the first excitation of a bag of the twin's samples as the live view logs it.

    Series, loops (cut by the live view's :class:`~.periods.PeriodSplitter`, so each loop is
    the one the live view would draw) and the per-period figures of ``/hesa/twin/efficiency``
    when the bag has them; time is the excitation's simulated time from its first sample.
    Returns a summary (``excitations`` in the bag, the one shown, its samples, loops and
    their points, period figures, partial tail dropped).
    """
    from hesa_rig_pkg.core.recording import load_twin_excitations
    from .periods import PeriodSplitter
    t0 = time.perf_counter()
    excitations = load_twin_excitations(bag_path)
    ex = excitations[0]
    stamp = ex.stamp_ns * 1e-9
    origin = stamp[0]
    t = stamp - origin
    views.log_series(rec, 'twin', t, stamp, z_m=ex.displacement_m,
                     v_m_per_s=ex.velocity_m_per_s, f_n=ex.force_n,
                     power_w={'electrical': ex.electrical_power_w,
                              'mechanical': ex.mechanical_power_w})
    splitter = PeriodSplitter(period_hint_s=None if not ex.frequency_hz
                              else 1.0 / ex.frequency_hz)
    loops = splitter.push({'t': t, 'z': ex.displacement_m, 'stamp': stamp, 'f': ex.force_n})
    loops += splitter.finish()
    for p in loops:
        views.log_loop(rec, 'twin', p['z'], p['f'], p['index'], p['t'][-1], p['stamp'][-1],
                       keep=keep)
    if ex.periods:
        ends = np.array([p['stamp_ns'] for p in ex.periods]) * 1e-9
        views.log_period_metrics(
            rec, 'twin', ends - origin, [p['period_index'] for p in ex.periods],
            eta=[p['eta_r'] for p in ex.periods],
            c_pk_ns_per_m=[p['c_pk_ns_per_m'] for p in ex.periods],
            bound_ns_per_m=None if bound_ns_per_m is None else [bound_ns_per_m] * len(ends),
            stamp_s=ends)
    return {'excitations': len(excitations), 'excitation_id': ex.excitation_id,
            'source': ex.source, 'samples': int(t.size), 'periods': len(loops),
            'points': [int(p['z'].size) for p in loops], 'figures': len(ex.periods),
            'partial': int(splitter.partial), 'seconds': time.perf_counter() - t0}


# --- sweep, k-fold, optimizer -------------------------------------------------------------
def default_slice(df):
    """Return (bore_m, displacement_m3) of the feasible optimum of the table's first cycle."""
    first = df['cycle'].iloc[0]
    sub = df[(df['cycle'] == first) & df['feasible']]
    if sub.empty:
        sub = df[df['cycle'] == first]
    best = sub.loc[sub['eta_r'].idxmax()]
    return float(best['bore_m']), float(best['motor_displacement_m3'])


def log_sweep(rec, df, bore_m=None, displacement_m3=None):
    """Log a sweep table: the design-space map of one (D, D_m) per cycle and the optima."""
    from hesa_twin_pkg.core.sweep import optimum_table
    if bore_m is None or displacement_m3 is None:
        bore_m, displacement_m3 = default_slice(df)
    cycles = list(df['cycle'].cat.categories) if hasattr(df['cycle'], 'cat') else \
        list(dict.fromkeys(df['cycle']))
    grids = views.log_design_space(rec, df, bore_m, displacement_m3, cycle=cycles[0])
    tab = optimum_table(df)
    rec.log(views.DESIGN_SPACE + '/optima', rr.TextDocument(
        '# Sweep: feasible optimum per cycle\n\n' + markdown_table(tab),
        media_type='text/markdown'), static=True)
    return grids


def markdown_table(df, floatfmt='%.4g'):
    """Return a DataFrame as a markdown table (no tabulate needed)."""
    def cell(v):
        return floatfmt % v if isinstance(v, (float, np.floating)) else str(v)
    lines = ['| ' + ' | '.join(str(c) for c in df.columns) + ' |',
             '|' + '---|' * len(df.columns)]
    for row in df.itertuples(index=False):
        lines.append('| ' + ' | '.join(cell(v) for v in row) + ' |')
    return '\n'.join(lines)


def kfold_arrays(msg):
    """Return (names, eta (G, C), feasible (G, C), chosen, text) of a KFoldResult message."""
    names = list(msg.cycle_names)
    c = len(names)
    eta = np.asarray(msg.cross_test_eta_r, dtype=float).reshape(-1, c)
    feas = np.asarray(msg.cross_test_feasible, dtype=bool).reshape(-1, c)
    d = msg.chosen_design
    text = ('# Chosen design: learned on %s\n\nD %.1f mm, D_m %.1f cc/rev, n_g %.1f, '
            'k_t %.3f N m/A\n\nRule: %s\n\nMean testing eta_r per group: %s'
            % (names[msg.chosen_group] if msg.chosen_group < c else '?', d.bore_m * 1e3,
               d.motor_displacement_m3 * 1e6, d.gear_ratio, d.torque_constant_nm_per_a,
               msg.choice_rule, ', '.join('%s %.4f' % (n, m) for n, m in
                                          zip(names, msg.testing_mean_eta_r))))
    return names, eta, feas, int(msg.chosen_group), text


def log_kfold_message(rec, msg):
    """Log a hesa_msgs/KFoldResult: matrix, chosen design, each group's best-eta history."""
    names, eta, feas, chosen, text = kfold_arrays(msg)
    views.log_kfold(rec, names, eta, feas, chosen, text)
    for name, group in zip(names, msg.groups):
        hist = np.asarray(group.best_eta_r_history, dtype=float)
        if hist.size:
            rec.send_columns('%s/kfold_%s' % (views.BEST, name),
                             indexes=[rr.TimeColumn(views.ITERATION,
                                                    sequence=np.arange(hist.size))],
                             columns=rr.Scalars.columns(scalars=hist))
    return eta


def swarm_trace(result, counting):
    """
    Return (iterations, positions, feasible, best) of an optimizer run's swarm iterations.

    Feasibility is read back from the run's counting oracle: every position was evaluated,
    so asking again costs no evaluation (answered from its cache).
    """
    iters, pos, feas, best = [], [], [], []
    before = counting.n_evaluations
    space = counting.space
    for h in result.history:
        if h.phase != 'swarm' or not h.positions:
            continue
        values = np.asarray(h.positions, dtype=float)
        if hasattr(counting, '_seen'):
            _, viol, valid, _ = counting.evaluate(space.snap(values))
        else:
            _, viol, valid, _ = counting.evaluate(values)
        iters.append(h.iteration)
        pos.append(values)
        feas.append(np.asarray(valid, bool) & (np.asarray(viol, float) <= 0))
        best.append(np.asarray(h.best_values, dtype=float))
    assert counting.n_evaluations == before, 'trace read-back must not evaluate'
    return iters, pos, feas, best


def best_trace(counting):
    """Return (evaluations, best objective) of a counting oracle's anytime best (steps)."""
    ev = [p.n_evaluations for p in counting.trace]
    obj = [p.objective if p.violation <= 0 else np.nan for p in counting.trace]
    if ev and ev[-1] != counting.n_evaluations:
        ev.append(counting.n_evaluations)
        obj.append(obj[-1])
    return np.asarray(ev, dtype=np.int64), np.asarray(obj, dtype=float)


def run_traced(evaluator, cycle, method='hi-pso', variant=None, seed=0, budget=None,
               **overrides):
    """Run one optimization in-process; return (result, counting oracle) for the trace."""
    from hesa_optimizer_pkg.core.oracle import ContinuousCountingOracle, \
        ContinuousCycleOracle, CountingOracle, CycleOracle
    from hesa_optimizer_pkg.core.pso import conventional_pso, hi_pso
    if method == 'hi-pso':
        counting = CountingOracle(CycleOracle(evaluator, cycle), budget=budget)
        result = hi_pso(counting, variant=variant or 'improved', seed=seed, **overrides)
    else:
        counting = ContinuousCountingOracle(ContinuousCycleOracle(evaluator, cycle),
                                            budget=budget)
        result = conventional_pso(counting, variant=variant or 'study', seed=seed, **overrides)
    return result, counting


def log_optimizer_run(rec, job, result, counting):
    """Log a run's swarm (both planes, per iteration) and its best eta vs evaluations."""
    iters, pos, feas, best = swarm_trace(result, counting)
    views.log_swarm(rec, iters, pos, feas, best, job=job)
    ev, obj = best_trace(counting)
    views.log_best(rec, job, ev, obj)
    return len(iters)
