"""
Replay a rosbag2 bag into the graph, raw CDR, with its recorded timing and QoS, plus /clock.

As ``ros2 bag play --clock``: every topic is published with the QoS profile the bag recorded
as offered (so ``/hesa/rig/run`` is transient local again and a late subscriber still gets the
run description), the bytes are published undecoded, and ``/clock`` (rosgraph_msgs/Clock,
best effort) carries the bag time so nodes with ``use_sim_time`` run on the replay's clock.
The schedule is :mod:`core.replay_schedule`.
"""

from array import array
import importlib
import time

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from .core.bags import BagError, open_bag
from .core.replay_schedule import check_clock_hz, check_rate, check_wait, Schedule


def qos_from_bag(profiles, fallback):
    """Return the rclpy QoS of a bag topic's first offered profile (``fallback`` if none)."""
    if not profiles:
        return fallback
    p = profiles[0]
    keep_all = p.history.name == 'KEEP_ALL'
    return QoSProfile(
        history=HistoryPolicy.KEEP_ALL if keep_all else HistoryPolicy.KEEP_LAST,
        depth=max(1, int(p.depth or 1)),
        reliability=(ReliabilityPolicy.BEST_EFFORT if p.reliability.name == 'BEST_EFFORT'
                     else ReliabilityPolicy.RELIABLE),
        durability=(DurabilityPolicy.TRANSIENT_LOCAL if p.durability.name == 'TRANSIENT_LOCAL'
                    else DurabilityPolicy.VOLATILE))


def msg_class(type_name):
    """Import the message class of 'pkg/msg/Name'; BagError when it is not installed."""
    try:
        package, kind, name = type_name.split('/')
        return getattr(importlib.import_module('%s.%s' % (package, kind)), name)
    except (ValueError, ImportError, AttributeError) as err:
        raise BagError('message type %s is not installed here: %s' % (type_name, err)) from err


class Player:
    """Publish a bag on ``node``; :meth:`play` runs until the end (or ``stop()``)."""

    def __init__(self, node, path, rate=1.0, loop=False, topics=None, clock_hz=100.0):
        from hesa_twin_pkg.topics import CLOCK_QOS, SAMPLES_PUBLISHER_QOS, SAMPLES_QOS, TOPICS
        from rosgraph_msgs.msg import Clock
        self.node = node
        self.path = path
        self.rate = check_rate(rate)     # before the bag is opened or anything is printed
        self.loop = bool(loop)
        clock_hz = check_clock_hz(clock_hz)
        self.clock_period_s = 1.0 / clock_hz if clock_hz > 0 else 0.0
        with open_bag(path) as bag:
            info = bag.topics
            self.bag_start_ns, self.bag_end_ns = bag.start_ns, bag.end_ns
        if topics:
            missing = [t for t in topics if t not in info]
            if missing:
                raise BagError('%s has no topic %s (it has: %s)' % (
                    path, ', '.join(missing), ', '.join(sorted(info))))
        self.topics = [t for t in info if not topics or t in topics]
        if not self.topics:
            raise BagError('%s has no messages to replay' % path)
        self.publishers = {}
        for name in self.topics:
            known = TOPICS.get(name)
            qos = qos_from_bag(info[name].offered_qos_profiles,
                               known.qos if known else SAMPLES_QOS)
            deep = SAMPLES_PUBLISHER_QOS.depth
            if qos.durability == DurabilityPolicy.VOLATILE and \
                    qos.history == HistoryPolicy.KEEP_LAST and qos.depth < deep:
                # a deeper history than recorded: fast replays into starved reliable readers
                # lose nothing (depth does not enter QoS matching)
                qos = QoSProfile(history=qos.history, depth=deep,
                                 reliability=qos.reliability, durability=qos.durability)
            self.publishers[name] = node.create_publisher(msg_class(info[name].type_name), name,
                                                          qos)
        self._clock = node.create_publisher(Clock, '/clock', CLOCK_QOS)
        self._clock_msg = Clock
        self._stopped = False
        self.counts = dict.fromkeys(self.topics, 0)
        self.lateness_s = array('d')  # publish time minus due time of every message [s]
        self.wall_s = 0.0

    def stop(self):
        self._stopped = True

    def _publish_clock(self, ns):
        msg = self._clock_msg()
        msg.clock.sec, msg.clock.nanosec = ns // 1_000_000_000, ns % 1_000_000_000
        self._clock.publish(msg)

    def _wait_until(self, schedule, due, next_clock):
        """Sleep until ``due`` (wall), publishing /clock ticks on the way; return next tick."""
        while True:
            now = time.monotonic()
            if self.clock_period_s and next_clock <= min(now, due):
                self._publish_clock(schedule.clock_ns(next_clock))
                next_clock += self.clock_period_s
                continue
            if now >= due or self._stopped:
                return next_clock
            wake = min(due, next_clock) if self.clock_period_s else due
            time.sleep(max(0.0, min(wake - now, 0.05)))

    def wait_for_subscribers(self, timeout_s):
        """
        Wait until every volatile topic has a subscriber (latched ones serve late joiners).

        Return True when they have, False after ``timeout_s`` (in [0, MAX_WAIT_S]).
        """
        deadline = time.monotonic() + check_wait(timeout_s, 'the wait for subscribers')
        volatile = [pub for pub in self.publishers.values()
                    if pub.qos_profile.durability != DurabilityPolicy.TRANSIENT_LOCAL]
        while any(pub.get_subscription_count() == 0 for pub in volatile):
            if time.monotonic() > deadline or self._stopped:
                return False
            time.sleep(0.05)
        return True

    def play(self, start_delay_s=0.0):
        """Publish the bag (every pass when looping); return the per-topic counts.

        ``start_delay_s`` (in [0, MAX_WAIT_S]) is waited first: NaN had scheduled every
        message at NaN, so nothing was published and the replay spun until stopped.
        """
        start = time.monotonic() + check_wait(start_delay_s, 'the start delay')
        schedule = Schedule(self.bag_start_ns, self.bag_end_ns, self.rate, start)
        next_clock = start
        if self.clock_period_s:
            self._publish_clock(schedule.clock_ns(start))
        passes = 0
        lateness = self.lateness_s
        while not self._stopped:
            with open_bag(self.path) as bag:
                for msg in bag.messages(self.topics):
                    due = schedule.wall_time(msg.timestamp_ns, passes)
                    next_clock = self._wait_until(schedule, due, next_clock)
                    if self._stopped:
                        break
                    self.publishers[msg.topic].publish(msg.cdr)
                    lateness.append(time.monotonic() - due)
                    self.counts[msg.topic] += 1
            passes += 1
            if not self.loop:
                break
        if self.clock_period_s and not self._stopped:
            self._publish_clock(schedule.clock_ns(time.monotonic()))
        self.wall_s = time.monotonic() - start
        return self.counts
