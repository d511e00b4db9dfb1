"""Rig emulator plant: chunked streaming, determinism, actuator lag, sensors, start from rest."""

import math

from hesa_rig_pkg.core.emulator import emulate, EmulatorError, load_emulator_config, multisine, \
    RigEmulator
from hesa_rig_pkg.core.recording import Command
from hesa_twin_pkg.core.parameters import load_parameters
import numpy as np
import pytest


@pytest.fixture(scope='module')
def config():
    return load_emulator_config()


def test_as_built_constants_differ_from_the_twin_defaults(config):
    defaults = load_parameters()
    assert config.as_built
    for name, value in config.as_built.items():
        assert getattr(config.params, name) == pytest.approx(float(value))
        assert getattr(defaults, name) != pytest.approx(float(value)), name


def test_chunks_join_exactly_and_runs_are_deterministic(config):
    whole = emulate(config, Command.sine(0.01, 1.0, 4), seed=3)
    emu = RigEmulator(config, Command.sine(0.01, 1.0, 4), seed=3)
    parts = []
    sizes = [1, 2, 37, 500, 999]
    while not emu.done:
        parts.append(emu.take(sizes[len(parts) % len(sizes)]))
    assert emu.take(10).t_s.size == 0
    for name in ('displacement_m', 'force_n', 'load_voltage_v', 'load_current_a'):
        joined = np.concatenate([getattr(p, name) for p in parts])
        np.testing.assert_array_equal(joined, getattr(whole, name))
    again = emulate(config, Command.sine(0.01, 1.0, 4), seed=3)
    np.testing.assert_array_equal(again.force_n, whole.force_n)
    other = emulate(config, Command.sine(0.01, 1.0, 4), seed=4)
    assert np.any(other.force_n != whole.force_n)


def test_actuator_follows_with_a_second_order_lag(config):
    cfg = config.replace_rig(displacement_noise_m=0.0, daq_bits=0, actuator_bandwidth_hz=5.0,
                             actuator_damping_ratio=0.7)
    f = 2.0
    emu = RigEmulator(cfg, Command.sine(0.01, f, 10))
    emu.take(4000)
    z, t = emu.truth['z_m'], emu.truth['t_s']
    # steady response of w_n^2 / (s^2 + 2 zeta w_n s + w_n^2) at s = j w
    wn, w = 2 * math.pi * 5.0, 2 * math.pi * f
    h = wn ** 2 / complex(wn ** 2 - w ** 2, 2 * 0.7 * wn * w)
    last = t >= 1.0
    fit = np.linalg.lstsq(np.column_stack([np.sin(w * t[last]), np.cos(w * t[last])]),
                          z[last], rcond=None)[0]
    assert math.hypot(*fit) == pytest.approx(0.01 * abs(h), rel=2e-3)
    assert math.atan2(fit[1], fit[0]) == pytest.approx(np.angle(h), abs=2e-3)


def test_sensors_add_noise_and_quantization(config):
    emu = RigEmulator(config, Command.sine(0.01, 1.0, 3), seed=0)
    rec = emu.take(3001)
    noise = rec.displacement_m - emu.truth['z_m']
    assert 1.5e-6 < np.std(noise) < 5e-6
    lsb = 2 * config.rig['force_range_n'] / 2 ** 16
    np.testing.assert_allclose(rec.force_n / lsb, np.round(rec.force_n / lsb), atol=1e-6)
    assert np.std(rec.force_n - emu.truth['force_n']) > 0.5
    np.testing.assert_allclose(rec.load_voltage_v, emu.truth['current_a']
                               * emu.info.external_resistance_ohm, atol=0.2)


def test_first_periods_are_a_transient_from_rest(config):
    rec = emulate(config, Command.sine(0.015, 1.0, 8), seed=0)
    assert abs(rec.force_n[0]) < 5.0 and rec.displacement_m[0] == pytest.approx(0.0, abs=1e-5)
    peaks = [np.max(rec.force_n[k * 1000:(k + 1) * 1000]) for k in range(8)]
    assert abs(peaks[0] - peaks[-1]) > 0.05 * peaks[-1]
    assert abs(peaks[-2] - peaks[-1]) < 0.02 * peaks[-1]


def test_bad_commands_are_refused(config):
    with pytest.raises(EmulatorError, match='frequency'):
        RigEmulator(config, Command.sine(0.01, 0.0, 3))
    with pytest.raises(EmulatorError, match='range'):
        RigEmulator(config, Command.sine(0.2, 1.0, 3))
    with pytest.raises(EmulatorError, match='increase'):
        RigEmulator(config, Command.waveform([0.0, 1.0, 1.0], [0.0, 0.001, 0.0]))
    with pytest.raises(EmulatorError, match='endless'):
        emulate(config, Command.sine(0.01, 1.0, 0))
    with pytest.raises(EmulatorError, match='sample_rate_hz'):
        config.replace_rig(sample_rate_hz=10.0)


def test_waveform_and_5_khz(config):
    cmd = multisine([0.5, 1.0, 1.5], [0.006, 0.004, 0.003], 4.0, seed=1)
    rec = emulate(config.replace_rig(sample_rate_hz=5000.0), cmd, seed=1)
    assert len(rec) == 20001 and rec.info.sample_rate_hz == 5000.0
    assert np.max(np.abs(rec.displacement_m)) > 0.005


def test_a_config_file_that_is_not_yaml_is_refused_in_one_line(tmp_path):
    bad = tmp_path / 'rig.yaml'
    bad.write_text('as_built: {motor_mechanical_efficiency: 0.8\n')
    with pytest.raises(EmulatorError) as refused:
        load_emulator_config(bad)
    text = str(refused.value)
    assert '\n' not in text and text.startswith('%s: not valid YAML: line 2' % bad), text
