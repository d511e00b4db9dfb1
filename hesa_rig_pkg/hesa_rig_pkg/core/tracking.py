"""
The tracking twin: the twin stepped chunk by chunk beside a rig, live or replayed (ROS-free).

Rig samples (time, measured displacement, force, load voltage and current) are pushed as they
arrive; :meth:`TrackingTwin.step` drives the twin (:func:`hesa_twin_pkg.core.model.simulate`)
with the measured displacement and its filtered velocity (:func:`..signals.velocity`, the
Savitzky-Golay derivative used offline too) and returns the prediction beside the measurement
for every sample it could process, plus one comparison per completed period.

* Velocity needs half a filter window of look-ahead, so sample k is processed once sample
  k + h has arrived (h = window // 2: 25 samples, 25 ms at 1 kHz by default). That, plus the
  time a chunk waits to be stepped, is the tracking lag. Inside the record the velocity is the
  exact same Savitzky-Golay value an offline analysis of the whole record gets; the first half
  window uses the one-sided fit (as offline).
* Consistent start: ``start='rest'`` starts the twin installed and at rest, (V_h, Q_m) =
  (0, 0), at the first sample (a test recorded from its start, as the rig starts it);
  ``start='preroll'`` (a recording or a subscription that begins mid-test) waits for the first
  detected period and simulates it repeatedly until the state at its end repeats the state at
  its start, then tracks from that period on. A from-rest transient is never compared with a
  steady measurement.
* Each completed period is compared by :func:`..validation.period_metrics`, the function
  ``hesa validate`` uses (:data:`PERIOD_FIELDS` maps it onto TrackingPeriod).
* Periods are detected in the measured displacement (rising crossings of its centre with
  hysteresis), not assumed from a command.
"""

from dataclasses import dataclass
import math

import numpy as np

from .signals import velocity, VELOCITY_POLYORDER, VELOCITY_WINDOW_S, window_samples
from .validation import period_metrics

#: Output channels of :meth:`TrackingTwin.step`, one array each.
CHANNELS = ('index', 't_s', 'z_m', 'v_m_per_s', 'force_measured_n', 'force_twin_n',
            'mechanical_power_measured_w', 'mechanical_power_twin_w', 'load_power_measured_w',
            'load_power_twin_w')


#: hesa_msgs/TrackingPeriod field <- :func:`..validation.period_metrics` key.
PERIOD_FIELDS = {'force_nrmse': 'force_nrmse', 'peak_force_error': 'peak_force_error',
                 'energy_measured_j': 'e_cycle_measured_j', 'energy_twin_j': 'e_cycle_twin_j',
                 'c_pk_measured_ns_per_m': 'c_pk_measured', 'c_pk_twin_ns_per_m': 'c_pk_twin',
                 'eta_measured': 'eta_measured', 'eta_twin': 'eta_twin'}


class TrackingError(ValueError):
    """The pushed samples cannot be tracked (not increasing in time, wrong shapes)."""


@dataclass(frozen=True)
class PeriodComparison:
    """
    Rig vs twin over one detected period.

    ``metrics`` is :func:`..validation.period_metrics` of the period's samples (both ends
    included, as ``hesa validate`` compares a period): the same definitions and code for the
    tracking twin's TrackingPeriod and the offline validation.
    """

    period_index: int
    t_start_s: float
    t_end_s: float
    metrics: dict

    @property
    def period_s(self):
        return self.t_end_s - self.t_start_s


class PeriodDetector:
    """Rising crossings of the displacement's centre (0 = mid stroke) with hysteresis."""

    def __init__(self, level_m=0.0, hysteresis=0.05, min_band_m=1e-5):
        self.level = float(level_m)
        self.hysteresis = float(hysteresis)
        self.min_band = float(min_band_m)
        self._peak = 0.0
        self._armed = False

    def feed(self, start_index, z):
        """Return the (fractional) sample indices of rising crossings in ``z``."""
        out = []
        for j, value in enumerate(z):
            self._peak = max(self._peak, abs(value - self.level))
            band = max(self.min_band, self.hysteresis * self._peak)
            if value < self.level - band:
                self._armed = True
            elif self._armed and value >= self.level and j + start_index > 0:
                prev = z[j - 1] if j > 0 else self._prev
                frac = (self.level - prev) / (value - prev) if value != prev else 1.0
                out.append(start_index + j - 1 + min(max(frac, 0.0), 1.0))
                self._armed = False
            self._prev = value
        if len(z):
            self._prev = z[-1]
        return out


class TrackingTwin:
    """
    The twin following a rig: ``push`` samples, ``step`` returns what could be processed.

    ``params``: twin parameters (TwinParameters); ``design_row``: the (8,) design under test;
    ``sample_rate_hz``: the rig's rate; ``start``: 'rest' or 'preroll' (module docstring).
    """

    def __init__(self, params, design_row, sample_rate_hz, start='rest',
                 window_s=VELOCITY_WINDOW_S, polyorder=VELOCITY_POLYORDER,
                 max_preroll_periods=60, preroll_tolerance=1e-6):
        if start not in ('rest', 'preroll'):
            raise TrackingError("start must be 'rest' or 'preroll', not %r" % start)
        if not (math.isfinite(sample_rate_hz) and sample_rate_hz > 0):
            raise TrackingError('sample rate %r Hz must be positive' % sample_rate_hz)
        self.params = params
        self.design_row = np.asarray(design_row, dtype=float)
        self.rate = float(sample_rate_hz)
        self.window_s = float(window_s)
        self.polyorder = int(polyorder)
        self.window = window_samples(self.rate, self.window_s, self.polyorder)
        self.half = self.window // 2
        #: Look-ahead the velocity filter needs [s]: the least lag of any prediction.
        self.lookahead_s = self.half / self.rate
        self.start = start
        self.max_preroll_periods = int(max_preroll_periods)
        self.preroll_tolerance = float(preroll_tolerance)
        self.preroll_iterations = 0
        self._cols = {name: np.empty(0) for name in ('t', 'z', 'f', 'u', 'i', 'v', 'ft', 'pt')}
        self._base = 0          # global index of the first buffered sample
        self._received = 0      # samples pushed so far
        self._next = 0          # next sample to output
        self._state = (0.0, 0.0) if start == 'rest' else None  # (V_h, Q_m) at sample _next - 1
        self._detector = PeriodDetector()
        self._crossings = []    # fractional indices of detected rising crossings
        self._period_index = 0
        self._ready_from = 0 if start == 'rest' else None  # first sample that is tracked

    # -- input ------------------------------------------------------------------------------
    def push(self, t, z, f, u, i):
        """Append measured samples: time [s], displacement [m], force [N], load U [V], I [A]."""
        arrays = [np.asarray(a, dtype=float).ravel() for a in (t, z, f, u, i)]
        n = arrays[0].size
        if any(a.size != n for a in arrays):
            raise TrackingError('t, z, f, u and i must have the same length')
        if n == 0:
            return
        t = arrays[0]
        for name, a in zip(('time', 'displacement', 'force', 'voltage', 'current'), arrays):
            # a DAQ dropout sent as NaN: refused here, naming it, as the offline validation
            # does (it had reached the twin's integrator as "t and z must be finite")
            if not np.all(np.isfinite(a)):
                k = int(np.argmax(~np.isfinite(a)))
                raise TrackingError('the %s of the sample at t = %r s is %r: not a measurement'
                                    % (name, float(t[k]), float(a[k])))
        last = self._cols['t'][-1] if self._cols['t'].size else -math.inf
        if t[0] <= last or np.any(np.diff(t) <= 0):
            raise TrackingError('sample times must increase (got %r after %r)' % (t[0], last))
        for name, a in zip('tzfui', arrays):
            self._cols[name] = np.concatenate([self._cols[name], a])
        for name in ('v', 'ft', 'pt'):
            self._cols[name] = np.concatenate([self._cols[name], np.full(n, np.nan)])
        self._crossings += self._detector.feed(self._received, arrays[1])
        self._received += n

    @property
    def received(self):
        return self._received

    @property
    def processed(self):
        """Samples whose prediction has been returned (or skipped before a pre-roll)."""
        return self._next

    # -- stepping ---------------------------------------------------------------------------
    def _local(self, k):
        return k - self._base

    def _velocity(self, a, b):
        """Return the filtered velocity of global samples a..b (needs b + half received)."""
        s0 = max(self._base, a - self.half)
        s1 = b + self.half + 1
        lo, hi = self._local(s0), self._local(s1)
        v = velocity(self._cols['t'][lo:hi], self._cols['z'][lo:hi], self.window_s,
                     self.polyorder)
        return v[a - s0:b - s0 + 1]

    def _simulate(self, k0, k1, state):
        """Drive the twin over global samples k0..k1 (state at k0); return the series."""
        from hesa_twin_pkg.core.model import simulate
        lo, hi = self._local(k0), self._local(k1) + 1
        t = self._cols['t'][lo:hi]
        if k1 == k0:  # one sample: the state is the series
            t = np.array([t[0], t[0] + 1e-9])
            z = np.repeat(self._cols['z'][lo], 2)
            v = np.repeat(self._cols['v'][lo], 2)
            series = simulate(self.params, self.design_row, t, z, v, initial_state=state)
            return series, 1
        series = simulate(self.params, self.design_row, t, self._cols['z'][lo:hi],
                          self._cols['v'][lo:hi], initial_state=state)
        return series, hi - lo

    def _preroll(self):
        """Find the periodic state of the first complete period; True when tracking can start."""
        whole = [c for c in self._crossings if c >= self.half + 1]
        if len(whole) < 2:
            return False
        a, b = int(math.ceil(whole[0])), int(math.ceil(whole[1]))
        if b + self.half >= self._received:
            return False
        lo = self._local(a)
        self._cols['v'][lo:self._local(b) + 1] = self._velocity(a, b)
        state = (0.0, 0.0)
        for it in range(self.max_preroll_periods):
            series, _ = self._simulate(a, b, state)
            end = series.metrics['final_state']
            self.preroll_iterations = it + 1
            scale = max(abs(end[0]), 1e-12)
            if abs(end[0] - state[0]) <= self.preroll_tolerance * scale and it > 0:
                state = end
                break
            state = end
        # The periodic state holds at the start of the period: track from sample a.
        self._state = state
        self._ready_from = a
        self._next = a
        self._crossings = [c for c in self._crossings if c >= whole[0]]
        return True

    def step(self, max_samples=None):
        """
        Process every sample whose look-ahead has arrived; return (outputs, periods).

        ``outputs`` is a dict of CHANNELS arrays (empty arrays when nothing was ready);
        ``periods`` a list of :class:`PeriodComparison` completed by this step.
        """
        if self._ready_from is None and not self._preroll():
            self._trim()
            return _empty(), []
        last_ready = self._received - 1 - self.half
        if self._next == 0 and self._received < self.window:
            last_ready = -1  # the one-sided start needs a whole window
        if max_samples is not None:
            last_ready = min(last_ready, self._next + int(max_samples) - 1)
        if last_ready < self._next:
            return _empty(), []
        a, b = self._next, last_ready
        la, lb = self._local(a), self._local(b) + 1
        self._cols['v'][la:lb] = self._velocity(a, b)
        if a == self._ready_from:
            series, _ = self._simulate(a, b, self._state)
            new = slice(0, None)
        else:
            series, _ = self._simulate(a - 1, b, self._state)
            new = slice(1, None)
        self._state = series.metrics['final_state']
        ft = np.asarray(series.f_d_n[new])[:lb - la]
        pt = np.asarray(series.p_load_w[new])[:lb - la]
        self._cols['ft'][la:lb] = ft
        self._cols['pt'][la:lb] = pt
        self._next = b + 1
        c = self._cols
        v = c['v'][la:lb]
        out = {'index': np.arange(a, b + 1), 't_s': c['t'][la:lb].copy(),
               'z_m': c['z'][la:lb].copy(), 'v_m_per_s': v.copy(),
               'force_measured_n': c['f'][la:lb].copy(), 'force_twin_n': ft.copy(),
               'mechanical_power_measured_w': c['f'][la:lb] * v,
               'mechanical_power_twin_w': ft * v,
               'load_power_measured_w': c['u'][la:lb] * c['i'][la:lb],
               'load_power_twin_w': pt.copy()}
        periods = self._periods()
        self._trim()
        return out, periods

    def _periods(self):
        """Compare every detected period whose samples all have predictions."""
        done = []
        while len(self._crossings) >= 2:
            c0, c1 = self._crossings[0], self._crossings[1]
            # first samples at or after the crossings: the period with both ends, as
            # validation.detect_periods gives it
            a, b = int(math.ceil(c0)), int(math.ceil(c1))
            if a < self._ready_from:
                self._crossings.pop(0)
                continue
            if b >= self._next:
                break
            lo, hi = self._local(a), self._local(b) + 1
            c = self._cols
            figures = period_metrics(c['t'][lo:hi], c['z'][lo:hi], c['v'][lo:hi],
                                     c['f'][lo:hi], c['ft'][lo:hi],
                                     c['u'][lo:hi] * c['i'][lo:hi], c['pt'][lo:hi])
            t0 = self._time_at(c0)
            t1 = self._time_at(c1)
            done.append(PeriodComparison(self._period_index, t0, t1, figures))
            self._period_index += 1
            self._crossings.pop(0)
        return done

    def _time_at(self, fractional_index):
        k = int(math.floor(fractional_index))
        frac = fractional_index - k
        t = self._cols['t']
        lo = self._local(k)
        if lo + 1 >= t.size:
            return float(t[lo])
        return float(t[lo] + frac * (t[lo + 1] - t[lo]))

    def _trim(self):
        """Drop buffered samples no longer needed (velocity window, open period)."""
        keep = self._next - self.half - 2
        if self._crossings:
            keep = min(keep, int(math.floor(self._crossings[0])) - 1)
        elif self._ready_from is None:
            keep = self._received - 4 * self.window  # waiting for a period: keep a little
        drop = keep - self._base
        if drop > 4096:  # trim in blocks (concatenation is the cost)
            for name in self._cols:
                self._cols[name] = self._cols[name][drop:]
            self._base += drop


def _empty():
    return {name: np.empty(0, dtype=int if name == 'index' else float) for name in CHANNELS}
