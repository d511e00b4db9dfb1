"""
Regenerate the study's figures from this twin for ``hesa report``.

Output: matplotlib PNGs, one markdown page, and ``report.rrd`` holding the same data in the
Rerun views.

Every figure is drawn from the arrays that are also logged to ``report.rrd`` through
:mod:`.views`, so the static page and the viewer show the same numbers. Costs are bounded for
a fresh clone on a small machine: design-space maps are one (n_g, k_t) slice per cycle (1377
designs each), the optimizer comparison and the k-fold run use small evaluation budgets
(``quick`` halves them), and they are labelled as such on the page.
"""

from pathlib import Path
import time

from hesa_twin_pkg.core.paths import atomic_output
import numpy as np

from . import offline, views

#: The study's Table IV (spec hi-pso-and-kfold.md): local optima per learning cycle.
TABLE_IV = {
    'C1': (80, 14, 6.1, 0.20, 0.5797), 'C2': (63, 18, 8.1, 0.19, 0.6080),
    'C3': (50, 10, 7.1, 0.23, 0.6140), 'C4': (50, 12.5, 5.6, 0.20, 0.5757),
    'C5': (50, 12.5, 10.0, 0.18, 0.6194), 'C6': (80, 10, 10.0, 0.19, 0.6209),
}
#: The study's prototype (Table III): D 63.5 mm, D_m 28 cc/rev, n_g 4.3, k_t 0.242 N m/A.
PROTOTYPE = (0.0635, 28e-6, 4.3, 0.242)


def _plt():
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    return plt


def _save(fig, out_dir, name):
    with atomic_output(Path(out_dir) / name, suffix='.png') as tmp:  # savefig goes by the name
        fig.savefig(tmp, dpi=110, bbox_inches='tight')
    _plt().close(fig)
    return name


def design_space_maps(params, rec, out_dir):
    """Fig. 5 analogue: eta_r over (n_g, k_t) at each cycle's Table IV (D, D_m)."""
    import pandas as pd
    from hesa_twin_pkg.core import evaluate
    from hesa_twin_pkg.core.catalogue import GEAR_RATIOS, STUDY_DUTY_CYCLES, TORQUE_CONSTANTS
    from hesa_twin_pkg.core.design import design_matrix
    plt = _plt()
    ng, kt = np.meshgrid(GEAR_RATIOS, TORQUE_CONSTANTS)
    fig, axes = plt.subplots(2, 3, figsize=(15, 8), sharex=True, sharey=True)
    rows = []
    for ax, (name, (d, dm, _, _, _)) in zip(axes.ravel(), TABLE_IV.items()):
        x = design_matrix(params, bore_m=d * 1e-3, motor_displacement_m3=dm * 1e-6,
                          gear_ratio=ng.ravel(), torque_constant_nm_per_a=kt.ravel())
        res = evaluate(params, x, [STUDY_DUTY_CYCLES[name]])
        df = pd.DataFrame({'bore_m': x[:, 0], 'motor_displacement_m3': x[:, 1],
                           'gear_ratio': x[:, 2], 'torque_constant_nm_per_a': x[:, 3],
                           'cycle': name, 'eta_r': res.eta_r[:, 0],
                           'feasible': res.feasible[:, 0], 'valid': res.valid[:, 0]})
        if name == 'C2':
            views.log_design_space(rec, df, d * 1e-3, dm * 1e-6, cycle=name)
        g_ng, g_kt, eta, feas = views.design_space_grid(df, d * 1e-3, dm * 1e-6, name)
        shown = np.where(feas, eta, np.nan)
        cmap = plt.get_cmap('viridis').with_extremes(bad='lightgrey')
        im = ax.imshow(shown, origin='lower', aspect='auto', cmap=cmap,
                       extent=[g_ng[0] - 0.05, g_ng[-1] + 0.05, g_kt[0] - 0.0025,
                               g_kt[-1] + 0.0025])
        if 0 < feas.sum() < feas.size:
            ax.contour(g_ng, g_kt, feas.astype(float), levels=[0.5], colors='red',
                       linewidths=1.2)
        else:
            ax.text(0.5, 0.5, 'no feasible design' if not feas.any() else 'all feasible',
                    transform=ax.transAxes, ha='center')
        best = np.nanargmax(shown) if np.isfinite(shown).any() else None
        if best is not None:
            r, c = np.unravel_index(best, shown.shape)
            ax.plot(g_ng[c], g_kt[r], 'r*', ms=12)
            rows.append((name, d, dm, g_ng[c], g_kt[r], shown[r, c]))
        ax.set_title('%s: D %g mm, D_m %g cc/rev' % (name, d, dm))
        fig.colorbar(im, ax=ax, label='eta_r (feasible)')
    for ax in axes[-1]:
        ax.set_xlabel('gear ratio n_g [-]')
    for ax in axes[:, 0]:
        ax.set_ylabel('torque constant k_t [N m/A]')
    fig.suptitle('Design space: eta_r over (n_g, k_t); grey = infeasible or invalid, red = '
                 'feasibility boundary (c_pk = c+), star = best feasible of the slice')
    return _save(fig, out_dir, 'design_space.png'), rows


def convergence(evaluator, rec, out_dir, budget, seeds):
    """Hi-PSO vs conventional PSO on C2: best-so-far eta_r against unique evaluations."""
    from hesa_twin_pkg.core.catalogue import STUDY_DUTY_CYCLES
    plt = _plt()
    fig, ax = plt.subplots(figsize=(8, 5))
    finals = {'hi-pso': [], 'pso': []}
    best_run = None
    for method, color in (('hi-pso', 'tab:blue'), ('pso', 'tab:orange')):
        for seed in range(seeds):
            result, counting = offline.run_traced(evaluator, STUDY_DUTY_CYCLES['C2'],
                                                  method=method, seed=seed, budget=budget)
            ev, obj = offline.best_trace(counting)
            ax.step(ev, obj, where='post', color=color, alpha=0.7,
                    label=method if seed == 0 else None)
            if seed == 0:
                offline.log_optimizer_run(rec, '%s_seed%d' % (method, seed), result, counting)
            finals[method].append(result.best_objective if result.best_feasible else np.nan)
            if method == 'hi-pso' and (best_run is None
                                       or result.best_objective > best_run.best_objective):
                best_run = result
    ax.set_xlabel('unique twin evaluations')
    ax.set_ylabel('best feasible eta_r so far')
    ax.set_title('C2, budget %d evaluations, %d seeds each' % (budget, seeds))
    ax.grid(alpha=0.3)
    ax.legend()
    return _save(fig, out_dir, 'convergence.png'), finals, best_run


def loops_and_power(params, rec, out_dir, optimum_values):
    """Force-displacement loops and power curves of the prototype (R1, R2) and the optimum."""
    from hesa_twin_pkg.core import simulate_periodic
    from hesa_twin_pkg.core.catalogue import RIG_DUTY_CYCLES, STUDY_DUTY_CYCLES
    from hesa_twin_pkg.core.design import design_matrix
    plt = _plt()
    proto = design_matrix(params, bore_m=PROTOTYPE[0], motor_displacement_m3=PROTOTYPE[1],
                          gear_ratio=PROTOTYPE[2], torque_constant_nm_per_a=PROTOTYPE[3])[0]
    cases = [('prototype, R1 10 mm / 1 Hz', proto, RIG_DUTY_CYCLES['R1']),
             ('prototype, R2 15 mm / 1 Hz', proto, RIG_DUTY_CYCLES['R2'])]
    if optimum_values is not None:
        opt = design_matrix(params, bore_m=optimum_values[0],
                            motor_displacement_m3=optimum_values[1],
                            gear_ratio=optimum_values[2],
                            torque_constant_nm_per_a=optimum_values[3])[0]
        cases.append(('Hi-PSO optimum, C2 20 mm / 1.5 Hz', opt, STUDY_DUTY_CYCLES['C2']))
        cases.append(('prototype, C2 20 mm / 1.5 Hz', proto, STUDY_DUTY_CYCLES['C2']))
    fig, ax = plt.subplots(figsize=(8, 6))
    fig2, axes2 = plt.subplots(len(cases), 1, figsize=(9, 2.6 * len(cases)), sharex=False)
    summary = []
    for k, (label, row, cycle) in enumerate(cases):
        ts = simulate_periodic(params, row, cycle, samples_per_period=400)
        if k == 0:
            offline.log_twin_periods(rec, ts, periods=2,
                                     bound_ns_per_m=params.damping_bound_ns_per_m)
        ax.plot(ts.z_m * 1e3, ts.f_d_n * 1e-3, label=label)
        a2 = axes2[k]
        a2.plot(ts.t_s, ts.p_mech_w, label='P_mech = F v')
        a2.plot(ts.t_s, ts.p_ele_w, label='P_ele')
        a2.plot(ts.t_s, ts.p_load_w, label='P_load')
        a2.set_title(label, fontsize=9)
        a2.set_ylabel('W')
        a2.legend(fontsize=7, loc='upper right')
        m = ts.metrics
        summary.append((label, m['eta_r'], m['c_pk_ns_per_m'], m['p_ele_mean_w'],
                        m['peak_force_n']))
    axes2[-1].set_xlabel('time in the steady period [s]')
    ax.set_xlabel('displacement z [mm] (+ = compression)')
    ax.set_ylabel('damping force F [kN] (+ = resisting compression)')
    ax.axhline(0, color='grey', lw=0.5)
    ax.axvline(0, color='grey', lw=0.5)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title('Force-displacement loops (steady period)')
    fig2.tight_layout()
    return _save(fig, out_dir, 'loops.png'), _save(fig2, out_dir, 'power.png'), summary


def kfold_matrix(evaluator, rec, out_dir, budget):
    """Draw the k-fold cross-test matrix (learned on rows, tested on columns) of a small run."""
    from hesa_optimizer_pkg.core.kfold import kfold_learning
    plt = _plt()
    res = kfold_learning(evaluator, None, seed=0, variant='improved', budget=budget,
                         loop_samples=0)
    names = list(res.cross_test.columns)
    eta = res.cross_test.to_numpy(dtype=float)
    feas = np.zeros_like(eta, dtype=bool)
    for i, g in enumerate(res.groups):
        for t in g.tests:
            feas[i, names.index(t.cycle)] = t.feasible
    choice = res.choice
    chosen = [g.group for g in res.groups].index(choice.group)
    cu = choice.design_catalogue_units
    text = ('# Chosen design: learned on %s\n\n%s\n\nmean testing %s %.4f'
            % (choice.group, ', '.join('%s %g' % kv for kv in cu.items()), choice.objective,
               choice.testing_mean))
    views.log_kfold(rec, names, eta, feas, chosen, text)
    fig, ax = plt.subplots(figsize=(7, 6))
    im = ax.imshow(eta, cmap='viridis')
    for i in range(eta.shape[0]):
        for j in range(eta.shape[1]):
            ax.text(j, i, '%.3f%s' % (eta[i, j], '' if feas[i, j] else '\nx'), ha='center',
                    va='center', color='white' if eta[i, j] < np.nanmean(eta) else 'black',
                    fontsize=8)
    ax.add_patch(plt.Rectangle((-0.5, chosen - 0.5), len(names), 1, fill=False, ec='red',
                               lw=2))
    ax.set_xticks(range(len(names)), ['test ' + n for n in names])
    ax.set_yticks(range(len(names)), ['learn ' + n for n in names])
    ax.set_title('k-fold cross test eta_r (x infeasible; red: chosen, %s)' % choice.group)
    fig.colorbar(im, ax=ax)
    return _save(fig, out_dir, 'kfold.png'), res


def bag_validation(params, rec, out_dir, bags_dir):
    """
    Validate the sample bags with the rig core (as ``hesa validate``); figure, rows, reason.

    Each bag's first run: the twin driven by the measured displacement from the state that
    repeats over the first steady period (:func:`offline.twin_prediction`, which calls
    ``hesa_rig_pkg.core.validation``); the figure shows the last compared period's loops,
    the table the run metrics over the steady periods compared.
    """
    bags = sorted(p for p in Path(bags_dir).glob('*') if (p / 'metadata.yaml').exists()) \
        if Path(bags_dir).is_dir() else []
    if not bags:
        return None, [], 'no sample bags in %s' % bags_dir
    plt = _plt()
    fig, axes = plt.subplots(1, len(bags), figsize=(4.2 * len(bags), 4), squeeze=False)
    rows = []
    for ax, bag in zip(axes[0], bags):
        record, _ = offline.load_rig_run(bag)
        pred = offline.twin_prediction(params, record)
        prep = pred.prep
        rows.append((bag.name, record.info.test_name, len(pred.periods), pred.run, pred.reason))
        if pred.periods:
            k = pred.periods[-1]['index']
            a, b = prep.periods[k]
            ax.plot(record.displacement_m[a:b + 1] * 1e3, prep.f[a:b + 1] * 1e-3, lw=1.0,
                    label='rig')
            st = slice(a - pred.i0, b + 1 - pred.i0)
            ax.plot(pred.series.z_m[st] * 1e3, pred.series.f_d_n[st] * 1e-3, lw=1.0,
                    label='twin')
            ax.set_title('%s, period %d\nforce NRMSE %.2f %% (run %.2f %%)'
                         % (bag.name, k, 100 * pred.periods[-1]['force_nrmse'],
                            100 * pred.run['force_nrmse']), fontsize=9)
        else:
            ax.text(0.5, 0.5, pred.reason or 'no steady period', transform=ax.transAxes,
                    ha='center', wrap=True, fontsize=8)
            ax.set_title(bag.name, fontsize=9)
        ax.set_xlabel('z [mm] (+ = compression)')
        ax.set_ylabel('F [kN]')
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    return _save(fig, out_dir, 'bags.png'), rows, ''


def build_report(out_dir, params=None, quick=False, bags_dir='bags', log=print):
    """Write the PNGs, report.md and report.rrd into ``out_dir``; return the page's path."""
    from hesa_optimizer_pkg.core.oracle import TwinEvaluator
    from hesa_twin_pkg.core import load_parameters
    from .recording import open_recording
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    params = params if params is not None else load_parameters()
    evaluator = TwinEvaluator(params=params)
    budget = 150 if quick else 400
    seeds = 2 if quick else 4
    kbudget = 80 if quick else 200
    t0 = time.perf_counter()
    rec = open_recording(save=out_dir / 'report.rrd')
    try:
        log('design-space maps...')
        f_space, space_rows = design_space_maps(params, rec.stream, out_dir)
        log('Hi-PSO vs PSO (budget %d, %d seeds)...' % (budget, seeds))
        f_conv, finals, best = convergence(evaluator, rec.stream, out_dir, budget, seeds)
        log('loops and power...')
        f_loops, f_power, loop_rows = loops_and_power(
            params, rec.stream, out_dir, None if best is None else best.best_values)
        log('k-fold (budget %d per group)...' % kbudget)
        f_kfold, kres = kfold_matrix(evaluator, rec.stream, out_dir, kbudget)
        log('sample bags...')
        f_bags, bag_rows, bag_reason = bag_validation(params, rec.stream, out_dir, bags_dir)
    finally:
        rec.close()
    elapsed = time.perf_counter() - t0
    page = _page(params, f_space, space_rows, f_conv, finals, budget, seeds, f_loops, f_power,
                 loop_rows, f_kfold, kres, kbudget, f_bags, bag_rows, bag_reason, elapsed)
    path = out_dir / 'report.md'
    with atomic_output(path) as tmp:
        tmp.write_text(page, encoding='utf-8')
    return path


def _page(params, f_space, space_rows, f_conv, finals, budget, seeds, f_loops, f_power,
          loop_rows, f_kfold, kres, kbudget, f_bags, bag_rows, bag_reason, elapsed):
    from hesa_twin_pkg.core import evaluate
    from hesa_twin_pkg.core.catalogue import STUDY_DUTY_CYCLES
    from hesa_twin_pkg.core.design import design_matrix
    from hesa_twin_pkg.core.validity import Validity
    L = ["# HESA twin: the study's figures regenerated", '',
         'Made by `hesa report` in %.0f s. The same data are in `report.rrd` '
         '(open with `rerun report.rrd`). Study numbers: spec `hi-pso-and-kfold.md` '
         '(Table IV).' % elapsed, '']
    # Table IV: the study's designs on this twin, and this twin's own k-fold optima
    d = np.array([[v[0] * 1e-3, v[1] * 1e-6, v[2], v[3]] for v in TABLE_IV.values()])
    x = design_matrix(params, bore_m=d[:, 0], motor_displacement_m3=d[:, 1],
                      gear_ratio=d[:, 2], torque_constant_nm_per_a=d[:, 3])
    res = evaluate(params, x, list(STUDY_DUTY_CYCLES.values()))
    L += ['## Table IV: local optima per learning cycle', '',
          '| cycle | study design (D mm, D_m cc, n_g, k_t) | study eta_r | this twin on the '
          "study's design (feasible?) | this twin's k-fold optimum (budget %d) | its eta_r | "
          'difference |' % kbudget, '|---|---|---|---|---|---|---|']
    groups = {g.group: g for g in kres.groups}
    for j, (name, v) in enumerate(TABLE_IV.items()):
        g = groups.get(name)
        own = ', '.join('%g' % u for u in g.design_catalogue_units.values()) if g else '-'
        own_eta = g.learning_objective if g else float('nan')   # the run's objective, eta_r
        if res.valid[j, j]:
            on_twin = '%.4f (%s, c_pk %.0f N s/m)' % (
                res.eta_r[j, j], 'yes' if res.feasible[j, j] else 'no',
                res.c_pk_ns_per_m[j, j])
        else:   # why, rather than an eta_r of 0
            on_twin = 'invalid: %s' % Validity(int(res.reason[j, j])).name
        L.append('| %s | %g, %g, %g, %.2f | %.4f | %s | %s | %.4f | %+.4f |' % (
            name, v[0], v[1], v[2], v[3], v[4], on_twin, own, own_eta, own_eta - v[4]))
    L += ['', "Differences: this twin is the spec's model with its own loss constants, not "
          "the study's rig-fitted one, so its efficiencies and optima differ from the study's; "
          'the column "difference" is this twin\'s optimum minus the study\'s eta_r. The '
          'k-fold here ran with a small budget (%d unique evaluations per group) to bound the '
          "report's time; `hesa kfold` runs the full one." % kbudget, '']
    L += ['## Design-space efficiency maps (Fig. 5 analogue)', '', '![](%s)' % f_space, '',
          '| cycle | slice D, D_m | best feasible n_g, k_t in the slice | eta_r |',
          '|---|---|---|---|']
    for r in space_rows:
        L.append('| %s | %g mm, %g cc | %.1f, %.3f | %.4f |' % r)
    hm, pm = np.array(finals['hi-pso'], float), np.array(finals['pso'], float)
    L += ['', '## Convergence: Hi-PSO vs conventional PSO (C2)', '', '![](%s)' % f_conv, '',
          'Budget %d unique evaluations, %d seeds each. Mean best eta_r: Hi-PSO %.4f, PSO '
          "%.4f (%+.2f %%); max: Hi-PSO %.4f, PSO %.4f. The study reports Hi-PSO's mean "
          "5.17 %% above PSO's over 10 trials with the same maximum."
          % (budget, seeds, np.nanmean(hm), np.nanmean(pm),
             100 * (np.nanmean(hm) / np.nanmean(pm) - 1), np.nanmax(hm), np.nanmax(pm)), '']
    L += ['## Force-displacement loops and power curves', '', '![](%s)' % f_loops, '',
          '![](%s)' % f_power, '', '| case | eta_r | c_pk [N s/m] | mean P_ele [W] | '
          'peak force [N] |', '|---|---|---|---|---|']
    for r in loop_rows:
        L.append('| %s | %.4f | %.0f | %.2f | %.0f |' % r)
    L += ['', "The study's Fig. 5 (rig vs twin at 10 mm / 1 Hz and 15 mm / 1 Hz) shows two "
          "unequal power peaks per period, from the rod; compare the prototype's R1 and R2 "
          'panels above (twin only: rig data are in the bag section).', '']
    chosen = kres.choice
    L += ['## k-fold cross-test matrix', '', '![](%s)' % f_kfold, '',
          "Chosen: the design learned on %s, mean testing eta_r %.4f (study: C2's design, "
          '0.5907).' % (chosen.group, chosen.testing_mean), '']
    L += ['## Sample bags: rig vs twin', '']
    if f_bags is None:
        L.append('Skipped: %s.' % bag_reason)
    else:
        L += ["Each bag is validated as `hesa validate` does it (the rig core's "
              '`validation`): the twin driven by the measured displacement from the state that '
              'repeats over the first steady period, compared per steady period; the figure '
              'shows the last compared period. The bags are emulated rig tests of the '
              "prototype with as-built constants that differ from the twin's defaults "
              '(`bags/README.md`), so the differences below are what a calibration '
              '(`hesa calibrate`) should remove.', '', '![](%s)' % f_bags, '',
              '| bag | periods compared | force NRMSE | peak force error | loop energy error | '
              'c_pk measured / twin [N s/m] | eta measured / twin |',
              '|---|---|---|---|---|---|---|']
        for name, _, n, r, reason in bag_rows:
            if not r:
                L.append('| %s | %d | %s | | | | |' % (name, n, reason or 'not compared'))
                continue
            L.append('| %s | %d | %.2f %% | %+.2f %% | %+.2f %% | %.0f / %.0f | %.4f / %.4f |'
                     % (name, n, 100 * r['force_nrmse'], 100 * r['peak_force_error'],
                        100 * r['energy_per_cycle_error'], r['c_pk_measured'], r['c_pk_twin'],
                        r['eta_measured'], r['eta_twin']))
    return '\n'.join(L) + '\n'
