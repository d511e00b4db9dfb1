"""
Rig runs in memory and in bags: load each RigRun of a bag with the arrays of its samples.

A rig test is published as one ``hesa_msgs/RigRun`` on ``/hesa/rig/run`` (transient local)
and its ``hesa_msgs/RigSample`` stream on ``/hesa/rig/samples``, every sample carrying the
run's ``run_id``. In memory a test is a :class:`RigRecord`: its :class:`RunInfo` (the run
description, SI) and numpy arrays of the samples (``t_s`` from the header stamps, relative to
the first sample; ``start_ns`` keeps the absolute stamp).

* :func:`load_runs` (``path``) -> list of RigRecord, one per run_id that has samples, in
  run_id order; :class:`~hesa_rig_pkg.core.bags.BagError` for a bag that is missing, damaged
  or has no rig topics, :class:`~hesa_rig_pkg.core.signals.SignalError` for a run without
  samples or with non-increasing stamps.
* :func:`write_runs` (``path``, records) writes records as a live recording would have them
  (QoS from the graph's topic table), built at a temporary path and renamed when complete,
  so a failure never leaves a partial bag at ``path``.
* :func:`run_message`, :func:`sample_messages`: typestore messages for a bag writer or a node.
* :func:`load_twin_excitations` (``path``): a bag of the twin's own samples (``hesa record
  --topics /hesa/twin/samples /hesa/twin/efficiency`` of an excitation), no rig test, as a
  list of :class:`TwinExcitation`, for ``hesa view BAG``.
"""

from dataclasses import dataclass, field, replace
import os
from pathlib import Path
import shutil

import numpy as np

from .bags import BagError, BagWriter, move_bag, open_bag, qos_profile, typestore
from .signals import SignalError

RUN_TOPIC = '/hesa/rig/run'
SAMPLES_TOPIC = '/hesa/rig/samples'
#: the twin's excitation samples and per-period figures: a bag of them is no rig test, but
#: ``hesa view`` draws it (:func:`load_twin_excitations`) and it replays into a live view
TWIN_SAMPLES_TOPIC = '/hesa/twin/samples'
TWIN_EFFICIENCY_TOPIC = '/hesa/twin/efficiency'
TWIN_SAMPLE_TYPE = 'hesa_msgs/msg/TwinSample'
TWIN_EFFICIENCY_TYPE = 'hesa_msgs/msg/TwinEfficiency'
RUN_TYPE = 'hesa_msgs/msg/RigRun'
SAMPLE_TYPE = 'hesa_msgs/msg/RigSample'
#: Offered QoS as in hesa_twin_pkg/topics.py (LATCHED_QOS for the run, SAMPLES_QOS for samples);
#: written here without importing rclpy.
RUN_QOS = qos_profile('reliable', 'transient_local', 1)
SAMPLES_QOS = qos_profile('reliable', 'volatile', 1000)

DESIGN_FIELDS = ('bore_m', 'motor_displacement_m3', 'gear_ratio', 'torque_constant_nm_per_a',
                 'internal_resistance_ohm', 'external_resistance_ohm',
                 'hpa_precharge_pressure_pa', 'hpa_volume_m3')
#: RigSample pressure bits and the RigRecord.pressures key of each.
PRESSURE_BITS = {'hpa': 1, 'lpa': 2, 'cap': 4, 'rod': 8}
SINE, WAVEFORM = 0, 1


@dataclass(frozen=True)
class Command:
    """A displacement command (RigCommand, SI): a sine or a sampled waveform."""

    kind: int = SINE
    amplitude_m: float = 0.0
    frequency_hz: float = 0.0
    periods: int = 0
    waveform_time_s: tuple = ()
    waveform_displacement_m: tuple = ()

    @classmethod
    def sine(cls, amplitude_m, frequency_hz, periods):
        """Return a sine command z = A sin(2 pi f t) for ``periods`` periods."""
        return cls(SINE, float(amplitude_m), float(frequency_hz), int(periods))

    @classmethod
    def waveform(cls, t, z):
        """Return a waveform command (linear interpolation of (t, z), time from 0)."""
        return cls(WAVEFORM, waveform_time_s=tuple(float(x) for x in t),
                   waveform_displacement_m=tuple(float(x) for x in z))

    @classmethod
    def from_msg(cls, msg):
        """Return the Command of a RigCommand (typestore or rclpy object, any with its fields)."""
        return cls(int(msg.kind), float(msg.amplitude_m), float(msg.frequency_hz),
                   int(msg.periods), tuple(float(x) for x in msg.waveform_time_s),
                   tuple(float(x) for x in msg.waveform_displacement_m))

    @property
    def is_sine(self):
        return self.kind == SINE and self.frequency_hz > 0 and self.amplitude_m != 0


@dataclass(frozen=True)
class RunInfo:
    """The description of one rig test (RigRun, SI). Design fields at 0 = the twin's default."""

    run_id: int = 1
    rig_id: str = ''
    test_name: str = ''
    design: dict = field(default_factory=lambda: dict.fromkeys(DESIGN_FIELDS, 0.0))
    external_resistance_ohm: float = 0.0
    command: Command = field(default_factory=Command)
    sample_rate_hz: float = 0.0
    displacement_range_m: float = 0.0
    force_range_n: float = 0.0
    voltage_range_v: float = 0.0
    current_range_a: float = 0.0
    source: str = ''
    start_ns: int = 0


@dataclass
class RigRecord:
    """
    The samples of one rig test as arrays (SI, the RigSample sign conventions).

    ``t_s`` relative to the first sample (its absolute stamp is ``start_ns``);
    ``pressures`` maps 'hpa', 'lpa', 'cap', 'rod' to arrays for the channels present.
    """

    info: RunInfo
    t_s: np.ndarray
    displacement_m: np.ndarray
    force_n: np.ndarray
    load_voltage_v: np.ndarray
    load_current_a: np.ndarray
    pressures: dict = field(default_factory=dict)
    start_ns: int = 0

    def __len__(self):
        return int(self.t_s.size)

    @property
    def duration_s(self):
        return float(self.t_s[-1] - self.t_s[0]) if self.t_s.size else 0.0

    @property
    def load_power_w(self):
        return self.load_voltage_v * self.load_current_a

    def segment(self, start, stop):
        """Return the samples [start:stop] as a new record (same info, start_ns moved)."""
        t0 = self.t_s[start] if self.t_s.size else 0.0
        return RigRecord(self.info, self.t_s[start:stop] - t0,
                         self.displacement_m[start:stop], self.force_n[start:stop],
                         self.load_voltage_v[start:stop], self.load_current_a[start:stop],
                         {k: v[start:stop] for k, v in self.pressures.items()},
                         self.start_ns + int(round(t0 * 1e9)))


# -- messages ---------------------------------------------------------------------------------

def _stamp(t_ns):
    store = typestore()
    t_ns = int(t_ns)
    return store.types['builtin_interfaces/msg/Time'](sec=t_ns // 10**9, nanosec=t_ns % 10**9)


def run_message(info):
    """Return the typestore RigRun message of a RunInfo (header stamp = ``info.start_ns``)."""
    store = typestore()
    types = store.types
    c = info.command
    command = types['hesa_msgs/msg/RigCommand'](
        kind=int(c.kind), amplitude_m=float(c.amplitude_m), frequency_hz=float(c.frequency_hz),
        periods=int(c.periods),
        waveform_time_s=np.asarray(c.waveform_time_s, dtype=np.float64),
        waveform_displacement_m=np.asarray(c.waveform_displacement_m, dtype=np.float64))
    design = types['hesa_msgs/msg/Design'](**{name: float(info.design.get(name, 0.0))
                                              for name in DESIGN_FIELDS})
    header = types['std_msgs/msg/Header'](stamp=_stamp(info.start_ns), frame_id=info.rig_id)
    return types[RUN_TYPE](
        header=header, run_id=int(info.run_id), rig_id=info.rig_id, test_name=info.test_name,
        design=design, external_resistance_ohm=float(info.external_resistance_ohm),
        command=command, sample_rate_hz=float(info.sample_rate_hz),
        displacement_range_m=float(info.displacement_range_m),
        force_range_n=float(info.force_range_n), voltage_range_v=float(info.voltage_range_v),
        current_range_a=float(info.current_range_a), source=info.source)


def info_from_message(msg):
    """Return the RunInfo of a (typestore) RigRun message."""
    stamp = msg.header.stamp
    return RunInfo(run_id=int(msg.run_id), rig_id=str(msg.rig_id),
                   test_name=str(msg.test_name),
                   design={name: float(getattr(msg.design, name)) for name in DESIGN_FIELDS},
                   external_resistance_ohm=float(msg.external_resistance_ohm),
                   command=Command.from_msg(msg.command),
                   sample_rate_hz=float(msg.sample_rate_hz),
                   displacement_range_m=float(msg.displacement_range_m),
                   force_range_n=float(msg.force_range_n),
                   voltage_range_v=float(msg.voltage_range_v),
                   current_range_a=float(msg.current_range_a), source=str(msg.source),
                   start_ns=int(stamp.sec) * 10**9 + int(stamp.nanosec))


def sample_messages(record, start=0, stop=None):
    """Yield ``(stamp_ns, RigSample)`` typestore messages of ``record[start:stop]``."""
    store = typestore()
    types = store.types
    Header, Sample = types['std_msgs/msg/Header'], types[SAMPLE_TYPE]
    mask = 0
    for name in record.pressures:
        mask |= PRESSURE_BITS[name]
    zero = np.zeros(len(record))
    p = {name: record.pressures.get(name, zero) for name in PRESSURE_BITS}
    stop = len(record) if stop is None else stop
    stamps = record.start_ns + np.round(record.t_s * 1e9).astype(np.int64)
    rig = record.info.rig_id
    for k in range(start, stop):
        t_ns = int(stamps[k])
        yield t_ns, Sample(
            header=Header(stamp=_stamp(t_ns), frame_id=rig), run_id=int(record.info.run_id),
            displacement_m=float(record.displacement_m[k]), force_n=float(record.force_n[k]),
            load_voltage_v=float(record.load_voltage_v[k]),
            load_current_a=float(record.load_current_a[k]), pressures_present=mask,
            pressure_hpa_pa=float(p['hpa'][k]), pressure_lpa_pa=float(p['lpa'][k]),
            pressure_cap_pa=float(p['cap'][k]), pressure_rod_pa=float(p['rod'][k]))


def write_runs(path, records):
    """
    Write rig records to a new bag at ``path`` (topics /hesa/rig/run and /hesa/rig/samples).

    The RigRun is stamped at its run's start (``info.start_ns``, default the first sample),
    samples at their measurement time. Built at ``<path>.partial`` and renamed when complete;
    ``path`` must not exist. Returns the Path.
    """
    path = Path(path)
    if path.exists():
        raise BagError('%s exists already: a bag is never overwritten' % path)
    tmp = path.with_name('.%s.partial-%d' % (path.name, os.getpid()))
    if tmp.exists():
        shutil.rmtree(tmp)
    store = typestore()
    try:
        with BagWriter(tmp, flush_interval_s=1e9) as bag:
            bag.add_topic(RUN_TOPIC, RUN_TYPE, [RUN_QOS])
            bag.add_topic(SAMPLES_TOPIC, SAMPLE_TYPE, [SAMPLES_QOS])
            for record in records:
                info = record.info
                if not info.start_ns:
                    info = replace(info, start_ns=record.start_ns)
                bag.write(RUN_TOPIC, info.start_ns,
                          store.serialize_cdr(run_message(info), RUN_TYPE))
                for t_ns, msg in sample_messages(record):
                    bag.write(SAMPLES_TOPIC, t_ns, store.serialize_cdr(msg, SAMPLE_TYPE))
        move_bag(tmp, path)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return path


# -- reading ----------------------------------------------------------------------------------

def load_runs(path):
    """
    Load every rig run of a bag: a list of RigRecord in run_id order.

    Samples whose run_id has no RigRun get a RunInfo with only the run_id and rig id (a
    recording that started after the run message was lost). Raises BagError for a bag without
    rig topics and SignalError for a run without samples or with non-increasing stamps.
    """
    runs, columns = {}, {}
    with open_bag(path) as bag:
        topics = bag.topics
        if SAMPLES_TOPIC not in topics:
            hint = ('; it is a recording of the twin, not of a rig: to see its loops, '
                    'hesa view %s --save F.rrd' % path
                    if TWIN_SAMPLES_TOPIC in topics else '')
            raise BagError('%s has no %s topic (rig samples); its topics: %s%s'
                           % (path, SAMPLES_TOPIC, ', '.join(sorted(topics)) or 'none', hint))
        if topics[SAMPLES_TOPIC].type_name != SAMPLE_TYPE:
            raise BagError('%s: %s has type %s, expected %s' % (
                path, SAMPLES_TOPIC, topics[SAMPLES_TOPIC].type_name, SAMPLE_TYPE))
        wanted = [SAMPLES_TOPIC] + ([RUN_TOPIC] if RUN_TOPIC in topics else [])
        for message in bag.messages(wanted):
            msg = bag.decode(message)
            if message.topic == RUN_TOPIC:
                runs[int(msg.run_id)] = info_from_message(msg)
                continue
            stamp = msg.header.stamp
            col = columns.setdefault(int(msg.run_id), {'rig': msg.header.frame_id, 'rows': []})
            col['rows'].append((int(stamp.sec) * 10**9 + int(stamp.nanosec), msg.displacement_m,
                                msg.force_n, msg.load_voltage_v, msg.load_current_a,
                                msg.pressures_present, msg.pressure_hpa_pa,
                                msg.pressure_lpa_pa, msg.pressure_cap_pa, msg.pressure_rod_pa))
    for run_id in runs:
        if run_id not in columns:
            raise SignalError('%s: run %d (%r) has no samples on %s'
                              % (path, run_id, runs[run_id].test_name, SAMPLES_TOPIC))
    if not columns:
        raise SignalError('%s: no samples on %s' % (path, SAMPLES_TOPIC))
    out = []
    for run_id in sorted(columns):
        rows = columns[run_id]['rows']
        stamps = np.array([r[0] for r in rows], dtype=np.int64)
        data = np.array([r[1:] for r in rows], dtype=float)
        steps = np.diff(stamps)
        if np.any(steps <= 0):
            k = int(np.argmax(steps <= 0)) + 1
            raise SignalError('%s: run %d: sample %d does not come after the one before it '
                              '(stamp %d ns)' % (path, run_id, k, stamps[k]))
        info = runs.get(run_id) or RunInfo(run_id=run_id, rig_id=columns[run_id]['rig'])
        mask = int(np.bitwise_or.reduce(data[:, 4].astype(np.int64)))
        pressures = {name: data[:, 5 + i] for i, name in enumerate(PRESSURE_BITS)
                     if mask & PRESSURE_BITS[name]}
        out.append(RigRecord(info, (stamps - stamps[0]) * 1e-9, data[:, 0], data[:, 1],
                             data[:, 2], data[:, 3], pressures, int(stamps[0])))
    return out


# -- the twin's own samples -------------------------------------------------------------------

@dataclass
class TwinExcitation:
    """
    One excitation of the twin as a bag holds it (SI), samples in stamp order.

    ``stamp_ns``: the samples' header stamps (the twin's simulated time); ``periods``: the
    excitation's ``TwinEfficiency`` figures, one dict per period (``stamp_ns``,
    ``period_index``, ``eta_r``, ``c_pk_ns_per_m``), empty when the bag has none;
    ``frequency_hz``: the duty cycle's, from them (None without them).
    """

    excitation_id: int
    source: str
    stamp_ns: np.ndarray
    displacement_m: np.ndarray
    velocity_m_per_s: np.ndarray
    force_n: np.ndarray
    electrical_power_w: np.ndarray
    mechanical_power_w: np.ndarray
    periods: list = field(default_factory=list)
    frequency_hz: float = None


def is_twin_bag(path):
    """Whether the bag at ``path`` holds the twin's samples and no rig samples."""
    with open_bag(path) as bag:
        topics = bag.topics
    return TWIN_SAMPLES_TOPIC in topics and SAMPLES_TOPIC not in topics


def load_twin_excitations(path):
    """
    Load every excitation of a bag of the twin's samples: a list in order of first stamp.

    Raises BagError for a bag without the twin's samples or with a topic of another type,
    SignalError for a bag whose sample topic holds no message.
    """
    rows, periods, source = {}, {}, {}
    with open_bag(path) as bag:
        topics = bag.topics
        if TWIN_SAMPLES_TOPIC not in topics:
            raise BagError("%s has no %s topic (the twin's samples); its topics: %s"
                           % (path, TWIN_SAMPLES_TOPIC, ', '.join(sorted(topics)) or 'none'))
        wanted = [TWIN_SAMPLES_TOPIC]
        for topic, type_name in ((TWIN_SAMPLES_TOPIC, TWIN_SAMPLE_TYPE),
                                 (TWIN_EFFICIENCY_TOPIC, TWIN_EFFICIENCY_TYPE)):
            if topic in topics and topics[topic].type_name != type_name:
                raise BagError('%s: %s has type %s, expected %s'
                               % (path, topic, topics[topic].type_name, type_name))
        if TWIN_EFFICIENCY_TOPIC in topics:
            wanted.append(TWIN_EFFICIENCY_TOPIC)
        for message in bag.messages(wanted):
            msg = bag.decode(message)
            key = int(msg.excitation_id)
            stamp = int(msg.header.stamp.sec) * 10**9 + int(msg.header.stamp.nanosec)
            if message.topic == TWIN_EFFICIENCY_TOPIC:
                periods.setdefault(key, []).append({
                    'stamp_ns': stamp, 'period_index': int(msg.period_index),
                    'eta_r': float(msg.evaluation.eta_r),
                    'c_pk_ns_per_m': float(msg.evaluation.peak_damping_ns_per_m),
                    'frequency_hz': float(msg.duty_cycle.frequency_hz)})
                continue
            source.setdefault(key, msg.header.frame_id)
            rows.setdefault(key, []).append((
                stamp, msg.displacement_m, msg.velocity_m_per_s, msg.force_n,
                msg.electrical_power_w, msg.mechanical_power_w))
    if not rows:
        raise SignalError('%s: no samples on %s' % (path, TWIN_SAMPLES_TOPIC))
    out = []
    for key, samples in rows.items():
        samples.sort(key=lambda row: row[0])     # by stamp (ns, exact as int)
        z, v, f, p_ele, p_mech = np.array([row[1:] for row in samples], dtype=float).T
        figures = sorted(periods.get(key, []), key=lambda p: p['period_index'])
        hz = [p['frequency_hz'] for p in figures if p['frequency_hz'] > 0]
        out.append(TwinExcitation(
            excitation_id=key, source=source[key],
            stamp_ns=np.array([row[0] for row in samples], dtype=np.int64),
            displacement_m=z, velocity_m_per_s=v, force_n=f, electrical_power_w=p_ele,
            mechanical_power_w=p_mech,
            periods=[{k: v for k, v in p.items() if k != 'frequency_hz'} for p in figures],
            frequency_hz=hz[0] if hz else None))
    out.sort(key=lambda ex: int(ex.stamp_ns[0]))
    return out
