"""
The rig emulator's plant, ROS-free: an "as-built" HESA on a servo-hydraulic test machine.

The plant is the twin (``hesa_twin_pkg.core.model.simulate``) with its own constants, read from
``hesa_rig_pkg/config/rig_emulator.yaml`` (the hidden truth a calibration should find), plus
what a real rig adds:

* servo-actuator tracking: the actuator follows the commanded displacement through a second
  order lag z'' = w_n^2 (z_cmd - z) - 2 zeta w_n z' (bandwidth ``actuator_bandwidth_hz``,
  ``actuator_damping_ratio``), discretized exactly per sample (first-order hold);
* start from rest: actuator at rest at z = 0, the HESA installed (V_h = Q_m = 0), so the first
  periods are a transient (the accumulators charge over seconds);
* sensors: LVDT (white noise ``displacement_noise_m``), load cell of accuracy class
  ``force_class`` (ISO 7500-1; white noise of class/4 % of the reading plus 0.01 % of full
  scale), voltage, current and optional pressure channels (noise in % of full scale), every
  channel clipped to its range and quantized by a ``daq_bits`` DAQ over +/- its range;
* sample rates 1-5 kHz (``sample_rate_hz``).

API (SI everywhere, signs as RigSample: + compression, force + resisting):

``config = load_emulator_config(path=None, **overrides)``
    -> :class:`EmulatorConfig` (``.params``: the as-built TwinParameters).
``emu = RigEmulator(config, command, design=None, seed=None, run_id=1, start_ns=0)``
    ``command`` a :class:`~hesa_rig_pkg.core.recording.Command` (``Command.sine(A, f, n)``,
    ``Command.waveform(t, z)``, ``Command.from_msg(rig_command_msg)``); ``design`` a dict of
    Design fields (0 or missing = the as-built default).
    ``emu.take(n)`` -> RigRecord of the next ``n`` samples (fewer at the end, empty when
    done); the plant's state (actuator, twin V_h and Q_m, noise generator) is kept between
    calls, so chunks join exactly (the same samples as one long call).
    ``emu.done``, ``emu.samples_total`` (None for an endless sine, periods = 0),
    ``emu.info`` (the RunInfo to publish on /hesa/rig/run), ``emu.truth`` (noise-free actuator
    z and v and plant force of the last chunk, for tests).
``record = emulate(config, command, design=None, seed=None, ...)``
    -> the whole test as one RigRecord (``emu.take`` until done).

A node streams in real time by calling ``emu.take(n)`` with n = rate x elapsed time.
:class:`EmulatorError` is raised when the plant leaves the model's validity (a real rig
would trip on the pressure relief) or the command is unusable.
"""

from dataclasses import dataclass, field, replace
import math
import os
from pathlib import Path

import numpy as np
from scipy.linalg import expm
import yaml

from .recording import Command, DESIGN_FIELDS, RigRecord, RunInfo, SINE, WAVEFORM

CONFIG_NAME = 'rig_emulator.yaml'
_SOURCE_CONFIG = Path(__file__).resolve().parents[2] / 'config' / CONFIG_NAME

#: Rig settings of the YAML's ``rig`` section with their defaults (SI).
RIG_DEFAULTS = {
    'rig_id': 'hesa_rig_emulator',
    'sample_rate_hz': 1000.0,
    'actuator_bandwidth_hz': 30.0,
    'actuator_damping_ratio': 0.7,
    'displacement_range_m': 0.05,
    'displacement_noise_m': 3e-6,
    'force_range_n': 10000.0,
    'force_class': 0.5,
    'voltage_range_v': 100.0,
    'voltage_noise_fraction': 2e-4,
    'current_range_a': 10.0,
    'current_noise_fraction': 2e-4,
    'pressure_range_pa': 25e6,
    'pressure_noise_fraction': 5e-4,
    'pressures': ['hpa', 'lpa'],
    'daq_bits': 16,
    'seed': 0,
}


class EmulatorError(ValueError):
    """The emulator cannot run this configuration or command, or the plant left validity."""


@dataclass(frozen=True)
class EmulatorConfig:
    """The emulated rig: as-built twin parameters and the rig's actuator, sensors and DAQ."""

    params: object
    rig: dict = field(default_factory=lambda: dict(RIG_DEFAULTS))
    as_built: dict = field(default_factory=dict)
    path: str = ''

    def __getattr__(self, name):
        rig = object.__getattribute__(self, 'rig')
        if name in rig:
            return rig[name]
        raise AttributeError(name)

    def replace_rig(self, **changes):
        """Return a copy with rig settings changed (names of RIG_DEFAULTS)."""
        unknown = sorted(set(changes) - set(RIG_DEFAULTS))
        if unknown:
            raise EmulatorError('unknown rig setting(s): %s' % ', '.join(unknown))
        rig = dict(self.rig)
        rig.update(changes)
        _check_rig(rig)
        return replace(self, rig=rig)


def default_config_path():
    """Return the packaged rig_emulator.yaml (source tree, else the installed share/)."""
    if _SOURCE_CONFIG.is_file():
        return _SOURCE_CONFIG
    for prefix in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep):
        candidate = Path(prefix, 'share', 'hesa_rig_pkg', 'config', CONFIG_NAME)
        if prefix and candidate.is_file():
            return candidate
    raise EmulatorError('%s not found (source tree or AMENT_PREFIX_PATH)' % CONFIG_NAME)


def _check_rig(rig):
    for name, default in RIG_DEFAULTS.items():   # YAML 1.1 reads 4.0e8 as a string
        try:
            if isinstance(default, bool) or isinstance(default, (list, str)):
                continue
            rig[name] = int(rig[name]) if isinstance(default, int) else float(rig[name])
        except (TypeError, ValueError):
            raise EmulatorError('rig setting %s: %r is not a number' % (name, rig[name])) \
                from None
    rig['pressures'] = list(rig['pressures'] or [])
    rate = float(rig['sample_rate_hz'])
    if not 100.0 <= rate <= 20000.0:
        raise EmulatorError('sample_rate_hz %g outside 100-20000 Hz (a rig DAQ: 1-5 kHz)'
                            % rate)
    for name in ('actuator_bandwidth_hz', 'actuator_damping_ratio', 'displacement_range_m',
                 'force_range_n', 'voltage_range_v', 'current_range_a', 'pressure_range_pa'):
        if not float(rig[name]) > 0:
            raise EmulatorError('%s must be > 0, got %r' % (name, rig[name]))
    for name in ('displacement_noise_m', 'force_class', 'voltage_noise_fraction',
                 'current_noise_fraction', 'pressure_noise_fraction'):
        if not float(rig[name]) >= 0:
            raise EmulatorError('%s must be >= 0, got %r' % (name, rig[name]))
    if int(rig['daq_bits']) not in range(0, 33):
        raise EmulatorError('daq_bits must be 0 (no quantization) .. 32')
    unknown = sorted(set(rig['pressures']) - {'hpa', 'lpa'})
    if unknown:
        raise EmulatorError('pressures: the plant measures hpa and lpa, not %s' % unknown)


def load_emulator_config(path=None, **overrides):
    """
    Load the emulator's YAML (default: the packaged rig_emulator.yaml).

    The file has ``as_built`` (twin parameter names -> SI values that replace the twin's
    defaults: the hidden truth) and ``rig`` (RIG_DEFAULTS names). ``overrides`` replace
    either by name (a twin parameter name or a rig setting).
    """
    from hesa_twin_pkg.core.parameters import load_parameters, ParameterError
    from hesa_twin_pkg.core.paths import yaml_error_reason
    path = Path(path) if path else default_config_path()
    try:
        data = yaml.safe_load(path.read_text(encoding='utf-8')) or {}
    except OSError as err:
        raise EmulatorError('cannot read %s: %s' % (path, err)) from None
    except yaml.YAMLError as err:
        raise EmulatorError('%s: %s' % (path, yaml_error_reason(err))) from None
    if not isinstance(data, dict):
        raise EmulatorError('%s: expected a mapping with as_built and rig' % path)
    as_built = dict(data.get('as_built') or {})
    rig = dict(RIG_DEFAULTS)
    unknown = sorted(set(data.get('rig') or {}) - set(RIG_DEFAULTS))
    if unknown:
        raise EmulatorError('%s: unknown rig setting(s): %s' % (path, ', '.join(unknown)))
    rig.update(data.get('rig') or {})
    for name, value in overrides.items():
        (rig if name in RIG_DEFAULTS else as_built)[name] = value
    _check_rig(rig)
    try:
        params = load_parameters(**as_built)
    except ParameterError as err:
        raise EmulatorError('%s: as_built: %s' % (path, err)) from None
    return EmulatorConfig(params=params, rig=rig, as_built=as_built, path=str(path))


def _actuator_matrices(bandwidth_hz, damping, dt):
    """Exact first-order-hold discretization of the actuator: x+ = P x + G0 u + G1 u+."""
    wn = 2.0 * math.pi * bandwidth_hz
    a = np.zeros((4, 4))
    a[0, 1] = 1.0
    a[1, 0] = -wn * wn
    a[1, 1] = -2.0 * damping * wn
    a[1, 2] = wn * wn
    a[2, 3] = 1.0
    m = expm(a * dt)
    phi = m[:2, :2]
    gamma1 = m[:2, 2]      # response to u_k held
    gamma2 = m[:2, 3]      # response to the slope w = (u+ - u) / dt
    return phi, gamma1 - gamma2 / dt, gamma2 / dt


class RigEmulator:
    """The stateful emulated rig for one test (see the module docstring)."""

    def __init__(self, config, command, design=None, seed=None, run_id=1, start_ns=0,
                 test_name=''):
        if not isinstance(command, Command):
            command = Command.from_msg(command)
        self.config = config
        self.command = command
        self.rate = float(config.rig['sample_rate_hz'])
        self.dt = 1.0 / self.rate
        self.params = config.params
        self.design = {name: float((design or {}).get(name, 0.0) or 0.0)
                       for name in DESIGN_FIELDS}
        self.row = self._design_row()
        self.samples_total = self._samples_total()
        seed = config.rig['seed'] if seed is None else seed
        # one noise stream per channel, so that any chunking gives the same samples
        self._rng = dict(zip(('z', 'f', 'u', 'i', 'hpa', 'lpa'), (
            np.random.default_rng(s) for s in np.random.SeedSequence(int(seed)).spawn(6))))
        self._phi, self._g0, self._g1 = _actuator_matrices(
            config.rig['actuator_bandwidth_hz'], config.rig['actuator_damping_ratio'], self.dt)
        self._k = 0                 # samples produced
        self._x = np.zeros(2)       # actuator (z, v)
        self._u = 0.0               # command at the last sample
        self._state = (0.0, 0.0)    # twin (V_h, Q_m)
        self._last = None           # (t, z, v) of the last sample, joins chunks
        self.truth = {}
        self.start_ns = int(start_ns)
        r_ex = self.row[DESIGN_FIELDS.index('external_resistance_ohm')]
        self.info = RunInfo(
            run_id=int(run_id), rig_id=str(config.rig['rig_id']),
            test_name=test_name or _test_name(command), design=dict(self.design),
            external_resistance_ohm=float(r_ex), command=command, sample_rate_hz=self.rate,
            displacement_range_m=float(config.rig['displacement_range_m']),
            force_range_n=float(config.rig['force_range_n']),
            voltage_range_v=float(config.rig['voltage_range_v']),
            current_range_a=float(config.rig['current_range_a']), source='emulator',
            start_ns=self.start_ns)

    def _design_row(self):
        from hesa_twin_pkg.core.design import coupled_internal_resistance_ohm
        row = np.array([self.design[name] or getattr(self.params, name)
                        for name in DESIGN_FIELDS], dtype=float)
        i_ri = DESIGN_FIELDS.index('internal_resistance_ohm')
        if not self.design['internal_resistance_ohm']:
            kt = row[DESIGN_FIELDS.index('torque_constant_nm_per_a')]
            row[i_ri] = (self.params.internal_resistance_ohm
                         if kt == self.params.torque_constant_nm_per_a
                         else coupled_internal_resistance_ohm(kt, self.params))
        return row

    def _samples_total(self):
        c = self.command
        if c.kind == SINE:
            if not (c.frequency_hz > 0 and math.isfinite(c.frequency_hz)
                    and math.isfinite(c.amplitude_m)):
                raise EmulatorError('a sine command needs a finite frequency > 0 and amplitude')
            if abs(c.amplitude_m) > self.config.rig['displacement_range_m']:
                raise EmulatorError('amplitude %g m beyond the actuator range +/- %g m'
                                    % (c.amplitude_m, self.config.rig['displacement_range_m']))
            if c.periods == 0:
                return None
            return int(round(c.periods / c.frequency_hz * self.rate)) + 1
        if c.kind == WAVEFORM:
            t = np.asarray(c.waveform_time_s, dtype=float)
            z = np.asarray(c.waveform_displacement_m, dtype=float)
            if t.size < 2 or t.shape != z.shape:
                raise EmulatorError('a waveform needs >= 2 (time, displacement) pairs of '
                                    'equal length')
            if not (np.all(np.isfinite(t)) and np.all(np.isfinite(z))):
                raise EmulatorError('the waveform holds NaN or infinity')
            if t[0] != 0.0 or np.any(np.diff(t) <= 0):
                raise EmulatorError('waveform time must start at 0 and increase strictly')
            if np.max(np.abs(z)) > self.config.rig['displacement_range_m']:
                raise EmulatorError('the waveform leaves the actuator range')
            return int(math.floor(t[-1] * self.rate)) + 1
        raise EmulatorError('unknown command kind %r' % c.kind)

    def commanded(self, t):
        """Return the commanded displacement at times ``t`` (0 outside the command)."""
        c = self.command
        t = np.asarray(t, dtype=float)
        if c.kind == SINE:
            z = c.amplitude_m * np.sin(2.0 * math.pi * c.frequency_hz * t)
            if c.periods:
                z = np.where(t <= c.periods / c.frequency_hz, z, 0.0)
            return z
        return np.interp(t, c.waveform_time_s, c.waveform_displacement_m, left=0.0, right=0.0)

    @property
    def done(self):
        return self.samples_total is not None and self._k >= self.samples_total

    def take(self, n):
        """Return the next ``n`` measured samples as a RigRecord (fewer at the end)."""
        from hesa_twin_pkg.core.model import simulate
        n = int(n)
        if self.samples_total is not None:
            n = min(n, self.samples_total - self._k)
        if n <= 0:
            return self._record(np.zeros(0), {})
        k = self._k + np.arange(n)
        t = k * self.dt
        u = self.commanded(t)
        z = np.empty(n)
        v = np.empty(n)
        x0, x1 = float(self._x[0]), float(self._x[1])
        p, g0, g1 = self._phi, self._g0, self._g1
        u_prev = self._u
        start = 0
        if self._k == 0:   # the first sample: at rest
            z[0], v[0] = x0, x1
            u_prev = float(u[0])
            start = 1
        for j in range(start, n):
            uj = float(u[j])
            x0, x1 = (p[0, 0] * x0 + p[0, 1] * x1 + g0[0] * u_prev + g1[0] * uj,
                      p[1, 0] * x0 + p[1, 1] * x1 + g0[1] * u_prev + g1[1] * uj)
            z[j], v[j] = x0, x1
            u_prev = uj
        self._x = np.array([x0, x1])
        self._u = u_prev
        if self._last is None:
            tt, zz, vv, keep = t, z, v, slice(0, None)
        else:
            tt = np.concatenate([[self._last[0]], t])
            zz = np.concatenate([[self._last[1]], z])
            vv = np.concatenate([[self._last[2]], v])
            keep = slice(1, None)
        if tt.size < 2:   # a first chunk of one sample: the installed state at rest
            sig = {'f': np.zeros(1), 'i': np.zeros(1), 'u': np.zeros(1),
                   'hpa': np.full(1, self.params.initial_pressure_pa),
                   'lpa': np.full(1, self.params.initial_pressure_pa)}
        else:
            series = simulate(self.params, self.row, tt, zz, vv, initial_state=self._state)
            if not series.valid:
                raise EmulatorError('the plant left the model at t = %.3f s: %s'
                                    % (t[-1], series.reason_text))
            self._state = series.metrics['final_state']
            sig = {'f': series.f_d_n[keep], 'i': series.current_a[keep],
                   'u': series.current_a[keep] * self.row[5],
                   'hpa': series.p_hpa_pa[keep], 'lpa': series.p_lpa_pa[keep]}
        self._last = (float(t[-1]), float(z[-1]), float(v[-1]))
        self._k += n
        self.truth = {'t_s': t, 'z_m': z, 'v_m_per_s': v, 'command_m': u, 'force_n': sig['f'],
                      'current_a': sig['i'], 'voltage_v': sig['u']}
        return self._measure(t, z, sig)

    def _measure(self, t, z, sig):
        rig, rng = self.config.rig, self._rng
        n = t.size
        z_m = self._sensor(z + rng['z'].normal(0.0, rig['displacement_noise_m'], n),
                           rig['displacement_range_m'])
        f = sig['f']
        sigma_f = rig['force_class'] / 400.0 * np.abs(f) + 1e-4 * rig['force_range_n']
        f_m = self._sensor(f + sigma_f * rng['f'].standard_normal(n), rig['force_range_n'])
        u_fs, i_fs, p_fs = rig['voltage_range_v'], rig['current_range_a'], rig['pressure_range_pa']
        u_m = self._sensor(sig['u'] + rng['u'].normal(0.0, rig['voltage_noise_fraction'] * u_fs,
                                                      n), u_fs)
        i_m = self._sensor(sig['i'] + rng['i'].normal(0.0, rig['current_noise_fraction'] * i_fs,
                                                      n), i_fs)
        pressures = {}
        for name in rig['pressures']:
            noise = rng[name].normal(0.0, rig['pressure_noise_fraction'] * p_fs, n)
            pressures[name] = self._sensor(sig[name] + noise, p_fs)
        return self._record(t, {'z': z_m, 'f': f_m, 'u': u_m, 'i': i_m, 'p': pressures})

    def _sensor(self, x, full_scale):
        """Clip to +/- full scale and quantize to the DAQ's steps."""
        x = np.clip(x, -full_scale, full_scale)
        bits = int(self.config.rig['daq_bits'])
        if bits:
            lsb = 2.0 * full_scale / 2 ** bits
            x = np.round(x / lsb) * lsb
        return x

    def _record(self, t, m):
        empty = np.zeros(0)
        t0 = t[0] if t.size else 0.0
        return RigRecord(self.info, t - t0, m.get('z', empty), m.get('f', empty),
                         m.get('u', empty), m.get('i', empty), m.get('p', {}),
                         self.start_ns + int(round(t0 * 1e9)))


def _test_name(command):
    if command.kind == SINE:
        return 'emulated sine %g mm %g Hz' % (command.amplitude_m * 1e3, command.frequency_hz)
    return 'emulated waveform %.1f s' % command.waveform_time_s[-1]


def emulate(config, command, design=None, seed=None, run_id=1, start_ns=0, test_name='',
            chunk=10000):
    """Run a whole test and return it as one RigRecord (t from 0 at the first sample)."""
    emu = RigEmulator(config, command, design, seed, run_id, start_ns, test_name)
    if emu.samples_total is None:
        raise EmulatorError('an endless sine (periods = 0) cannot be emulated offline: give '
                            'the number of periods')
    parts = []
    while not emu.done:
        parts.append(emu.take(chunk))
    cat = {name: np.concatenate([getattr(p, name) for p in parts])
           for name in ('displacement_m', 'force_n', 'load_voltage_v', 'load_current_a')}
    t = np.arange(emu.samples_total) * emu.dt
    pressures = {k: np.concatenate([p.pressures[k] for p in parts]) for k in parts[0].pressures}
    return RigRecord(emu.info, t, cat['displacement_m'], cat['force_n'], cat['load_voltage_v'],
                     cat['load_current_a'], pressures, int(start_ns))


def multisine(frequencies_hz, amplitudes_m, duration_s, rate_hz=1000.0, seed=0, ramp_s=1.0):
    """
    Return a multi-sine waveform command (random phases, cosine ramp-in of ``ramp_s``).

    Periodic with the fundamental when the frequencies are its multiples.
    """
    rng = np.random.default_rng(seed)
    t = np.arange(int(round(duration_s * rate_hz)) + 1) / rate_hz
    z = np.zeros_like(t)
    for f, a in zip(frequencies_hz, amplitudes_m):
        z += a * np.sin(2.0 * math.pi * f * t + rng.uniform(0.0, 2.0 * math.pi))
    ramp = np.clip(t / ramp_s, 0.0, 1.0) if ramp_s > 0 else np.ones_like(t)
    z *= 0.5 - 0.5 * np.cos(math.pi * ramp)
    z[0] = 0.0
    return Command.waveform(t, z)
