"""Emulator -> bag -> validate, calibrate: the twin with the rig's constants fits, defaults miss.

The cases here (other as-built constants, other seeds, other amplitudes than the ones the
defaults were chosen on) are the report cases of docs/rig-interface.md.
"""

import shutil

from hesa_rig_pkg.core.bags import BagError
from hesa_rig_pkg.core.calibration import calibrate
from hesa_rig_pkg.core.emulator import emulate, load_emulator_config
from hesa_rig_pkg.core.recording import Command, load_runs, write_runs
from hesa_rig_pkg.core.validation import detect_periods, validate_bags
from hesa_twin_pkg.core.parameters import load_parameters, save_parameters
import numpy as np
import pytest

PROTOTYPE = {'bore_m': 0.0635, 'motor_displacement_m3': 28e-6, 'gear_ratio': 4.3,
             'torque_constant_nm_per_a': 0.242, 'external_resistance_ohm': 20.0}
#: Hidden constants of this test's rig (not the packaged emulator's).
TRUTH = {'motor_mechanical_efficiency': 0.82, 'motor_volumetric_efficiency': 0.91,
         'check_valve_slope_pa_s_per_m3': 3.5e8, 'local_loss_coefficient': 1.2,
         'hpa_precharge_pressure_pa': 4.85e5}
#: Calibration tolerances (absolute for efficiencies, relative for the others).
TOLERANCE = {'motor_mechanical_efficiency': 0.005, 'motor_volumetric_efficiency': 0.003,
             'check_valve_slope_pa_s_per_m3': 0.03, 'local_loss_coefficient': 0.15,
             'hpa_precharge_pressure_pa': 0.01}
CASES = [(0.012, 1.0, 201), (0.018, 1.0, 202), (0.016, 1.5, 203)]


@pytest.fixture(scope='module')
def rig():
    return load_emulator_config(**TRUTH)


@pytest.fixture(scope='module')
def bags(rig, tmp_path_factory):
    folder = tmp_path_factory.mktemp('rigbags')
    out = []
    for k, (a, f, seed) in enumerate(CASES):
        rec = emulate(rig, Command.sine(a, f, int(20 * f)), design=PROTOTYPE, seed=seed,
                      run_id=k + 1, start_ns=10**18)
        out.append(write_runs(folder / ('run%d' % k), [rec]))
    return out


def test_periods_are_detected_not_assumed(bags):
    (rec,) = load_runs(bags[0])
    periods = detect_periods(rec.t_s, rec.displacement_m)   # no command frequency
    assert len(periods) >= 17
    lengths = np.diff(np.array(periods), axis=1).ravel()
    assert np.all(np.abs(lengths - 1000) <= 1)


def test_validate_small_with_the_rigs_constants_larger_with_defaults(rig, bags):
    good = validate_bags(bags, rig.params)
    bad = validate_bags(bags, load_parameters())
    for g, b in zip(good, bad):
        assert g['periods_compared'] >= 15 and g['initial_state'] == 'periodic'
        assert g['force_nrmse'] < 0.003, g['force_nrmse']
        assert abs(g['energy_per_cycle_error']) < 0.003
        assert abs(g['eta_twin'] - g['eta_measured']) < 0.002
        assert abs(g['c_pk_twin'] / g['c_pk_measured'] - 1) < 0.01
        assert b['force_nrmse'] > 0.02 and b['force_nrmse'] > 10 * g['force_nrmse']
        assert len(g['periods']) == g['periods_compared']


def test_calibration_recovers_the_hidden_constants(rig, bags, tmp_path):
    result = calibrate(bags, list(TRUTH), load_parameters())
    for name, truth in TRUTH.items():
        got = result['parameters'][name]['value']
        tol = TOLERANCE[name] * (1 if 'efficiency' in name else truth)
        assert abs(got - truth) <= tol, (name, got, truth)
        assert result['parameters'][name]['stderr'] > 0
    assert result['residual_after'] < 0.2 * result['residual_before']
    assert result['residual_detail_after']['force_nrmse'] < 0.003
    path = save_parameters(result['params'], tmp_path / 'cal.yaml')
    back = load_parameters(path)
    assert back.fingerprint() == result['params'].fingerprint()
    after = validate_bags(bags[:1], back)
    assert after[0]['force_nrmse'] < 0.003


def test_unidentifiable_parameters_are_reported(bags):
    # the motor's and the gearbox's efficiency scale the same torque: only their product shows
    result = calibrate(bags[:1], ['motor_mechanical_efficiency', 'gearbox_efficiency'],
                       load_parameters(), fit_periods=3)
    assert not result['identifiable']
    assert any('not separately identifiable' in w and 'gearbox_efficiency' in w
               for w in result['warnings'])


def test_a_design_field_every_run_gives_is_refused_before_the_fit(bags):
    """bore_m comes from each run's design: 'fitting' it ran the fit and changed nothing."""
    from hesa_rig_pkg.core.calibration import CalibrationError
    for name in ('bore_m', 'external_resistance_ohm'):
        with pytest.raises(CalibrationError, match='%s is given by the design of every run'
                           % name):
            calibrate(bags[:1], ['local_loss_coefficient', name], load_parameters())
    # the HPA pre-charge is not in these runs' designs (0): it is fitted from the bags
    assert 'hpa_precharge_pressure_pa' not in PROTOTYPE


def test_the_same_bag_twice_is_refused_before_the_fit(bags):
    """Another spelling of its path had counted it as two runs: its weight doubled."""
    from hesa_rig_pkg.core.calibration import CalibrationError
    with pytest.raises(CalibrationError, match='is given twice'):
        calibrate([bags[0], str(bags[0]) + '/'], ['local_loss_coefficient'], load_parameters())


def test_truncated_or_corrupt_bag_gives_a_clear_error(bags, tmp_path):
    broken = tmp_path / 'broken'
    shutil.copytree(bags[0], broken)
    (mcap,) = broken.glob('*.mcap')
    data = mcap.read_bytes()
    mcap.write_bytes(data[:len(data) // 2])
    with pytest.raises(BagError):
        validate_bags([broken], load_parameters())
    (broken / 'metadata.yaml').unlink()
    with pytest.raises(BagError, match='incomplete'):
        validate_bags([broken], load_parameters())


def test_a_bag_without_rig_samples_names_its_topics_and_a_twin_bag_says_how_to_see_it(
        tmp_path):
    """
    A bag of the twin's samples (hesa record of an excitation) is no rig test.

    The refusal says so and how to see its loops (hesa view BAG), where it had only listed
    the topics; that reader refuses a twin bag it cannot draw, with the reason.
    """
    from hesa_rig_pkg.core.bags import BagWriter, qos_profile
    topics = {'twin': ('/hesa/twin/samples', 'hesa_msgs/msg/TwinSample'),
              'other': ('/hesa/twin/efficiency', 'hesa_msgs/msg/TwinEfficiency')}
    for name, (topic, type_name) in topics.items():
        with BagWriter(tmp_path / name) as bag:
            bag.add_topic(topic, type_name, [qos_profile('reliable', 'volatile', 1000)])
    with pytest.raises(BagError) as refused:
        load_runs(tmp_path / 'twin')
    assert 'has no /hesa/rig/samples topic' in str(refused.value)
    assert 'recording of the twin' in str(refused.value)
    assert 'hesa view %s --save F.rrd' % (tmp_path / 'twin') in str(refused.value)
    with pytest.raises(BagError) as refused:
        load_runs(tmp_path / 'other')
    assert 'its topics: /hesa/twin/efficiency' in str(refused.value)
    assert 'recording of the twin' not in str(refused.value)
    # the reader behind hesa view BAG: a twin bag without samples, a bag without the topic
    from hesa_rig_pkg.core.recording import is_twin_bag, load_twin_excitations
    from hesa_rig_pkg.core.signals import SignalError
    assert is_twin_bag(tmp_path / 'twin') and not is_twin_bag(tmp_path / 'other')
    with pytest.raises(SignalError, match='no samples on /hesa/twin/samples'):
        load_twin_excitations(tmp_path / 'twin')
    with pytest.raises(BagError, match="has no /hesa/twin/samples topic .the twin's samples."):
        load_twin_excitations(tmp_path / 'other')
    with BagWriter(tmp_path / 'typed') as bag:     # the right name, another type
        bag.add_topic('/hesa/twin/samples', 'hesa_msgs/msg/RigSample',
                      [qos_profile('reliable', 'volatile', 1000)])
    with pytest.raises(BagError, match='has type hesa_msgs/msg/RigSample, expected '
                                       'hesa_msgs/msg/TwinSample'):
        load_twin_excitations(tmp_path / 'typed')


def test_a_record_without_motion_or_force_is_refused_not_a_perfect_match():
    """Every metric came out 0 (NRMSE 0 %, c_pk 0, exit 0) for a rig at rest."""
    from hesa_rig_pkg.core.recording import RigRecord, RunInfo
    from hesa_rig_pkg.core.signals import SignalError
    from hesa_rig_pkg.core.validation import validate_record
    params = load_parameters()
    t = np.arange(0.0, 5.0, 0.001)
    moving = 0.01 * np.sin(2 * np.pi * t)
    force = 1500.0 * np.cos(2 * np.pi * t)
    still = np.zeros_like(t)
    for z, f, channel in ((still, still, 'displacement'), (moving, still, 'force'),
                          (still + 0.002, force, 'displacement')):
        record = RigRecord(RunInfo(), t, z, f, still, still)
        with pytest.raises(SignalError, match='the %s channel never changes' % channel):
            validate_record(record, params)


def test_a_run_without_a_whole_period_is_compared_from_rest_or_a_fitted_start(rig):
    """
    No whole period to start from: the twin starts at rest or from a fitted state.

    A record that begins at rest starts the twin at rest; one that begins in motion gets
    the twin's state fitted to its first seconds (no test ran either path before).
    """
    from hesa_rig_pkg.core.validation import validate_record
    t = np.arange(0, 1.6, 0.005)
    dwell = Command.waveform(t, np.where(t < 0.4, 0.0, 0.012 * np.sin(2 * np.pi * (t - 0.4))))
    at_rest = emulate(rig, dwell, design=PROTOTYPE, seed=8, run_id=2, start_ns=10**18)
    in_motion = emulate(rig, Command.sine(0.012, 1.0, 1), design=PROTOTYPE, seed=7,
                        run_id=3, start_ns=10**18).segment(300, 1001)
    for record, start in ((at_rest, 'rest'), (in_motion, 'fitted')):
        good = validate_record(record, rig.params)
        bad = validate_record(record, load_parameters())
        assert good['periods_detected'] == 0 and good['periods_compared'] == 0
        assert good['initial_state'] == bad['initial_state'] == start
        assert good['force_nrmse'] < 0.005 < 0.015 < bad['force_nrmse'], (
            start, good['force_nrmse'], bad['force_nrmse'])
        assert abs(good['c_pk_twin'] / good['c_pk_measured'] - 1) < 0.01
