"""Rerun views: real .rrd recordings written and read back (rerun.chunk.RrdReader, 0.41)."""

from pathlib import Path
import socket
import urllib.request

from hesa_rig_pkg.core.recording import Command, RigRecord, RunInfo, write_runs
from hesa_twin_pkg.core import load_parameters, simulate_periodic
from hesa_twin_pkg.core.catalogue import DutyCycle, STUDY_DUTY_CYCLES
from hesa_twin_pkg.core.design import design_row
from hesa_viewer_pkg.core import offline, readback, recording, views
from hesa_viewer_pkg.core.periods import PeriodSplitter
import numpy as np
import pandas as pd
import pytest


@pytest.fixture(scope='module')
def params():
    return load_parameters()


@pytest.fixture(scope='module')
def period(params):
    return simulate_periodic(params, design_row(params), STUDY_DUTY_CYCLES['C2'],
                             samples_per_period=400)


def _save(tmp_path, name='out.rrd'):
    return recording.open_recording(save=tmp_path / name)


def test_twin_loop_round_trip_equals_the_time_series(tmp_path, params, period):
    rec = _save(tmp_path)
    points = offline.log_twin_periods(rec.stream, period, periods=7, keep=5,
                                      bound_ns_per_m=params.damping_bound_ns_per_m)
    rec.close()
    assert not (tmp_path / 'out.rrd.part').exists()
    ent = readback.read_entities(tmp_path / 'out.rrd')
    loops = readback.loop_entities(ent, 'twin')
    assert loops == ['/hesa/loop/twin/slot%d' % i for i in range(5)]
    # 7 periods in 5 slots: slots 0 and 1 hold two periods each, the others one
    rows = {p: readback.strips(ent, p) for p in loops}
    assert [len(rows[p]) for p in loops] == [2, 2, 1, 1, 1]
    n = len(period.t_s)
    assert points == n
    for strip in rows[loops[0]]:
        assert strip.shape == (n, 2)
        # the loop closes (to the periodic solution's own tolerance, far below a pixel)
        assert np.all(np.abs(strip[0] - strip[-1]) <= 1e-4 * np.ptp(strip, axis=0))
        np.testing.assert_allclose(strip[:, 0], period.z_m * 1e3, rtol=1e-6, atol=1e-5)
        np.testing.assert_allclose(strip[:, 1], -period.f_d_n * 1e-3, rtol=1e-6, atol=1e-6)
    # compression force points up: F > 0 logged as negative y (Rerun's y points down)
    assert period.f_d_n[0] > 0 and rows[loops[0]][0][0, 1] < 0
    force = readback.scalars(ent, views.SERIES_FORCE + '/twin')
    assert force.size == 7 * (n - 1)
    np.testing.assert_allclose(force[: n - 1], period.f_d_n[:-1] * 1e-3)
    np.testing.assert_allclose(force[n - 1: 2 * (n - 1)], period.f_d_n[:-1] * 1e-3)
    p_ele = readback.scalars(ent, views.POWER_W + '/electrical_twin')
    np.testing.assert_allclose(p_ele[: n - 1], period.p_ele_w[:-1])
    eta = readback.scalars(ent, views.POWER_ETA + '/twin')
    np.testing.assert_allclose(eta, period.metrics['eta_r'])
    bound = readback.scalars(ent, views.POWER_CPK + '/bound')
    np.testing.assert_allclose(bound, params.damping_bound_ns_per_m)
    assert 'sim_time' in ent[loops[0]] and 'period' in ent[loops[0]]
    assert views.LOOP_AXES + '/labels' in ent


def _noisy_sine(rate=1000.0, f=1.5, amp=0.02, seconds=6.2, noise=5e-6, seed=1):
    rng = np.random.default_rng(seed)
    t = np.arange(int(seconds * rate)) / rate
    z = amp * np.sin(2 * np.pi * f * t) + rng.normal(0, noise, t.size)
    return t, z


def test_period_splitter_loses_no_period_across_batches():
    t, z = _noisy_sine()
    rng = np.random.default_rng(0)
    s = PeriodSplitter()
    periods = []
    i = 0
    while i < t.size:
        n = int(rng.integers(1, 300))
        periods += s.push({'t': t[i:i + n], 'z': z[i:i + n]})
        i += n
    periods += s.finish()
    # 6.2 s at 1.5 Hz: 9 whole periods (the 10th is 30 % complete and is dropped)
    assert len(periods) == 9 and s.partial == 1
    assert [p['index'] for p in periods] == list(range(9))
    for p in periods:
        assert p['t'][-1] - p['t'][0] == pytest.approx(1 / 1.5, abs=2e-3)
        assert p['z'][0] == p['z'][0] and abs(p['z'][0]) < 2e-4   # starts at the mid crossing
    # one batch gives the same periods
    s2 = PeriodSplitter()
    same = s2.push({'t': t, 'z': z}) + s2.finish()
    assert [p['t'].size for p in same] == [p['t'].size for p in periods]


def test_a_finished_stream_closes_its_last_whole_period():
    t = np.arange(300) / 100.0   # 3 periods of 1 Hz at 100 Hz, starting at z = 0 rising
    z = np.sin(2 * np.pi * t)
    s = PeriodSplitter()
    out = s.push({'t': t, 'z': z}) + s.finish()
    assert len(out) == 3 and s.partial == 0 and s.lead_in == 0
    assert out[-1]['z'].size == 101 and out[-1]['z'][-1] == out[-1]['z'][0]
    assert out[-1]['t'][-1] == pytest.approx(3.0)


def test_kfold_matrix_and_design_space(tmp_path, params):
    names = ['C1', 'C2', 'C3']
    eta = np.array([[0.6, 0.5, 0.4], [0.55, 0.61, 0.45], [0.3, 0.2, 0.62]])
    feas = np.array([[True, True, False], [True, True, True], [False, True, True]])
    from hesa_twin_pkg.core import evaluate
    from hesa_twin_pkg.core.catalogue import GEAR_RATIOS, TORQUE_CONSTANTS
    from hesa_twin_pkg.core.design import design_matrix
    ng, kt = np.meshgrid(GEAR_RATIOS, TORQUE_CONSTANTS)
    rows = design_matrix(params, bore_m=0.063, motor_displacement_m3=18e-6,
                         gear_ratio=ng.ravel(), torque_constant_nm_per_a=kt.ravel())
    res = evaluate(params, rows, [STUDY_DUTY_CYCLES['C2']])
    df = pd.DataFrame({'bore_m': rows[:, 0], 'motor_displacement_m3': rows[:, 1],
                       'gear_ratio': rows[:, 2], 'torque_constant_nm_per_a': rows[:, 3],
                       'cycle': 'C2', 'eta_r': res.eta_r[:, 0], 'feasible': res.feasible[:, 0],
                       'valid': res.valid[:, 0]})
    rec = _save(tmp_path)
    views.log_kfold(rec.stream, names, eta, feas, chosen=1, chosen_text='C2 design')
    _, _, grid, grid_feas = views.log_design_space(rec.stream, df, 0.063, 18e-6, cycle='C2')
    rec.close()
    ent = readback.read_entities(tmp_path / 'out.rrd')
    labels = ent[views.KFOLD_MATRIX + '/values']['Points2D:labels'][0]
    assert labels[0] == '0.600' and labels[2] == '0.400 x' and labels[6] == '0.300 x'
    assert len(labels) == 9
    assert 'Image:buffer' in ent[views.KFOLD_MATRIX]
    assert ent[views.KFOLD_MATRIX + '/chosen']['LineStrips2D:labels'][0] == [
        'chosen: learned on C2']
    assert ent[views.KFOLD_CHOSEN]['TextDocument:text'][0] == ['C2 design']
    # the map holds every cell of the slice, and a boundary exists between its regions
    assert grid.shape == (17, 81) and np.isfinite(grid).sum() == res.valid.sum()
    assert 0 < grid_feas.sum() < grid_feas.size
    segs = ent[views.DESIGN_MAP + '/boundary']['LineStrips2D:strips'][0]
    assert len(segs) == len(views.feasibility_boundary(grid_feas[::-1]))
    assert len(segs) > 0


def test_feasibility_boundary_of_a_block():
    f = np.zeros((4, 4), bool)
    f[1:3, 1:3] = True
    segs = views.feasibility_boundary(f)
    assert len(segs) == 8            # the 2 x 2 block's perimeter is 8 unit edges


def test_optimizer_swarm_and_best_from_a_traced_run(tmp_path):
    from hesa_optimizer_pkg.core.oracle import TwinEvaluator
    ev = TwinEvaluator()
    result, counting = offline.run_traced(ev, STUDY_DUTY_CYCLES['C2'], method='hi-pso',
                                          seed=1, budget=80)
    rec = _save(tmp_path)
    n_iter = offline.log_optimizer_run(rec.stream, 'hi-pso', result, counting)
    rec.close()
    ent = readback.read_entities(tmp_path / 'out.rrd')
    assert n_iter > 1
    feas = ent[views.SWARM_D_DM + '/feasible']['Points2D:positions']
    infeas = ent[views.SWARM_D_DM + '/infeasible']['Points2D:positions']
    swarm = [h for h in result.history if h.phase == 'swarm' and h.positions]
    assert len(feas) == len(infeas) == len(swarm)
    for f, i, h in zip(feas, infeas, swarm):
        assert len(f) + len(i) == len(h.positions)
        got = sorted(tuple(np.round(p, 3)) for p in f + i)
        want = sorted((round(p[0] * 1e3, 3), round(-p[1] * 1e6, 3)) for p in h.positions)
        assert got == want                                  # catalogue units, D_m up
    best = readback.scalars(ent, views.BEST + '/hi-pso')
    assert np.all(np.diff(best[np.isfinite(best)]) >= 0)     # best so far never falls
    assert ent[views.BEST + '/hi-pso']['evaluations'][-1] == counting.n_evaluations


def _write_rig_bag(path, params, cycle, periods=6, rate=1000.0):
    """Write a bag (rig core's write_runs) of the twin's steady state: a perfect rig."""
    n = int(round(rate / cycle.frequency_hz))
    ts = simulate_periodic(params, design_row(params), cycle, samples_per_period=n)
    stride = (len(ts.t_s) - 1) // n
    z = np.tile(ts.z_m[:-1:stride], periods)
    f = np.tile(ts.f_d_n[:-1:stride], periods)
    cur = np.tile(ts.current_a[:-1:stride], periods)
    info = RunInfo(run_id=3, rig_id='test', test_name='synthetic',
                   command=Command.sine(cycle.amplitude_m, cycle.frequency_hz, periods),
                   sample_rate_hz=rate, displacement_range_m=0.05, force_range_n=1e4,
                   voltage_range_v=50.0, current_range_a=5.0, source='emulator')
    record = RigRecord(info, np.arange(z.size) / rate, z, f,
                       cur * params.external_resistance_ohm, cur,
                       start_ns=1_700_000_000_000_000_000)
    write_runs(path, [record])
    return z, f


def test_bag_to_recording_holds_rig_and_twin_loops(tmp_path, params):
    cycle = DutyCycle(0.010, 1.0)
    z, f = _write_rig_bag(tmp_path / 'bag', params, cycle, periods=6)
    rec = _save(tmp_path)
    summary = offline.bag_to_recording(rec.stream, tmp_path / 'bag', params)
    rec.close()
    assert summary['samples'] == z.size and summary['valid'] and summary['runs'] == 1
    assert summary['initial_state'] == 'periodic'
    # periods run between up-crossings of z: the tiled record starts on one, so 6 periods of
    # samples give 4 whole periods after the first crossing armed below the mid level
    assert summary['periods'] == 4 and summary['points'] == [1001] * 4
    assert summary['twin_periods'] == 4 and summary['compared'] == 4
    ent = readback.read_entities(tmp_path / 'out.rrd')
    rig, twin = readback.loop_entities(ent, 'rig'), readback.loop_entities(ent, 'twin')
    assert len(rig) == len(twin) == 4
    # period 1 as the rig core detected it: one 1 s period after the second up-crossing
    a, b = summary['prediction'].prep.periods[1]
    assert b - a == 1000 and 2000 <= a <= 2001
    strip = readback.strips(ent, rig[1])[0]
    assert strip.shape == (1001, 2)
    np.testing.assert_allclose(strip[:, 0], z[a:b + 1] * 1e3, atol=1e-5)
    np.testing.assert_allclose(strip[:, 1], -f[a:b + 1] * 1e-3, atol=1e-6)
    # the twin with the rig's own constants predicts the measured force
    predicted = readback.strips(ent, twin[2])[0][:, 1]
    measured = readback.strips(ent, rig[2])[0][:, 1]
    err = np.sqrt(np.mean((predicted - measured) ** 2))
    assert err / np.ptp(f * 1e-3) < 0.03
    assert readback.scalars(ent, views.POWER_ETA + '/rig').size == 4
    # the per-period metrics logged are the rig core's validation, as `hesa validate` has them
    from hesa_rig_pkg.core.recording import load_runs
    from hesa_rig_pkg.core.validation import RUN_KEYS, validate_record
    want = validate_record(load_runs(tmp_path / 'bag')[0], params)
    assert [p['index'] for p in want['periods']] == [0, 1, 2, 3]
    for key in RUN_KEYS:
        assert summary['run'][key] == pytest.approx(want[key], rel=1e-12, abs=1e-15), key
    for entity, key, scale in (
            (views.VALIDATION + '/force_nrmse', 'force_nrmse', 100.0),
            (views.VALIDATION + '/peak_force_error', 'peak_force_error', 100.0),
            (views.POWER_CPK + '/rig', 'c_pk_measured', 1.0),
            (views.POWER_CPK + '/twin', 'c_pk_twin', 1.0),
            (views.POWER_ETA + '/rig', 'eta_measured', 1.0),
            (views.POWER_ETA + '/twin', 'eta_twin', 1.0)):
        np.testing.assert_allclose(readback.scalars(ent, entity),
                                   [scale * p[key] for p in want['periods']], rtol=1e-12,
                                   err_msg=entity)
    assert want['force_nrmse'] < 0.03
    assert ent[views.VALIDATION + '/force_nrmse']['period'] == [0, 1, 2, 3]


def _free_port():
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


def test_web_viewer_serves_on_localhost_only(tmp_path, period):
    grpc, web = _free_port(), _free_port()
    rec = recording.open_recording(serve=True, grpc_port=grpc, web_port=web)
    try:
        offline.log_twin_periods(rec.stream, period, periods=1)
        rec.stream.flush()
        assert rec.web_url.startswith('http://127.0.0.1:%d/' % web)
        with urllib.request.urlopen('http://127.0.0.1:%d/' % web, timeout=10) as page:
            assert page.status == 200
            body = page.read().decode('utf-8', 'replace')
        assert 'rerun' in body.lower()
        with socket.create_connection(('127.0.0.1', grpc), timeout=5):
            pass
        # bound to the loopback interface only
        import subprocess
        listening = subprocess.run(['ss', '-ltn'], capture_output=True, text=True).stdout
        for port in (grpc, web):
            lines = [ln for ln in listening.splitlines() if ':%d ' % port in ln]
            assert lines and all('127.0.0.1:%d' % port in ln for ln in lines), lines
    finally:
        rec.close()
    assert rec.server is None


def test_a_reopened_save_path_keeps_the_interrupted_recording_aside(tmp_path):
    """A viewer that died leaves FILE.rrd.part; one that reopens the path must not truncate it."""
    from hesa_viewer_pkg.core import readback
    from hesa_viewer_pkg.core.recording import open_recording
    save = tmp_path / 'live.rrd'
    first = open_recording(save=str(save))
    views.log_loop(first.stream, 'rig', np.linspace(0, 0.01, 50), np.linspace(0, 3e3, 50), 0,
                   1.0)
    first.stream.flush()
    first.stream.disconnect()                  # died: never closed, .part left behind
    assert first.part_path.exists() and not save.exists()
    second = open_recording(save=str(save))
    second.close()
    kept = sorted(tmp_path.glob('live.rrd.interrupted-*'))
    assert len(kept) == 1 and save.exists() and not first.part_path.exists()
    assert readback.loop_entities(readback.read_entities(kept[0]), 'rig')
    assert 'interrupted' in ' '.join(second.notes)


def test_the_report_regenerates_every_figure_the_page_and_its_recording(tmp_path, params):
    """``hesa report --quick`` end to end (it died in its k-fold step from 2026-12-12 on)."""
    import os
    from hesa_viewer_pkg.core import figures
    bags = tmp_path / 'bags'
    bags.mkdir()
    sample = Path(__file__).resolve().parents[2] / 'bags' / 'prototype_10mm_1hz'
    os.symlink(sample, bags / sample.name)
    out = tmp_path / 'report'
    page = figures.build_report(out, params, quick=True, bags_dir=bags, log=lambda *a: None)
    assert page == out / 'report.md'
    assert sorted(p.name for p in out.iterdir()) == [
        'bags.png', 'convergence.png', 'design_space.png', 'kfold.png', 'loops.png',
        'power.png', 'report.md', 'report.rrd']
    text = page.read_text()
    for figure in ('design_space.png', 'convergence.png', 'loops.png', 'kfold.png', 'bags.png'):
        assert '![](%s)' % figure in text, figure
    chosen = text.split('Chosen: the design learned on ')[1].split(',')[0]
    assert chosen in STUDY_DUTY_CYCLES
    assert '| prototype_10mm_1hz | ' in text and 'Skipped' not in text
    # the study's designs on this twin: an eta_r with feasibility and c_pk, or why not
    rows = [line for line in text.splitlines() if line.startswith('| C')][:6]
    assert len(rows) == 6 and all(' (yes, c_pk ' in r or ' (no, c_pk ' in r or
                                  '| invalid: ' in r for r in rows), rows
    ent = readback.read_entities(out / 'report.rrd')
    assert ent[views.KFOLD_MATRIX + '/chosen']['LineStrips2D:labels'][0] == [
        'chosen: learned on %s' % chosen]
    assert ('learned on %s' % chosen) in ent[views.KFOLD_CHOSEN]['TextDocument:text'][0][0]
