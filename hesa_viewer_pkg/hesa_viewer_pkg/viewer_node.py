"""
``/hesa/viewer``: the Rerun bridge of the graph (a thin ROS adapter over ``core.views``).

Subscribes, with the QoS of ``hesa_twin_pkg.topics``, to the twin's samples and efficiency,
the rig's samples and run, the tracking twin's samples and periods, and the optimizer's
progress. Callbacks only append the message's numbers to a buffer; a timer
(``flush_period_s``) drains the buffers and logs them in batches (one ``send_columns`` per
entity and batch), and cuts the samples into periods (``core.periods``) so that every
completed period becomes one loop strip. A stream that changes (new excitation_id or
run_id) or goes quiet for ``stream_timeout_s`` closes its last period; no period is dropped
while the subscription keeps up (SAMPLES_QOS keeps 1000 samples per subscriber).

Parameters: ``save_path`` (.rrd file, written as .part then renamed on shutdown), ``serve``
(web viewer + gRPC on localhost, the URL is logged), ``spawn`` (native viewer),
``grpc_port``, ``web_port``, ``keep_periods``, ``flush_period_s``, ``stream_timeout_s``,
``stats_path`` (JSON counters written on shutdown, for the benchmark).
"""

import json
import os
import threading
import time

from hesa_rig_pkg.drain import BatchReader
from hesa_twin_pkg.node_common import declare_parameters, run_node
from hesa_twin_pkg.topics import NAMESPACE, SAMPLES_PUBLISHER_QOS, SAMPLES_QOS, TOPICS
import numpy as np
from rclpy.exceptions import InvalidHandle
from rclpy.node import Node
from rclpy.qos import QoSProfile

from .core import views
from .core.periods import PeriodSplitter
from .core.recording import headless, open_recording

#: Node parameters: name -> (default, description, range or None, read_only). Every one is
#: read once at start (the recording, its sinks and the timer are made then), so each is
#: read-only: a set at run time is refused rather than silently ignored.
PARAMETERS = {
    'save_path': ('', 'write the recording to this .rrd file (empty: do not save)', None, True),
    'serve': (False, 'serve the web viewer and the gRPC proxy on localhost', None, True),
    'spawn': (False, 'start the native Rerun viewer', None, True),
    'grpc_port': (9876, 'gRPC port of --serve (localhost)', (1, 65535), True),
    'web_port': (9090, 'HTTP port of the web viewer of --serve (localhost)', (1, 65535), True),
    'keep_periods': (views.DEFAULT_KEEP, 'force-displacement loops kept visible', (1, 1000),
                     True),
    'flush_period_s': (0.1, 'wall-clock period of the batch logging timer [s]', (0.01, 10.0),
                       True),
    'stream_timeout_s': (1.0, 'a sample stream silent this long is over (its last period '
                              'is closed) [s]', (0.05, 600.0), True),
    'stats_path': ('', 'write message/row/period counters as JSON here on shutdown', None,
                   True),
}

#: Reader queue depth of the event topics (efficiency, run, progress).
EVENT_READER_DEPTH = 100


def _stamp_s(header):
    return header.stamp.sec + 1e-9 * header.stamp.nanosec


#: Most messages one subscription callback takes from its queue at a time (then the executor
#: serves the others: the timer, the other topics).
DRAIN_LIMIT = 2000


class _Stream:
    """Buffer and period splitter of one sample source (twin, rig or tracking)."""

    def __init__(self, source, fields):
        self.source = source
        self.fields = fields
        self.rows = []                  # tuples (stamp, log_time, *fields), appended by callbacks
        self.key = None                 # excitation_id / run_id of the current stream
        self.origin = None              # first stamp of the stream (sim_time = stamp - origin)
        self.splitter = PeriodSplitter()
        self.last_arrival = None
        self.received = 0
        # the stream closed by silence: (key, origin), so that the same key resuming (a
        # stalled publisher or reader, a network hiccup) keeps its time axis (the splitter
        # keeps its period numbering across streams)
        self.paused = None


class ViewerNode(Node):
    """The Rerun bridge: subscribe, buffer, log in batches."""

    def __init__(self, recording=None, **kwargs):
        super().__init__('viewer', namespace=NAMESPACE, **kwargs)
        # before the recording is opened: a refused value leaves no file behind
        declare_parameters(self, PARAMETERS)
        get = lambda n: self.get_parameter(n).value  # noqa: E731
        self.keep = int(get('keep_periods'))
        self.stream_timeout_s = float(get('stream_timeout_s'))
        self.stats_path = get('stats_path')
        if recording is None:
            save = get('save_path') or None
            serve = bool(get('serve')) or (not save and not get('spawn') and headless())
            recording = open_recording(save=save, serve=serve, spawn=bool(get('spawn')),
                                       grpc_port=int(get('grpc_port')),
                                       web_port=int(get('web_port')))
        self.recording = recording
        self.rec = recording.stream
        if recording.web_url:
            self.get_logger().info('web viewer: %s (gRPC %s)' % (recording.web_url,
                                                                 recording.grpc_url))
        if recording.save_path:
            self.get_logger().info('saving to %s' % recording.save_path)
        for note in recording.notes:
            self.get_logger().warning(note)
        self._lock = threading.Lock()
        self.streams = {
            'twin': _Stream('twin', ('z', 'v', 'f', 'pe', 'pm')),
            'rig': _Stream('rig', ('z', 'f', 'u', 'i')),
            'tracking': _Stream('tracking', ('z', 'v', 'fm', 'ft', 'res', 'pmm', 'pmt', 'plm',
                                             'plt')),
        }
        self._events = {'efficiency': [], 'tracking_period': [], 'progress': []}
        self.rows_logged = 0
        self.periods_logged = {'twin': 0, 'rig': 0, 'tracking': 0}
        self.messages = {}
        self.start_wall = time.monotonic()
        self.start_cpu = time.process_time()
        self._bound = self._damping_bound()
        self._best = {}
        self._subscribe()
        self._timer = self.create_timer(float(get('flush_period_s')), self._flush)

    @staticmethod
    def _damping_bound():
        try:
            from hesa_twin_pkg.core.parameters import load_parameters
            return float(load_parameters().damping_bound_ns_per_m)
        except Exception:  # noqa: B902 - the bound is decoration, the view works without it
            return None

    def _subscribe(self):
        def sub(name, callback):
            topic = TOPICS[name]
            self.messages[name] = 0
            # readers keep more than the topics' profiles (depth does not enter QoS matching):
            # a sample stream as much as its publisher (10 s at 5 kHz), so a logging stall
            # loses no sample; a latched topic (depth 1 for late joiners) 100, so a burst of
            # periods (10 a second at C5 x 2) loses none
            qos = topic.qos
            depth = SAMPLES_PUBLISHER_QOS.depth if qos == SAMPLES_QOS else max(
                qos.depth, EVENT_READER_DEPTH)
            qos = QoSProfile(history=qos.history, depth=depth, reliability=qos.reliability,
                             durability=qos.durability)
            holder = []

            def drain(msg):
                # one executor wake-up per message costs ~5 ms on an idle VM (measured:
                # 160 msg/s at 0.8 core idle, 1000 msg/s at 0.25 core under load), so each
                # wake-up takes everything already queued on this subscription
                callback(msg)
                try:
                    queued = BatchReader.take(holder[0], DRAIN_LIMIT)
                except InvalidHandle:            # destroyed while shutting down
                    return
                for queued_msg in queued:
                    callback(queued_msg)
            holder.append(self.create_subscription(topic.msg_class(), topic.name, drain, qos))
        sub(NAMESPACE + '/twin/samples', self._on_twin)
        sub(NAMESPACE + '/twin/efficiency', lambda m: self._event('efficiency', m))
        sub(NAMESPACE + '/rig/samples', self._on_rig)
        sub(NAMESPACE + '/rig/run', self._on_run)
        sub(NAMESPACE + '/twin/tracking', self._on_tracking)
        sub(NAMESPACE + '/twin/tracking_period', lambda m: self._event('tracking_period', m))
        sub(NAMESPACE + '/optimizer/progress', lambda m: self._event('progress', m))

    # --- callbacks: append numbers only ------------------------------------------------
    def _append(self, stream, key, msg, values):
        now = time.time()
        with self._lock:
            s = self.streams[stream]
            s.rows.append((key, _stamp_s(msg.header), now) + values)
            s.last_arrival = time.monotonic()
            s.received += 1

    def _on_twin(self, m):
        self.messages[NAMESPACE + '/twin/samples'] += 1
        self._append('twin', m.excitation_id, m, (m.displacement_m, m.velocity_m_per_s,
                                                  m.force_n, m.electrical_power_w,
                                                  m.mechanical_power_w))

    def _on_rig(self, m):
        self.messages[NAMESPACE + '/rig/samples'] += 1
        self._append('rig', m.run_id, m, (m.displacement_m, m.force_n, m.load_voltage_v,
                                          m.load_current_a))

    def _on_tracking(self, m):
        self.messages[NAMESPACE + '/twin/tracking'] += 1
        self._append('tracking', m.run_id, m, (
            m.displacement_m, m.velocity_m_per_s, m.force_measured_n, m.force_twin_n,
            m.force_residual_n, m.mechanical_power_measured_w, m.mechanical_power_twin_w,
            m.load_power_measured_w, m.load_power_twin_w))

    def _on_run(self, m):
        self.messages[NAMESPACE + '/rig/run'] += 1
        if m.command.frequency_hz > 0:
            with self._lock:
                for name in ('rig', 'tracking'):
                    self.streams[name].splitter.period_hint_s = 1.0 / m.command.frequency_hz

    def _event(self, kind, m):
        topic = {'efficiency': '/twin/efficiency', 'tracking_period': '/twin/tracking_period',
                 'progress': '/optimizer/progress'}[kind]
        self.messages[NAMESPACE + topic] += 1
        with self._lock:
            self._events[kind].append((time.time(), m))

    # --- timer: log in batches -----------------------------------------------------------
    def _flush(self):
        with self._lock:
            batches = {}
            for name, s in self.streams.items():
                batches[name], s.rows = s.rows, []
            events = dict(self._events)
            self._events = {k: [] for k in self._events}
        for name, rows in batches.items():
            self._log_stream(self.streams[name], rows)
        self._log_events(events)
        for s in self.streams.values():
            if (s.key is not None and s.last_arrival is not None
                    and time.monotonic() - s.last_arrival > self.stream_timeout_s):
                self._close_stream(s, silent=True)

    def _log_stream(self, s, rows):
        if not rows:
            return
        keys = np.array([r[0] for r in rows])
        cuts = np.flatnonzero(np.diff(keys)) + 1
        for part in np.split(np.arange(len(rows)), cuts):
            key = int(keys[part[0]])
            if s.key is not None and key != s.key:
                self._close_stream(s)
            if s.key is None:
                s.key = key
                s.origin = rows[part[0]][1]
                if s.paused is not None and s.paused[0] == key:
                    s.origin = s.paused[1]
                s.paused = None
            a = np.array([rows[i][1:] for i in part], dtype=float)
            self._log_samples(s, a)

    def _log_samples(self, s, a):
        stamp, log_time = a[:, 0], a[:, 1]
        col = {name: a[:, 2 + i] for i, name in enumerate(s.fields)}
        t = stamp - s.origin
        if s.source == 'twin':
            views.log_series(self.rec, 'twin', t, stamp, log_time, z_m=col['z'],
                             v_m_per_s=col['v'], f_n=col['f'],
                             power_w={'electrical': col['pe'], 'mechanical': col['pm']})
            rows = 5
            loop = {'f': col['f']}
        elif s.source == 'rig':
            views.log_series(self.rec, 'rig', t, stamp, log_time, z_m=col['z'], f_n=col['f'],
                             power_w={'load': col['u'] * col['i']})
            rows = 3
            loop = {'f': col['f']}
        else:  # the tracking twin's prediction; the measured samples come on rig/samples
            views.log_series(self.rec, 'tracking', t, stamp, log_time, f_n=col['ft'],
                             f_residual_n=col['res'],
                             power_w={'mechanical': col['pmt'], 'load': col['plt']})
            rows = 4
            loop = {'f': col['ft']}
        self.rows_logged += rows * len(t)
        periods = s.splitter.push({'t': t, 'z': col['z'], 'stamp': stamp, **loop})
        self._log_periods(s, periods)

    def _log_periods(self, s, periods):
        for p in periods:
            k = p['index']
            views.log_loop(self.rec, s.source, p['z'], p['f'], k, p['t'][-1], p['stamp'][-1],
                           time.time(), keep=self.keep)
            self.periods_logged[s.source] += 1
            self.rows_logged += 1

    def _close_stream(self, s, silent=False):
        """Close the stream's last period; ``silent``: it may resume under the same key."""
        self._log_periods(s, s.splitter.finish())
        s.paused = (s.key, s.origin) if silent else None
        s.key = None
        s.origin = None

    def _log_events(self, events):
        eff = events['efficiency']
        if eff:
            twin = self.streams['twin']
            origin = twin.origin if twin.origin is not None else _stamp_s(eff[0][1].header)
            for _, m in eff:
                if m.duty_cycle.frequency_hz > 0:
                    twin.splitter.period_hint_s = 1.0 / m.duty_cycle.frequency_hz
            stamps = np.array([_stamp_s(m.header) for _, m in eff])
            views.log_period_metrics(
                self.rec, 'twin', stamps - origin, [m.period_index for _, m in eff],
                eta=[m.evaluation.eta_r for _, m in eff],
                c_pk_ns_per_m=[m.evaluation.peak_damping_ns_per_m for _, m in eff],
                bound_ns_per_m=None if self._bound is None else [self._bound] * len(eff),
                stamp_s=stamps, log_time_s=[w for w, _ in eff])
            self.rows_logged += 3 * len(eff)
        tp = events['tracking_period']
        if tp:
            tr = self.streams['tracking']
            stamps = np.array([_stamp_s(m.header) for _, m in tp])
            origin = tr.origin if tr.origin is not None else stamps[0]
            idx = [m.period_index for _, m in tp]
            views.log_period_metrics(self.rec, 'rig', stamps - origin, idx,
                                     eta=[m.eta_measured for _, m in tp],
                                     c_pk_ns_per_m=[m.c_pk_measured_ns_per_m for _, m in tp],
                                     stamp_s=stamps)
            views.log_period_metrics(self.rec, 'tracking', stamps - origin, idx,
                                     eta=[m.eta_twin for _, m in tp],
                                     c_pk_ns_per_m=[m.c_pk_twin_ns_per_m for _, m in tp],
                                     stamp_s=stamps)
            self.rows_logged += 4 * len(tp)
        by_job = {}
        for wall, m in events['progress']:
            by_job.setdefault(m.job_id or m.job, []).append((wall, m))
        for job, items in by_job.items():
            views.log_best(self.rec, job, [m.evaluations for _, m in items],
                           [m.best_eta_r for _, m in items], [w for w, _ in items])
            self.rows_logged += len(items)

    # --- shutdown -------------------------------------------------------------------------
    def received(self):
        """How many messages the bridge has taken from the graph, on every topic."""
        return sum(self.messages.values())

    def publishers(self):
        """How many publishers DDS discovery has found on the bridge's topics (0: no graph)."""
        return sum(self.count_publishers(topic) for topic in self.messages)

    def stats(self):
        """Return the counters: messages in, rows logged, periods, CPU and wall time."""
        wall = time.monotonic() - self.start_wall
        return {'messages': dict(self.messages), 'rows_logged': self.rows_logged,
                'periods_logged': dict(self.periods_logged),
                'partial_periods': {k: s.splitter.partial for k, s in self.streams.items()},
                'wall_s': wall, 'cpu_s': time.process_time() - self.start_cpu}

    def destroy_node(self):
        """Log what is still buffered, close every stream's last period, finish the file."""
        try:
            self._flush()
            for s in self.streams.values():
                if s.key is not None:
                    self._close_stream(s)
            stats = self.stats()
            self.get_logger().info('viewer: %s' % json.dumps(stats))
            if self.stats_path:
                tmp = self.stats_path + '.part'
                with open(tmp, 'w') as f:
                    json.dump(stats, f)
                os.replace(tmp, self.stats_path)
        finally:
            self.recording.close()
        return super().destroy_node()


def main(args=None):
    """Entry point of ``viewer_node``."""
    return run_node(ViewerNode, args, num_threads=2)
