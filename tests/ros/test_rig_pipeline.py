"""The rig over real DDS: emulator -> record -> bag, replay timing, tracking twin, kills."""

import math
import os
import signal
import time

from hesa_msgs.msg import RigCommand, RigRun, RigSample, TrackingPeriod, TrackingSample
from hesa_msgs.srv import StartRigTest
from hesa_rig_pkg.core.bags import BagError, BagWriter, open_bag, qos_profile
from hesa_twin_pkg.topics import CLOCK_QOS, EVENTS_QOS, LATCHED_QOS, SAMPLES_QOS
import numpy as np
import pytest
from rclpy.qos import QoSProfile
from ros_helpers import call, run_cli, start_process, stop_process, wait_for_service
from rosgraph_msgs.msg import Clock
from std_srvs.srv import Trigger

START = '/hesa/rig/start_test'
STOP = '/hesa/rig/stop_test'
RATE = 1000.0


@pytest.fixture
def rig(node_processes, tmp_path):
    return node_processes.start('hesa_rig_pkg', 'rig_emulator_node', name='rig',
                                log_path=tmp_path / 'rig.log',
                                ros_args=['-p', 'sample_rate_hz:=%.1f' % RATE])


def sine(amplitude_m, frequency_hz, periods, name='test'):
    return StartRigTest.Request(test_name=name, command=RigCommand(
        kind=RigCommand.SINE, amplitude_m=amplitude_m, frequency_hz=frequency_hz,
        periods=periods))


def wait_log(path, text, timeout_s=60.0):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if path.exists() and text in path.read_text(errors='replace'):
            return
        time.sleep(0.1)
    raise AssertionError('%r not in %s within %.0f s' % (text, path, timeout_s))


def spin_for(ros_node, seconds, until=None):
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        if until is not None and until():
            return True
        ros_node.executor.spin_once(timeout_sec=0.02)
    return until is None


def until_quiet(received, log_path, text, quiet_s=1.0):
    """Return a spin_for predicate: ``text`` is in the log and ``received`` has stopped growing."""
    last = {'n': -1, 't': time.monotonic()}

    def done():
        now = time.monotonic()
        if len(received) != last['n']:
            last.update(n=len(received), t=now)
            return False
        return now - last['t'] >= quiet_s and text in log_path.read_text(errors='replace')
    return done


def start_recorder(tmp_path, bag, *extra):
    log = tmp_path / 'record.log'
    proc = start_process(['hesa', 'record', '--output', str(bag), *extra], log)
    wait_log(log, 'recording ')
    time.sleep(1.0)  # the recorder's readers match the publishers
    return proc, log


def stamps_ns(messages):
    return np.array([m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in messages],
                    dtype=np.int64)


def test_emulator_to_record_loses_nothing_and_both_readers_count_it(rig, ros_node, tmp_path):
    client = wait_for_service(ros_node.node, StartRigTest, START)
    bag_path = tmp_path / 'run'
    proc, log = start_recorder(tmp_path, bag_path)
    answer = call(ros_node.executor, client, sine(0.01, 2.0, 4))
    assert answer.error_code == StartRigTest.Response.SUCCESS, answer.message
    assert answer.duration_s == pytest.approx(2.0)
    published = int(round(answer.duration_s * RATE)) + 1
    # every sample is in the recorder's reader queue once acknowledged (a loaded host lags)
    wait_log(tmp_path / 'rig.log', 'all acknowledged', timeout_s=60.0)
    assert stop_process(proc) == 0, log.read_text()
    assert 'recorded' in log.read_text()
    with open_bag(bag_path) as bag:
        topics = bag.topics
        assert topics['/hesa/rig/samples'].count == published  # N published = N recorded
        assert topics['/hesa/rig/run'].count == 1
        assert topics['/hesa/rig/run'].offered_qos_profiles[0].durability.name == \
            'TRANSIENT_LOCAL'
        samples = [bag.decode(m) for m in bag.messages(['/hesa/rig/samples'])]
        (run,) = [bag.decode(m) for m in bag.messages(['/hesa/rig/run'])]
    assert run.run_id == answer.run_id and run.sample_rate_hz == RATE
    assert run.command.amplitude_m == 0.01 and run.source == 'emulator'
    assert {s.run_id for s in samples} == {answer.run_id}
    assert {s.header.frame_id for s in samples} == {run.rig_id}
    steps = np.diff(stamps_ns(samples))
    assert steps.min() == steps.max() == 1_000_000  # measurement times, uniform
    z = np.array([s.displacement_m for s in samples])
    assert 0.009 < z.max() < 0.011 and -0.011 < z.min() < -0.009  # servo lag, noise
    assert abs(z[0]) < 1e-4  # starts from rest

    from mcap.reader import make_reader
    (mcap_file,) = bag_path.glob('*.mcap')
    with open(mcap_file, 'rb') as f:
        reader = make_reader(f)
        counts = {}
        for _, channel, _ in reader.iter_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
    assert counts == {'/hesa/rig/samples': published, '/hesa/rig/run': 1}


def test_bad_requests_are_refused_with_reasons_and_the_rig_keeps_serving(rig, ros_node):
    client = wait_for_service(ros_node.node, StartRigTest, START)
    bad = {
        'amplitude': sine(0.5, 1.0, 1),
        'frequency': sine(0.01, 0.0, 1),
        'NaN': sine(math.nan, 1.0, 1),
        'velocity': sine(0.05, 10.0, 1),
        'last': sine(0.001, 0.001, 100),
    }
    reasons = {}
    for name, request in bad.items():
        answer = call(ros_node.executor, client, request)
        assert answer.error_code == StartRigTest.Response.INVALID_REQUEST, name
        reasons[name] = answer.message
    assert 'stroke' in reasons['amplitude'] and 'frequency_hz' in reasons['frequency']
    assert 'finite' in reasons['NaN'] and 'velocity' in reasons['velocity']
    assert 'may last' in reasons['last']
    waveform = StartRigTest.Request(command=RigCommand(
        kind=RigCommand.WAVEFORM, waveform_time_s=[0.0, 0.5, 0.4],
        waveform_displacement_m=[0.0, 0.001, 0.0]))
    answer = call(ros_node.executor, client, waveform)
    assert answer.error_code == StartRigTest.Response.INVALID_REQUEST
    assert 'increase' in answer.message
    answer = call(ros_node.executor, client, StartRigTest.Request(command=RigCommand(kind=7)))
    assert answer.error_code == StartRigTest.Response.INVALID_REQUEST and 'kind' in \
        answer.message
    resistance = sine(0.01, 1.0, 1)
    resistance.external_resistance_ohm = -3.0
    answer = call(ros_node.executor, client, resistance)
    assert answer.error_code == StartRigTest.Response.INVALID_REQUEST

    good = call(ros_node.executor, client, sine(0.01, 1.0, 0))  # until stopped
    assert good.error_code == StartRigTest.Response.SUCCESS, good.message
    busy = call(ros_node.executor, client, sine(0.01, 1.0, 1))
    assert busy.error_code == StartRigTest.Response.BUSY and 'stop' in busy.message
    stop = wait_for_service(ros_node.node, Trigger, STOP)
    stopped = call(ros_node.executor, stop, Trigger.Request())
    assert stopped.success and 'stopped' in stopped.message
    waveform = StartRigTest.Request(command=RigCommand(
        kind=RigCommand.WAVEFORM, waveform_time_s=[0.0, 0.25, 0.5],
        waveform_displacement_m=[0.0, 0.002, 0.0]))
    again = call(ros_node.executor, client, waveform)
    assert again.error_code == StartRigTest.Response.SUCCESS, again.message
    assert again.run_id == good.run_id + 1 and again.duration_s == pytest.approx(0.5)
    assert rig.poll() is None


def write_rig_bag(path, n=2000, rate_hz=1000.0):
    """Write a bag of a RigRun and ``n`` RigSamples at ``rate_hz`` (log time = stamp)."""
    from hesa_rig_pkg.core.bags import typestore
    store = typestore()
    Header = store.types['std_msgs/msg/Header']
    Time = store.types['builtin_interfaces/msg/Time']
    t0 = 1_000_000_000_000
    step = int(round(1e9 / rate_hz))
    with BagWriter(path) as bag:
        bag.add_topic('/hesa/rig/run', 'hesa_msgs/msg/RigRun',
                      [qos_profile('reliable', 'transient_local', 1)])
        bag.add_topic('/hesa/rig/samples', 'hesa_msgs/msg/RigSample',
                      [qos_profile('reliable', 'volatile', 1000)])
        from rclpy.serialization import serialize_message
        run = RigRun(run_id=9, rig_id='bag_rig', sample_rate_hz=rate_hz, source='test')
        run.header.stamp.sec, run.header.stamp.nanosec = divmod(t0, 10**9)
        bag.write('/hesa/rig/run', t0, serialize_message(run))
        for i in range(n):
            t = t0 + i * step
            sample = store.types['hesa_msgs/msg/RigSample'](
                header=Header(stamp=Time(sec=t // 10**9, nanosec=t % 10**9), frame_id='bag_rig'),
                run_id=9, displacement_m=0.01 * math.sin(2 * math.pi * i / rate_hz),
                force_n=float(i), load_voltage_v=0.0, load_current_a=0.0, pressures_present=0,
                pressure_hpa_pa=0.0, pressure_lpa_pa=0.0, pressure_cap_pa=0.0,
                pressure_rod_pa=0.0)
            bag.write_message('/hesa/rig/samples', t, sample)
    return t0, step


@pytest.mark.parametrize('rate', [1.0, 2.0])
def test_replay_keeps_the_recorded_timing_qos_and_clock(ros_node, tmp_path, rate):
    n = 600  # 3 s at 200 Hz: the timing, not the throughput (see benchmarks/)
    t0, step = write_rig_bag(tmp_path / 'bag', n, rate_hz=200.0)
    got, arrivals, clocks, runs = [], [], [], []

    def on_sample(msg, info):
        got.append(msg)
        arrivals.append(info['received_timestamp'] * 1e-9)  # DDS reception, not our callback

    node = ros_node.node
    deep = QoSProfile(depth=100_000, reliability=SAMPLES_QOS.reliability,
                      durability=SAMPLES_QOS.durability)  # this test process may lag behind
    node.create_subscription(RigSample, '/hesa/rig/samples', on_sample, deep)
    node.create_subscription(Clock, '/clock', clocks.append, CLOCK_QOS)
    log = tmp_path / 'replay.log'
    proc = start_process(['hesa', 'replay', str(tmp_path / 'bag'), '--rate', str(rate),
                          '--wait-for-subscribers', '30', '--delay', '1'], log)
    try:
        assert spin_for(ros_node, 60.0, lambda: len(got) >= n // 4), (len(got),
                                                                      log.read_text())
        # a late subscriber still gets the run description (transient local, as recorded)
        node.create_subscription(RigRun, '/hesa/rig/run', runs.append, LATCHED_QOS)
        assert spin_for(ros_node, 60.0, lambda: len(got) >= n and runs), (len(got), len(runs))
        spin_for(ros_node, 0.5)
        assert proc.wait(timeout=30.0) == 0, log.read_text()
    finally:
        stop_process(proc)
    assert len(got) == n
    assert runs and runs[0].run_id == 9
    assert (stamps_ns(got) == t0 + step * np.arange(n)).all()  # stamps as recorded
    expected = np.arange(n) * step * 1e-9 / rate
    arrived = np.array(arrivals) - arrivals[0]
    error = arrived - expected
    assert np.median(np.abs(error - np.median(error))) < 0.01  # within 10 ms, loaded host
    assert arrived[-1] == pytest.approx(expected[-1], abs=0.1 + 0.05 * expected[-1])
    gaps = np.diff(arrived)
    assert np.percentile(gaps, 50) < 2 * step * 1e-9 / rate
    clock_ns = np.array([c.clock.sec * 10**9 + c.clock.nanosec for c in clocks])
    assert len(clock_ns) > 10 and (np.diff(clock_ns) >= 0).all()
    assert clock_ns[0] <= t0 + 200_000_000 and clock_ns[-1] >= t0 + (n - 1) * step - 50_000_000


def test_replay_refuses_a_missing_bag(tmp_path):
    done = run_cli('replay', str(tmp_path / 'nothing'))
    assert done.returncode == 3 and 'does not exist' in done.stderr


def emulator_constants_file(path):
    """Write the emulator's as-built twin constants as the twin node's parameter file."""
    import yaml
    from hesa_rig_pkg.core.emulator import load_emulator_config
    values = {k: list(v) if isinstance(v, tuple) else v
              for k, v in load_emulator_config().params.as_dict().items()}
    path.write_text(yaml.safe_dump({'/hesa/twin': {'ros__parameters': values}}))
    return path


#: TrackingPeriod vs hesa validate on the same period of an emulated run: the metrics are the
#: same code (validation.period_metrics) over the same samples; what differs is the twin run
#: (from rest and plain filtered velocity vs the periodic state and reversal-refined velocity),
#: worth ~1e-3 of NRMSE, a few 1e-3 of peak force and twin eta, 3e-4 of the measured loop
#: energy (the velocity near reversals) at 10 mm / 1 Hz; c_pk measured is the same number.
#: Absolute for the relative errors and eta, relative for energies and c_pk.
# The live tracking twin drives the twin with the raw displacement and the filtered velocity;
# hesa validate also smooths z and places each stroke reversal by a local cubic fit (80 ms of
# look-ahead the live twin does not take). One reversal sample off costs ~1.7 % force NRMSE
# in its period, so the live force NRMSE may exceed validation's by up to 2 %.
TRACKING_VS_VALIDATION = {'force_nrmse': ('abs', 2e-2), 'peak_force_error': ('abs', 1e-2),
                          'energy_measured_j': ('rel', 1e-3), 'energy_twin_j': ('rel', 5e-3),
                          'c_pk_measured_ns_per_m': ('rel', 1e-9),
                          'c_pk_twin_ns_per_m': ('rel', 1.5e-2), 'eta_measured': ('abs', 1e-3),
                          'eta_twin': ('abs', 5e-3)}


def test_tracking_twin_follows_the_emulator(node_processes, ros_node, tmp_path):
    from hesa_rig_pkg.core.emulator import load_emulator_config
    from hesa_rig_pkg.core.recording import load_runs
    from hesa_rig_pkg.core.tracking import PERIOD_FIELDS
    from hesa_rig_pkg.core.validation import validate_record
    node_processes.start('hesa_rig_pkg', 'rig_emulator_node', name='rig',
                         log_path=tmp_path / 'rig.log')
    node_processes.start('hesa_twin_pkg', 'twin_node', name='twin',
                         log_path=tmp_path / 'twin.log',
                         params_file=emulator_constants_file(tmp_path / 'as_built.yaml'))
    periods, samples = [], []
    node = ros_node.node
    node.create_subscription(TrackingPeriod, '/hesa/twin/tracking_period', periods.append,
                             EVENTS_QOS)
    node.create_subscription(TrackingSample, '/hesa/twin/tracking', samples.append,
                             SAMPLES_QOS)
    client = wait_for_service(ros_node.node, StartRigTest, START)
    wait_log(tmp_path / 'twin.log', 'twin ready')
    bag_path = tmp_path / 'tracked'
    recorder, record_log = start_recorder(tmp_path, bag_path)
    answer = call(ros_node.executor, client, sine(0.01, 1.0, 7))
    assert answer.error_code == StartRigTest.Response.SUCCESS, answer.message
    # the run is over once the rig has every sample acknowledged and the twin has been
    # quiet for a second (it tracks a little behind the rig)
    assert spin_for(ros_node, 60.0, until_quiet(samples, tmp_path / 'rig.log',
                                                'all acknowledged')), \
        (tmp_path / 'rig.log').read_text()
    assert len(periods) >= 5, (tmp_path / 'twin.log').read_text()
    # a process manager's stop: the bag is finished and hesa record exits 0, as on Ctrl-C
    assert stop_process(recorder, sig=signal.SIGTERM) == 0, record_log.read_text()
    assert [p.period_index for p in periods] == list(range(len(periods)))
    assert all(p.run_id == answer.run_id for p in periods)
    for p in periods:
        assert p.period_s == pytest.approx(1.0, abs=0.005)
    # the twin has the emulator's constants: small residual once past the start-up
    assert min(p.force_nrmse for p in periods) < 0.02
    assert max(p.force_nrmse for p in periods) < 0.05, [p.force_nrmse for p in periods]
    assert all(abs(p.eta_twin - p.eta_measured) < 0.05 for p in periods)
    lags = np.array([s.lag_s for s in samples])
    assert len(samples) > 4000
    assert np.percentile(lags, 99) < 1.0  # under one period (1 s) at 1 kHz
    residual = np.array([s.force_residual_n for s in samples])
    np.testing.assert_allclose(residual, [s.force_measured_n - s.force_twin_n
                                          for s in samples])

    # the same run through hesa validate's core: its figures for the same periods
    (record,) = load_runs(bag_path)
    result = validate_record(record, load_emulator_config().params)
    assert result['periods_compared'] >= 3
    step_ns = 1e9 / RATE
    matched = 0
    for v in result['periods'][1:]:  # the first steady period: the rig still settles
        start_ns = record.start_ns + v['t_start_s'] * 1e9
        end_ns = start_ns + v['period_s'] * 1e9
        # a TrackingPeriod runs between crossings, validation's period between the first
        # samples at or after them (noise may move a crossing by a sample: then not the same)
        same = [p for p in periods
                if 0 <= end_ns - stamps_ns([p])[0] < step_ns + 1e3
                and 0 <= start_ns - (stamps_ns([p])[0] - p.period_s * 1e9) < step_ns + 1e3]
        if not same:
            continue
        matched += 1
        for name, (kind, tol) in TRACKING_VS_VALIDATION.items():
            got, want = getattr(same[0], name), v[PERIOD_FIELDS[name]]
            limit = tol * abs(want) if kind == 'rel' else tol
            assert abs(got - want) <= limit, (name, got, want, same[0].period_index)
    assert matched >= 2, (result['periods'], periods)


def test_killed_recorder_leaves_a_refused_bag_that_repairs(rig, ros_node, tmp_path):
    client = wait_for_service(ros_node.node, StartRigTest, START)
    bag_path = tmp_path / 'killed'
    proc, log = start_recorder(tmp_path, bag_path)
    asked = time.monotonic()
    answer = call(ros_node.executor, client, sine(0.01, 1.0, 0))
    assert answer.error_code == StartRigTest.Response.SUCCESS
    time.sleep(3.0)
    os.killpg(proc.pid, signal.SIGKILL)  # a real kill: no cleanup runs
    running_s = time.monotonic() - asked  # the test ran at most this long before the kill
    proc.wait()
    with pytest.raises(BagError, match='hesa record --repair'):
        open_bag(bag_path)
    done = run_cli('record', '--repair', str(bag_path))
    assert done.returncode == 0, done.stderr
    with open_bag(bag_path) as bag:
        samples = [bag.decode(m) for m in bag.messages(['/hesa/rig/samples'])]
    # everything up to the last flushed chunk (at most ~1 s before the kill), no holes
    assert 1000 <= len(samples) <= running_s * RATE + 1
    steps = np.diff(stamps_ns(samples))
    assert steps.min() == steps.max() == 1_000_000
    assert (tmp_path / 'killed.damaged').is_dir()


def test_the_graph_records_each_rig_test(rig, node_processes, ros_node, tmp_path):
    out = tmp_path / 'recordings'
    node_processes.start('hesa_rig_pkg', 'recorder_node', name='recorder',
                         log_path=tmp_path / 'recorder.log',
                         ros_args=['-p', 'output_dir:=%s' % out, '-p', 'idle_close_s:=0.5'])
    wait_log(tmp_path / 'recorder.log', 'recorder ready')
    client = wait_for_service(ros_node.node, StartRigTest, START)
    time.sleep(1.0)
    answer = call(ros_node.executor, client, sine(0.005, 2.0, 2))
    assert answer.error_code == StartRigTest.Response.SUCCESS
    wait_log(tmp_path / 'recorder.log', 'complete', timeout_s=30.0)
    (bag_path,) = out.glob('rig_run_%d_*' % answer.run_id)
    with open_bag(bag_path) as bag:
        assert bag.topics['/hesa/rig/samples'].count == 1001
        assert bag.topics['/hesa/rig/run'].count == 1
