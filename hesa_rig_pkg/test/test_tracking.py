"""The tracking twin core: chunked stepping equals one offline run; consistent starts."""

from hesa_rig_pkg.core.replay_schedule import (check_clock_hz, check_wait, MAX_CLOCK_HZ,
                                               MAX_WAIT_S, Schedule, ScheduleError)
from hesa_rig_pkg.core.rig_commands import CommandError, validate_command, validate_resistance
from hesa_rig_pkg.core.signals import velocity
from hesa_rig_pkg.core.tracking import PERIOD_FIELDS, TrackingError, TrackingTwin
from hesa_rig_pkg.core.validation import period_metrics
from hesa_twin_pkg.core.catalogue import DutyCycle
from hesa_twin_pkg.core.design import design_row
from hesa_twin_pkg.core.model import simulate, simulate_periodic
from hesa_twin_pkg.core.parameters import load_parameters
import numpy as np
import pytest

RATE = 1000.0


@pytest.fixture(scope='module')
def rig():
    """Make a 'measurement' of the twin itself: 10 mm, 1 Hz, 4 s from rest."""
    params = load_parameters()
    row = design_row(params)
    t = np.arange(4001) / RATE
    z = 0.01 * np.sin(2 * np.pi * t)
    v = velocity(t, z)
    series = simulate(params, row, t, z, v)
    return params, row, t, z, v, series


def feed(twin, t, z, f, chunk):
    outs, periods = [], []
    zeros = np.zeros_like(t)
    for a in range(0, t.size, chunk):
        twin.push(t[a:a + chunk], z[a:a + chunk], f[a:a + chunk], zeros[a:a + chunk],
                  zeros[a:a + chunk])
        out, per = twin.step()
        outs.append(out)
        periods += per
    return {k: np.concatenate([o[k] for o in outs]) for k in outs[0]}, periods


@pytest.mark.parametrize('chunk', [1, 7, 250])
def test_chunked_tracking_from_rest_equals_one_offline_run(rig, chunk):
    params, row, t, z, v, series = rig
    twin = TrackingTwin(params, row, RATE, start='rest')
    out, periods = feed(twin, t, z, series.f_d_n, chunk)
    n = t.size - twin.half  # the last half window waits for look-ahead that never comes
    assert out['index'].tolist() == list(range(n))
    np.testing.assert_allclose(out['v_m_per_s'], v[:n], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(out['force_twin_n'], series.f_d_n[:n], rtol=1e-6, atol=1e-6)
    assert len(periods) == 2  # crossings at 1, 2, 3 s: the last period waits for its end
    for p in periods:
        assert p.period_s == pytest.approx(1.0, abs=1e-3)
        assert p.metrics['force_nrmse'] < 1e-6


def test_preroll_starts_in_the_periodic_state(rig):
    params, row, t, z, v, _ = rig
    steady = simulate_periodic(params, row, DutyCycle(0.01, 1.0), samples_per_period=1000)
    force = np.tile(steady.f_d_n[:-1], 4)
    force = np.concatenate([force, force[:1]])
    start = 1500  # the 'recording' starts mid-test, already steady
    twin = TrackingTwin(params, row, RATE, start='preroll')
    out, periods = feed(twin, t[start:] - t[start], z[start:], force[start:], 50)
    assert twin.preroll_iterations >= 2
    assert out['index'][0] >= 400  # nothing before the first detected period is predicted
    assert periods and all(p.metrics['force_nrmse'] < 0.02 for p in periods), \
        [p.metrics['force_nrmse'] for p in periods]
    # a from-rest start on the same steady record is what the pre-roll avoids
    rest = TrackingTwin(params, row, RATE, start='rest')
    _, from_rest = feed(rest, t[start:] - t[start], z[start:], force[start:], 50)
    assert abs(periods[0].metrics['peak_force_error']) < 1e-3
    assert abs(from_rest[0].metrics['peak_force_error']) > 0.03


def test_a_sample_that_is_not_a_measurement_is_refused_naming_it(rig):
    params, row, *_ = rig
    twin = TrackingTwin(params, row, RATE)
    twin.push([0.0, 0.001], [0, 0], [0, 0], [0, 0], [0, 0])
    for k, channel in enumerate(('displacement', 'force', 'voltage', 'current')):
        values = [[0.0, 0.0] for _ in range(4)]
        values[k][1] = float('nan') if k % 2 else float('inf')
        with pytest.raises(TrackingError, match='the %s of the sample at t = 0.003' % channel):
            twin.push([0.002, 0.003], *values)
    with pytest.raises(TrackingError, match='the time of the sample'):
        twin.push([float('nan')], [0], [0], [0], [0])
    assert twin.received == 2     # nothing of a refused batch was kept
    twin.push([0.002, 0.003], [0, 0], [0, 0], [0, 0], [0, 0])
    assert twin.received == 4


def test_time_must_increase(rig):
    params, row, *_ = rig
    twin = TrackingTwin(params, row, RATE)
    twin.push([0.0, 0.001], [0, 0], [0, 0], [0, 0], [0, 0])
    with pytest.raises(TrackingError, match='increase'):
        twin.push([0.001], [0], [0], [0], [0])
    with pytest.raises(TrackingError):
        TrackingTwin(params, row, RATE, start='later')


def test_tracking_period_definitions_are_validations():
    t = np.linspace(0, 1, 1001)
    z = 0.01 * np.sin(2 * np.pi * t)
    v = np.gradient(z, t)
    f = 1000 * np.sign(v)
    figures = period_metrics(t, z, v, f, 1.1 * f, 0.5 * f * v, 0.5 * f * v)
    msg = {name: figures[key] for name, key in PERIOD_FIELDS.items()}
    assert msg['peak_force_error'] == pytest.approx(0.1)
    assert msg['force_nrmse'] == pytest.approx(100 / 2000, rel=1e-3)
    assert msg['eta_measured'] == pytest.approx(0.5, rel=1e-3)
    assert msg['energy_measured_j'] == pytest.approx(40.0, rel=1e-2)  # dissipated: > 0
    assert msg['energy_twin_j'] == pytest.approx(44.0, rel=1e-2)
    assert msg['c_pk_twin_ns_per_m'] == pytest.approx(1.1 * msg['c_pk_measured_ns_per_m'])


def test_each_period_is_compared_by_validations_period_metrics(rig):
    """A TrackingPeriod is period_metrics of the period's samples, both ends included."""
    params, row, t, z, v, series = rig
    f = series.f_d_n
    twin = TrackingTwin(params, row, RATE, start='rest')
    outs, periods = [], []
    voltage = 1e-3 * f
    current = np.full(t.size, 2.0)
    for a in range(0, t.size, 37):
        s = slice(a, a + 37)
        twin.push(t[s], z[s], 1.02 * f[s], voltage[s], current[s])
        out, per = twin.step()
        outs.append(out)
        periods += per
    out = {k: np.concatenate([o[k] for o in outs]) for k in outs[0]}
    assert len(periods) == 2
    for p in periods:
        a = int(round(p.metrics['t_start_s'] * RATE))
        b = a + int(round(p.metrics['period_s'] * RATE))
        # the first samples at or after the crossings of mid stroke
        assert t[a - 1] < p.t_start_s <= t[a] and t[b - 1] < p.t_end_s <= t[b]
        s = slice(a, b + 1)
        expected = period_metrics(t[s], z[s], out['v_m_per_s'][s], 1.02 * f[s],
                                  out['force_twin_n'][s], voltage[s] * current[s],
                                  out['load_power_twin_w'][s])
        assert p.metrics == expected
        assert p.metrics['force_nrmse'] > 1e-3 and p.metrics['eta_measured'] > 0
        assert set(PERIOD_FIELDS.values()) <= set(p.metrics)


def test_commands_are_validated_and_bounded():
    command = validate_command(0, 0.01, 2.0, 3)
    assert command.duration_s == 1.5
    assert command.displacement([0.125])[0] == pytest.approx(0.01)
    for args, text in (((0, 0.1, 1.0, 1), 'stroke'), ((0, 0.01, 0.0, 1), 'frequency'),
                       ((0, float('nan'), 1.0, 1), 'finite'), ((0, 0.05, 10.0, 1), 'velocity'),
                       ((0, 0.01, 1.0, -1), 'periods'), ((3,), 'kind')):
        with pytest.raises(CommandError, match=text):
            validate_command(*args)
    wave = validate_command(1, waveform_time_s=[0, 1, 2], waveform_displacement_m=[0, 1e-3, 0])
    assert wave.duration_s == 2.0
    with pytest.raises(CommandError, match='start at 0'):
        validate_command(1, waveform_time_s=[1, 2], waveform_displacement_m=[0, 0])
    with pytest.raises(CommandError, match='points'):
        validate_command(1, waveform_time_s=[0, 1], waveform_displacement_m=[0])
    assert validate_resistance(0.0, 20.0) == 20.0
    with pytest.raises(CommandError):
        validate_resistance(-1.0, 20.0)


def test_replay_schedule_maps_bag_time_to_wall_time_and_loops():
    s = Schedule(1_000_000_000, 3_000_000_000, 2.0, 100.0)
    assert s.wall_time(1_000_000_000) == 100.0
    assert s.wall_time(3_000_000_000) == pytest.approx(101.0)
    assert s.wall_time(1_000_000_000, loop=1) == pytest.approx(101.0005)
    assert s.clock_ns(101.0) == 3_000_000_000
    assert s.duration_s() == pytest.approx(1.0)
    with pytest.raises(ScheduleError):
        Schedule(0, 1, 0.0, 0.0)


def test_a_replays_clock_rate_and_waits_are_finite_and_bounded():
    """A wait of NaN had scheduled every message at NaN; a 1e9 Hz clock starved the messages."""
    assert check_clock_hz(0) == 0.0 and check_clock_hz(MAX_CLOCK_HZ) == MAX_CLOCK_HZ
    assert check_wait(0, 'the start delay') == 0.0 and check_wait(MAX_WAIT_S, 'x') == MAX_WAIT_S
    for bad in (-1.0, float('nan'), float('inf'), 1e9):
        with pytest.raises(ScheduleError, match='/clock rate'):
            check_clock_hz(bad)
        with pytest.raises(ScheduleError, match='the start delay'):
            check_wait(bad, 'the start delay')
