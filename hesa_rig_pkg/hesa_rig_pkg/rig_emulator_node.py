"""
The rig emulator node ``/hesa/rig``: stands in for a real test rig on the rig contract.

Serves ``~/start_test`` (hesa_msgs/srv/StartRigTest) and ``~/stop_test`` (std_srvs/Trigger),
publishes ``~/run`` (hesa_msgs/RigRun, reliable, transient local) at each test start and
``~/samples`` (hesa_msgs/RigSample, QoS from hesa_twin_pkg.topics) at ``sample_rate_hz``.

Timing: samples are produced in batches per timer tick; each carries its measurement time
(test start + k / rate) as stamp. The node's clock paces it: wall time normally, ``/clock``
when ``use_sim_time`` is set (faster than real time when a sim clock or a replay runs fast).
A tick never publishes more than ``max_batch_s`` of samples: when the node falls behind (a
stalled process, a clock jump) the overdue samples are not produced, the emulated test pauses
for that long (the stamps jump by it) and a warning counts them; there is never a backlog.

The plant (:mod:`core.emulator` through :mod:`..plant`) is the twin with the rig's as-built
constants (``plant_parameters_file``) plus servo lag, start from rest, sensor noise and
quantization, and the HPA/LPA pressure channels.
"""

import math
import threading
import time

from builtin_interfaces.msg import Time
from hesa_msgs.msg import RigCommand, RigRun, RigSample
from hesa_msgs.srv import StartRigTest
from hesa_twin_pkg.node_common import declare_parameters, StartRefused
from hesa_twin_pkg.topics import LATCHED_QOS, SAMPLES_PUBLISHER_QOS
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.node import Node
from std_srvs.srv import Trigger

from .core.rig_commands import CommandError, RigLimits, validate_command, validate_resistance
from .plant import PlantError, PlantFactory

#: RigSample.pressures_present bit of each plant pressure channel.
PRESSURE_BITS = {'hpa': 1, 'lpa': 2, 'cap': 4, 'rod': 8}

#: Node parameters: name -> (default, description, range or None, read_only).
PARAMETERS = {
    'rig_id': ('hesa_rig_emulator', 'rig id: RigSample.header.frame_id and RigRun.rig_id',
               None, True),
    'sample_rate_hz': (1000.0, 'DAQ sample rate of ~/samples [Hz] (a rig samples at 1-5 kHz)',
                       (1000.0, 5000.0), False),
    'plant_parameters_file': ('', "the plant's as-built constants (YAML); '' = hesa_rig_pkg's "
                              'config/rig_emulator.yaml', None, True),
    'servo_bandwidth_hz': (0.0, 'actuator tracking bandwidth (second-order servo) [Hz]; 0 = '
                           "the plant file's", (0.0, 500.0), False),
    'noise_enabled': (True, 'add sensor noise and 16-bit quantization to the measured channels',
                      None, False),
    'seed': (0, 'random seed of the sensor noise (each test draws from seed + run_id)',
             (0, 2**31 - 1), False),
    'publish_period_s': (0.01, 'period of the publishing timer [s] (read-only: set at start)',
                         (0.001, 0.1), True),
    'max_batch_s': (0.25, 'most samples one timer tick publishes, in seconds of test time; '
                    'overdue samples beyond it are skipped, never queued', (0.01, 1.0), False),
}


class _Test:
    """A running test: the plant and the pacing against the node's clock."""

    def __init__(self, run, plant, start_ns, rate_hz, duration_s):
        self.run = run
        self.plant = plant
        self.start_ns = start_ns
        self.rate = rate_hz
        self.total = int(round(duration_s * rate_hz)) + 1 if duration_s else 0
        self.produced = 0
        self.skipped = 0

    def stamp_ns(self, k):
        return self.start_ns + int(round((k + self.skipped) * 1e9 / self.rate))

    def due(self, now_ns):
        """Return the samples whose measurement time has come (capped at the end of the test)."""
        due = int(math.floor((now_ns - self.start_ns) * 1e-9 * self.rate)) + 1 - self.skipped
        return min(due, self.total) if self.total else due

    def finished(self):
        return self.total is not None and self.total > 0 and self.produced >= self.total


class RigEmulatorNode(Node):
    """The emulated rig behind the rig contract (start/stop services, run and samples)."""

    def __init__(self, **kwargs):
        super().__init__('rig', **kwargs)
        declare_parameters(self, PARAMETERS)
        try:
            self._plant_factory = PlantFactory(
                self.get_parameter('plant_parameters_file').value)
        except PlantError as err:
            raise StartRefused('plant_parameters_file: %s' % err) from err
        self._limits = RigLimits()
        self._warm_up()
        self._lock = threading.Lock()
        self._test = None
        self._run_id = 0
        group = ReentrantCallbackGroup()
        self.create_service(StartRigTest, '~/start_test', self._start_test, callback_group=group)
        self.create_service(Trigger, '~/stop_test', self._stop_test, callback_group=group)
        self._samples = self.create_publisher(RigSample, '~/samples', SAMPLES_PUBLISHER_QOS)
        self._runs = self.create_publisher(RigRun, '~/run', LATCHED_QOS)
        self._timer = self.create_timer(self.get_parameter('publish_period_s').value,
                                        self._publish_due,
                                        callback_group=MutuallyExclusiveCallbackGroup())
        self.get_logger().info('rig emulator ready: %s (%s)' % (
            self.resolve_service_name('~/start_test'), self._plant_factory.describe()))

    def _warm_up(self):
        """Load the twin's kernels before serving, so the first test starts on time."""
        started = time.monotonic()
        plant = self._plant_factory.make(validate_command(0, 1e-3, 1.0, 1), 1000.0,
                                         self._plant_factory.external_resistance_ohm)
        plant.take(20)
        self.get_logger().info('plant ready in %.1f s' % (time.monotonic() - started))

    # -- services ---------------------------------------------------------------------------
    def _start_test(self, request, response):
        try:
            command = validate_command(
                request.command.kind, request.command.amplitude_m, request.command.frequency_hz,
                request.command.periods, request.command.waveform_time_s,
                request.command.waveform_displacement_m, self._limits)
            r_ex = validate_resistance(request.external_resistance_ohm,
                                       self._plant_factory.external_resistance_ohm)
        except (CommandError, TypeError, ValueError) as err:
            response.error_code = StartRigTest.Response.INVALID_REQUEST
            response.message = str(err)
            return response
        with self._lock:
            if self._test is not None and not self._test.finished():
                response.error_code = StartRigTest.Response.BUSY
                response.message = 'test %d is running; stop it first (%s)' % (
                    self._test.run.run_id, self.resolve_service_name('~/stop_test'))
                return response
            self._run_id += 1
            run_id = self._run_id
        rate = float(self.get_parameter('sample_rate_hz').value)
        try:
            plant = self._plant_factory.make(
                command, rate, r_ex, servo_bandwidth_hz=self.get_parameter(
                    'servo_bandwidth_hz').value,
                noise=self.get_parameter('noise_enabled').value,
                seed=self.get_parameter('seed').value + run_id)
        except Exception as err:  # a request never kills the node
            self.get_logger().error('start_test failed: %r' % err)
            response.error_code = StartRigTest.Response.INTERNAL_ERROR
            response.message = 'the plant could not start: %s' % err
            return response
        start_ns = self.get_clock().now().nanoseconds
        run = self._run_msg(request, run_id, command, r_ex, rate, start_ns, plant)
        with self._lock:
            if self._test is not None and not self._test.finished():
                response.error_code = StartRigTest.Response.BUSY
                response.message = 'another test started meanwhile'
                return response
            self._test = _Test(run, plant, start_ns, rate, command.duration_s)
        self._runs.publish(run)
        response.error_code = StartRigTest.Response.SUCCESS
        response.run_id = run_id
        response.duration_s = command.duration_s
        response.message = 'test %d started: %s at %g Hz on %s' % (
            run_id, _describe(command), rate, self.resolve_topic_name('~/samples'))
        self.get_logger().info(response.message)
        return response

    def _stop_test(self, request, response):
        with self._lock:
            test, self._test = self._test, None
        running = test is not None and not test.finished()
        response.success = running
        response.message = ('test %d stopped after %d samples' % (test.run.run_id, test.produced)
                            if running else 'no test was running')
        return response

    def _run_msg(self, request, run_id, command, r_ex, rate, start_ns, plant):
        run = RigRun(run_id=run_id, rig_id=self.get_parameter('rig_id').value,
                     test_name=request.test_name, external_resistance_ohm=r_ex,
                     sample_rate_hz=rate, source='emulator')
        run.header.stamp = _time(start_ns)
        run.header.frame_id = run.rig_id
        run.design = plant.design_msg()
        run.command = RigCommand(kind=request.command.kind, amplitude_m=command.amplitude_m,
                                 frequency_hz=command.frequency_hz, periods=command.periods)
        if command.waveform_t is not None:
            run.command.waveform_time_s = command.waveform_t.tolist()
            run.command.waveform_displacement_m = command.waveform_z.tolist()
        ranges = plant.sensor_ranges()
        run.displacement_range_m = ranges['displacement_m']
        run.force_range_n = ranges['force_n']
        run.voltage_range_v = ranges['voltage_v']
        run.current_range_a = ranges['current_a']
        return run

    # -- publishing -------------------------------------------------------------------------
    def _publish_due(self):
        with self._lock:
            test = self._test
        if test is None or test.finished() or not self.context.ok():
            return  # a signal shut the context down: nothing may publish or log any more
        now_ns = self.get_clock().now().nanoseconds
        due = test.due(now_ns)
        cap = max(1, int(self.get_parameter('max_batch_s').value * test.rate))
        if due - test.produced > cap:
            behind = due - test.produced - cap
            test.skipped += behind
            due -= behind
            self.get_logger().warning('behind the clock: %d samples skipped (test paused %.3f s)'
                                      % (behind, behind / test.rate), throttle_duration_sec=5.0)
        n = due - test.produced
        if n <= 0:
            return
        try:
            block = test.plant.take(n)
        except Exception as err:  # the plant failed: end the test, keep serving
            self.get_logger().error('test %d ended by a plant error: %r' % (test.run.run_id, err))
            with self._lock:
                if self._test is test:
                    self._test = None
            return
        run_id = test.run.run_id
        got = len(block['z_m'])
        if got < n:  # the plant's command ended
            test.total = test.produced + got
        try:
            self._publish_block(test, block, got)
        except Exception:
            if not self.context.ok():  # shut down between samples: the test ends with it
                return
            raise
        test.produced += got
        if test.finished():
            from rclpy.duration import Duration
            acked = self._samples.wait_for_all_acked(Duration(seconds=10))
            if not self.context.ok():
                return
            self.get_logger().info('test %d finished: %d samples%s' % (
                run_id, test.produced, ', all acknowledged' if acked else
                ', not all acknowledged by the subscribers within 10 s'))

    def _publish_block(self, test, block, got):
        """Publish ``got`` samples of a plant block, stamped from sample ``test.produced``."""
        rig_id = test.run.rig_id
        run_id = test.run.run_id
        pressures = block.get('pressures') or {}
        mask = sum(PRESSURE_BITS[k] for k in pressures if k in PRESSURE_BITS)
        for j in range(got):
            sample = RigSample(run_id=run_id, displacement_m=float(block['z_m'][j]),
                               force_n=float(block['f_n'][j]),
                               load_voltage_v=float(block['u_v'][j]),
                               load_current_a=float(block['i_a'][j]), pressures_present=mask)
            for key, values in pressures.items():
                setattr(sample, 'pressure_%s_pa' % key, float(values[j]))
            sample.header.stamp = _time(test.stamp_ns(test.produced + j))
            sample.header.frame_id = rig_id
            self._samples.publish(sample)


def _time(ns):
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def _describe(command):
    if command.kind == 0:
        return 'sine %g mm at %g Hz for %s' % (command.amplitude_m * 1e3, command.frequency_hz,
                                               '%d periods' % command.periods if command.periods
                                               else 'until stopped')
    return 'waveform of %d points, %.3f s' % (command.waveform_t.size, command.duration_s)


def main(args=None):
    """Entry point of ``rig_emulator_node``."""
    from hesa_twin_pkg.node_common import run_node
    return run_node(RigEmulatorNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
