"""
When a replay publishes each message: bag time -> wall time at a rate, loops, /clock (ROS-free).

Playback maps bag time ``b`` (the bag's log time) to wall time ``w0 + (b - b0 + offset) / rate``
where ``offset`` grows by the bag's length (plus one message gap) at every loop, so a looped
replay's clock keeps increasing, as ``ros2 bag play --loop`` restarts it; here it never jumps
back, so nodes on ``use_sim_time`` see one continuous clock.
"""

from dataclasses import dataclass
import math


class ScheduleError(ValueError):
    """A replay cannot be scheduled as asked (rate, empty bag)."""


#: Fastest replay rate (bag seconds per wall second).
MAX_RATE = 1000.0
#: Fastest /clock publishing rate [Hz of wall time]: at 1e9 Hz the ticks starved the
#: messages (2 of a bag's 28,001 samples went out in 18.8 s).
MAX_CLOCK_HZ = 1000.0
#: Longest wait [s] before a replay starts or for its subscribers.
MAX_WAIT_S = 3600.0


def check_rate(rate):
    """Return ``rate`` as a float, or raise ScheduleError: a replay rate is in (0, MAX_RATE]."""
    rate = float(rate)
    if not (math.isfinite(rate) and 0.0 < rate <= MAX_RATE):
        raise ScheduleError('rate %r must be in (0, %g]' % (rate, MAX_RATE))
    return rate


def check_clock_hz(clock_hz):
    """Return ``clock_hz`` as a float, else raise ScheduleError: 0 (no /clock) to MAX_CLOCK_HZ."""
    clock_hz = float(clock_hz)
    if not (math.isfinite(clock_hz) and 0.0 <= clock_hz <= MAX_CLOCK_HZ):
        raise ScheduleError('/clock rate %r Hz must be 0 (no /clock) or in (0, %g]' % (
            clock_hz, MAX_CLOCK_HZ))
    return clock_hz


def check_wait(seconds, what):
    """Return ``seconds`` as a float, else raise ScheduleError naming ``what``: 0 to MAX_WAIT_S."""
    seconds = float(seconds)
    if not (math.isfinite(seconds) and 0.0 <= seconds <= MAX_WAIT_S):
        raise ScheduleError('%s %r s must be in [0, %g]' % (what, seconds, MAX_WAIT_S))
    return seconds


@dataclass
class Schedule:
    """Bag time [ns] <-> wall time [s] of a replay at ``rate`` started at ``wall_start_s``."""

    bag_start_ns: int
    bag_end_ns: int
    rate: float
    wall_start_s: float
    loop_gap_ns: int = 1_000_000

    def __post_init__(self):
        self.rate = check_rate(self.rate)
        if self.bag_end_ns < self.bag_start_ns:
            raise ScheduleError('the bag ends before it starts')

    @property
    def loop_length_ns(self):
        """Bag time one pass takes, the gap before the next loop included."""
        return self.bag_end_ns - self.bag_start_ns + self.loop_gap_ns

    def wall_time(self, bag_ns, loop=0):
        """Wall time [s] at which the message of bag time ``bag_ns`` (pass ``loop``) is due."""
        return self.wall_start_s + (bag_ns - self.bag_start_ns + loop * self.loop_length_ns) \
            * 1e-9 / self.rate

    def clock_ns(self, wall_s):
        """Replayed clock [ns] at wall time ``wall_s`` (bag time, continuous over loops)."""
        return self.bag_start_ns + int(round(max(0.0, wall_s - self.wall_start_s)
                                             * self.rate * 1e9))

    def duration_s(self, loops=1):
        """Wall time ``loops`` passes take [s]."""
        return ((self.bag_end_ns - self.bag_start_ns) + (loops - 1) * self.loop_length_ns) \
            * 1e-9 / self.rate
