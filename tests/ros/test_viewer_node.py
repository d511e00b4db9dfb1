"""The /hesa/viewer bridge over real DDS: a real twin excitation becomes loops in an .rrd."""

import json
from pathlib import Path
import time

from hesa_msgs.msg import DutyCycle
from hesa_msgs.srv import RunExcitation
from hesa_twin_pkg.core.catalogue import STUDY_DUTY_CYCLES
from hesa_twin_pkg.core.design import design_row
from hesa_twin_pkg.core.model import simulate_periodic
from hesa_twin_pkg.core.parameters import load_parameters
from hesa_twin_pkg.twin_node import publishing_grid
from hesa_viewer_pkg.core import readback, views
import numpy as np
from ros_helpers import call, stop_process, wait_for_service

RUN = '/hesa/twin/run_excitation'
RATE = 1000.0

TWIN_SAMPLES = '/hesa/twin/samples'
TWIN_EFFICIENCY = '/hesa/twin/efficiency'


def test_bridge_logs_every_period_of_a_real_excitation(node_processes, ros_node, tmp_path):
    rrd, stats_path = tmp_path / 'live.rrd', tmp_path / 'stats.json'
    node_processes.start('hesa_twin_pkg', 'twin_node', name='twin',
                         log_path=tmp_path / 'twin.log',
                         ros_args=['-p', 'sample_rate_hz:=%.1f' % RATE])
    viewer = node_processes.start('hesa_viewer_pkg', 'viewer_node', name='viewer',
                                  log_path=tmp_path / 'viewer.log',
                                  ros_args=['-p', 'save_path:=%s' % rrd,
                                            '-p', 'stats_path:=%s' % stats_path])
    client = wait_for_service(ros_node.node, RunExcitation, RUN)
    # the viewer's subscriptions must match before publishing starts (a volatile topic gives a
    # late reader nothing of what went before)
    deadline = time.monotonic() + 60.0
    while time.monotonic() < deadline and not all(
            ros_node.node.count_subscribers(t) >= 1 for t in (TWIN_SAMPLES, TWIN_EFFICIENCY)):
        ros_node.spin_once(0.1)
    time.sleep(1.0)  # discovery seen here: let the twin's publishers match the viewer too
    periods = 6
    answer = call(ros_node.executor, client, RunExcitation.Request(
        duty_cycle=DutyCycle(name='C5'), periods=periods, real_time_factor=2.0))
    assert answer.error_code == RunExcitation.Response.SUCCESS, answer.message
    time.sleep(periods / 5.0 / 2.0 + 3.0)   # C5 is 5 Hz: 0.6 s at 2x, then the stream timeout
    assert stop_process(viewer) == 0, (tmp_path / 'viewer.log').read_text()
    assert rrd.exists() and not rrd.with_name(rrd.name + '.part').exists()
    stats = json.loads(stats_path.read_text())
    params = load_parameters()
    cycle = STUDY_DUTY_CYCLES['C5']
    samples, stride = publishing_grid(params, cycle, RATE)
    n = samples // stride
    assert stats['messages']['/hesa/twin/samples'] == periods * n
    assert stats['periods_logged']['twin'] == periods and stats['partial_periods']['twin'] == 0
    ent = readback.read_entities(rrd)
    loops = readback.loop_entities(ent, 'twin')
    assert len(loops) == views.DEFAULT_KEEP
    strips = [s for p in loops for s in readback.strips(ent, p)]
    assert len(strips) == periods
    series = simulate_periodic(params, design_row(params), cycle, samples_per_period=samples)
    want_z = series.z_m[::stride] * 1e3          # the published nodes plus the closing one
    want_f = -series.f_d_n[::stride] * 1e-3
    for strip in strips:
        assert strip.shape == (n + 1, 2)
        np.testing.assert_allclose(strip[:, 0], want_z, rtol=1e-5, atol=1e-5)
        np.testing.assert_allclose(strip[:, 1], want_f, rtol=1e-5, atol=1e-5)
        assert np.all(np.abs(strip[0] - strip[-1]) <= 1e-4 * np.ptp(strip, axis=0))
    force = readback.scalars(ent, views.SERIES_FORCE + '/twin')
    assert force.size == periods * n
    assert readback.scalars(ent, views.POWER_ETA + '/twin').size == periods
    assert {'sim_time', 'stamp', 'log_time'} <= set(ent[views.SERIES_FORCE + '/twin'])


def test_a_recorded_twin_excitation_is_drawn_offline_as_the_live_view_draws_it(
        node_processes, ros_node, tmp_path):
    """
    A twin excitation recorded with hesa record, then hesa view BAG: the same loops, offline.

    Such a bag had been refused ("no /hesa/rig/samples topic") with a hint to start a live
    view and replay the bag into it.
    """
    from ros_helpers import run_cli, start_process
    node_processes.start('hesa_twin_pkg', 'twin_node', name='twin',
                         log_path=tmp_path / 'twin.log',
                         ros_args=['-p', 'sample_rate_hz:=%.1f' % RATE])
    client = wait_for_service(ros_node.node, RunExcitation, RUN)
    bag, log = tmp_path / 'twin_bag', tmp_path / 'record.log'
    recorder = start_process(['hesa', 'record', '--output', str(bag), '--topics', TWIN_SAMPLES,
                              TWIN_EFFICIENCY], log)
    deadline = time.monotonic() + 60.0
    while 'recording ' not in (log.read_text() if log.exists() else ''):
        assert time.monotonic() < deadline and recorder.poll() is None, log.read_text()
        time.sleep(0.1)
    deadline = time.monotonic() + 60.0
    while time.monotonic() < deadline and not all(
            ros_node.node.count_subscribers(t) >= 1 for t in (TWIN_SAMPLES, TWIN_EFFICIENCY)):
        ros_node.spin_once(0.1)
    time.sleep(1.0)  # the twin's publishers match the recorder's readers
    periods = 6
    answer = call(ros_node.executor, client, RunExcitation.Request(
        duty_cycle=DutyCycle(name='C5'), periods=periods, real_time_factor=2.0))
    assert answer.error_code == RunExcitation.Response.SUCCESS, answer.message
    time.sleep(periods / 5.0 / 2.0 + 4.0)
    assert stop_process(recorder) == 0, log.read_text()
    rrd = tmp_path / 'offline.rrd'
    done = run_cli('view', str(bag), '--save', str(rrd))
    assert done.returncode == 0, done.stderr
    params = load_parameters()
    cycle = STUDY_DUTY_CYCLES['C5']
    samples, stride = publishing_grid(params, cycle, RATE)
    n = samples // stride
    assert "the twin's excitation %d" % answer.excitation_id in done.stdout
    assert '%d samples, %d periods logged' % (periods * n, periods) in done.stdout
    assert '%d period figures' % periods in done.stdout
    ent = readback.read_entities(rrd)
    strips = [s for p in readback.loop_entities(ent, 'twin') for s in readback.strips(ent, p)]
    assert len(strips) == periods
    series = simulate_periodic(params, design_row(params), cycle, samples_per_period=samples)
    for strip in strips:     # the loops the live test checks, from the bag
        assert strip.shape == (n + 1, 2)
        np.testing.assert_allclose(strip[:, 0], series.z_m[::stride] * 1e3, rtol=1e-5,
                                   atol=1e-5)
        np.testing.assert_allclose(strip[:, 1], -series.f_d_n[::stride] * 1e-3, rtol=1e-5,
                                   atol=1e-5)
    assert readback.scalars(ent, views.SERIES_FORCE + '/twin').size == periods * n
    eta = readback.scalars(ent, views.POWER_ETA + '/twin')
    assert eta.size == periods
    np.testing.assert_allclose(eta, series.metrics['eta_r'], rtol=1e-9)
    # and hesa validate still refuses it, naming the way to see it
    refused = run_cli('validate', str(bag))
    assert refused.returncode == 3 and 'hesa view %s --save' % bag in refused.stderr


def test_a_value_out_of_range_is_refused_at_start_and_leaves_no_recording(node_processes,
                                                                          tmp_path):
    """Every node: the reason in one line, exit 2, no traceback; the viewer opens no file.

    The reason names the value (or the argument rcl could not parse) without rcl's C source
    locations.
    """
    rrd = tmp_path / 'refused.rrd'
    cases = [
        ('hesa_viewer_pkg', 'viewer_node', ['-p', 'save_path:=%s' % rrd,
                                            '-p', 'flush_period_s:=-1.0'], 'flush_period_s'),
        ('hesa_viewer_pkg', 'viewer_node', ['-p', 'save_path:=%s' % rrd,
                                            '-p', 'grpc_port:=70000'], 'grpc_port'),
        ('hesa_viewer_pkg', 'viewer_node', ['-p', 'save_path:=%s' % rrd,
                                            '-p', 'keep_periods:=0'], 'keep_periods'),
        ('hesa_twin_pkg', 'twin_node', ['-p', 'publish_period_s:=-1.0'], 'publish_period_s'),
        # constants the twin core refuses together (the rating below the initial pressure)
        ('hesa_twin_pkg', 'twin_node', ['-p', 'rated_pressure_pa:=100000.0'],
         'rated_pressure_pa'),
        ('hesa_rig_pkg', 'rig_emulator_node', ['-p', 'sample_rate_hz:=10.0'], 'sample_rate_hz'),
        # a file a parameter names that cannot be read
        ('hesa_rig_pkg', 'rig_emulator_node',
         ['-p', 'plant_parameters_file:=%s' % (tmp_path / 'missing.yaml')],
         'plant_parameters_file'),
        ('hesa_optimizer_pkg', 'optimizer_node',
         ['-p', 'twin_parameters_file:=%s' % (tmp_path / 'missing.yaml')],
         'twin_parameters_file'),
        # a command line rcl itself refuses (a private RCLError traceback, exit 1, before)
        ('hesa_twin_pkg', 'twin_node', ['-p', 'badsyntax'], "'-p badsyntax'"),
        ('hesa_rig_pkg', 'recorder_node', ['--params-file', str(tmp_path / 'missing.yaml')],
         'missing.yaml'),
    ]
    for k, (package, executable, ros_args, name) in enumerate(cases):
        log = tmp_path / ('node%d.log' % k)
        proc = node_processes.start(package, executable, log_path=log, ros_args=ros_args)
        assert proc.wait(timeout=60) == 2, log.read_text()
        text = log.read_text()
        assert 'refused at start' in text and name in text, text
        assert 'Traceback' not in text and '.c:' not in text, text
    assert sorted(p.name for p in tmp_path.iterdir() if 'refused' in p.name) == []


def _view_until(argv, log_path, ready, sig, settle_s=1.0):
    """Run ``hesa view ARGV`` until it prints ``ready``, then send ``sig``; its exit code."""
    from ros_helpers import start_process
    proc = start_process(['hesa', 'view', *argv], log_path)
    try:
        deadline = time.monotonic() + 120.0
        while ready not in log_path.read_text():
            assert proc.poll() is None and time.monotonic() < deadline, log_path.read_text()
            time.sleep(0.2)
        time.sleep(settle_s)
        proc.send_signal(sig)
        return proc.wait(timeout=60)
    finally:
        stop_process(proc)


def test_hesa_view_stopped_by_ctrl_c_or_sigterm_saves_its_whole_recording(tmp_path, ros_node):
    """
    A stop (Ctrl-C, or SIGTERM from a process manager) saves the whole recording.

    Live and from a bag, under its own name: SIGTERM had left a ``.part`` in bag mode, and
    the bridge's last log line failed on /rosout in live mode (rclpy's handlers shut its
    context first). A live view that heard nothing says why: it had saved a recording of the
    layout alone without a word. The first live case hears a rig's latched RigRun from this
    test's node; the second a graph that publishes nothing (an idle publisher); the third
    runs when neither is left, as with no graph in the domain.
    """
    import signal
    from hesa_bringup.verbs.view import NO_GRAPH, NOTHING_PUBLISHED
    from hesa_msgs.msg import RigRun, TwinEfficiency
    from hesa_twin_pkg.node_common import ROSOUT_ON_DEAD_CONTEXT
    from hesa_twin_pkg.topics import TOPICS
    from hesa_viewer_pkg.core.recording import free_port
    notes = {'live-idle': NOTHING_PUBLISHED.split(' in ')[0], 'live-term': NO_GRAPH.split(' (')[0]}
    run_topic, efficiency = TOPICS['/hesa/rig/run'], TOPICS['/hesa/twin/efficiency']
    publishers = [ros_node.node.create_publisher(RigRun, run_topic.name, run_topic.qos)]
    publishers[0].publish(RigRun(run_id=1, rig_id='test_rig'))
    bag = str(Path(__file__).resolve().parents[2] / 'bags' / 'prototype_10mm_1hz')
    cases = [('live-int', [], 'viewing the graph', signal.SIGINT),
             ('live-idle', [], 'viewing the graph', signal.SIGTERM),
             ('live-term', [], 'viewing the graph', signal.SIGTERM),
             ('bag-term', [bag, '--serve', '--grpc-port', str(free_port()),
                           '--web-port', str(free_port())], 'serving until Ctrl-C',
              signal.SIGTERM)]
    for name, argv, ready, sig in cases:
        if name != 'live-int' and publishers:  # the rig goes; an idle one comes, then goes
            ros_node.node.destroy_publisher(publishers.pop())
            if name == 'live-idle':
                publishers.append(ros_node.node.create_publisher(
                    TwinEfficiency, efficiency.name, efficiency.qos))
        rrd, log = tmp_path / (name + '.rrd'), tmp_path / (name + '.log')
        code = _view_until(argv + ['--save', str(rrd)], log, ready, sig,
                           settle_s=3.0 if name == 'live-idle' else 1.0)  # it is discovered
        text = log.read_text()
        assert code == 0, (name, text[-2000:])    # a clean stop, by either signal
        assert 'saved %s' % rrd in text and ROSOUT_ON_DEAD_CONTEXT not in text, text[-2000:]
        assert 'Traceback' not in text, text[-2000:]
        assert readback.read_entities(rrd), name   # the whole recording reads back
        for case, note in notes.items():
            assert (note in text) == (case == name), (name, case, text[-2000:])
    assert sorted(p.name for p in tmp_path.iterdir() if p.suffix != '.log') == [
        'bag-term.rrd', 'live-idle.rrd', 'live-int.rrd', 'live-term.rrd']
