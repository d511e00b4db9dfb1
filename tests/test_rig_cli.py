"""hesa import-csv -> calibrate --json -> validate --json through the installed hesa command."""

import json

from hesa_rig_pkg.core.csv_import import write_instron_csv
from hesa_rig_pkg.core.emulator import emulate, load_emulator_config
from hesa_rig_pkg.core.recording import Command
import pytest
from ros_helpers import run_cli

DESIGN = ['--bore-mm', '63.5', '--displacement-cc', '28', '--gear-ratio', '4.3', '--kt',
          '0.242', '--rex-ohm', '20']
PROTOTYPE = {'bore_m': 0.0635, 'motor_displacement_m3': 28e-6, 'gear_ratio': 4.3,
             'torque_constant_nm_per_a': 0.242, 'external_resistance_ohm': 20.0}
TRUTH = {'motor_mechanical_efficiency': 0.83, 'motor_volumetric_efficiency': 0.88,
         'check_valve_slope_pa_s_per_m3': 3.3e8, 'local_loss_coefficient': 1.3}


@pytest.fixture(scope='module')
def csv_files(tmp_path_factory):
    folder = tmp_path_factory.mktemp('rigcsv')
    rig = load_emulator_config(hpa_precharge_pressure_pa=5e5, **TRUTH)
    out = []
    for k, (a, f, style) in enumerate([(0.01, 1.0, 'plain'), (0.02, 1.5, 'wavematrix')]):
        rec = emulate(rig, Command.sine(a, f, int(15 * f)), design=PROTOTYPE, seed=300 + k)
        out.append(write_instron_csv(folder / ('run%d.csv' % k), rec, style=style,
                                     preamble=['Sample: prototype']))
    return out


def test_import_calibrate_validate(csv_files, tmp_path):
    bags = []
    for k, path in enumerate(csv_files):
        bag = tmp_path / ('bag%d' % k)
        done = run_cli('import-csv', str(path), '--output', str(bag), *DESIGN,
                       '--start-time', '1700000000')
        assert done.returncode == 0, done.stderr
        assert 'decimal point, utf-8-sig' in done.stdout, done.stdout   # as it was read
        bags.append(str(bag))
    out = tmp_path / 'cal.yaml'
    done = run_cli('calibrate', *bags, '--fit', *TRUTH, '--output', str(out), '--json',
                   timeout_s=300)
    assert done.returncode == 0, done.stderr
    result = json.loads(done.stdout)
    for name, truth in TRUTH.items():
        assert abs(result['parameters'][name]['value'] / truth - 1) < 0.03, name
    assert result['residual_after'] < result['residual_before']
    assert out.read_text().count('ros__parameters') == 1
    done = run_cli('validate', *bags, '--params', str(out), '--json')
    assert done.returncode == 0, done.stderr
    runs = json.loads(done.stdout)['runs']
    # a path that is no bag (a shell glob's README.md) is named and skipped, exit 3; the
    # bags are still compared (it refused the whole command before 2026-12-25)
    readme = tmp_path / 'README.md'
    readme.write_text('not a bag\n')
    done = run_cli('validate', *bags, str(readme), '--json')
    assert done.returncode == 3 and 'README.md is not a bag directory' in done.stderr
    answer = json.loads(done.stdout)
    assert [r['bag'] for r in answer['refused']] == [str(readme)]
    before = answer['runs']
    assert [r['bag'] for r in before] == bags
    for r, b in zip(runs, before):
        for key in ('force_nrmse', 'peak_force_error', 'energy_per_cycle_error',
                    'c_pk_measured', 'c_pk_twin', 'eta_measured', 'eta_twin'):
            assert key in r
        assert r['force_nrmse'] < 0.005 < b['force_nrmse']


def test_broken_csv_writes_nothing(tmp_path):
    bad = tmp_path / 'bad.csv'
    bad.write_text('"Time (s)","Position (mm)","Load (kN)","Voltage (V)","Current (A)"\n'
                   '0,1,2,3,4\n0.001,1,nan,3,4\n0.002,1,2,3,4\n')
    done = run_cli('import-csv', str(bad), '--output', str(tmp_path / 'bag'))
    assert done.returncode == 3 and 'line 3' in done.stderr
    assert not (tmp_path / 'bag').exists()
    done = run_cli('validate', str(tmp_path / 'nothing'))
    assert done.returncode == 3 and 'does not exist' in done.stderr


def test_a_twin_bag_with_a_cut_period_and_two_excitations_says_so(tmp_path):
    """
    A twin bag stopped mid-period, with two excitations: what hesa view draws of it.

    The first excitation only, its whole periods as loops, and a note for each of the other
    excitation and the cut tail (the recorder stopped mid-period).
    """
    import numpy as np
    from hesa_rig_pkg.core.bags import BagWriter, qos_profile, typestore
    from hesa_viewer_pkg.core import readback, views
    types = typestore().types
    Header, Time = types['std_msgs/msg/Header'], types['builtin_interfaces/msg/Time']
    bag = tmp_path / 'twin'
    rate, hz = 400.0, 2.0
    with BagWriter(bag) as writer:
        writer.add_topic('/hesa/twin/samples', 'hesa_msgs/msg/TwinSample',
                         [qos_profile('reliable', 'volatile', 1000)])
        for excitation, start_ns, periods in ((7, 10**9, 2.5), (8, 30 * 10**9, 1.0)):
            for k in range(int(periods * rate / hz)):
                t = k / rate
                t_ns = start_ns + int(round(t * 1e9))
                z = 0.01 * np.sin(2 * np.pi * hz * t)
                v = 0.01 * 2 * np.pi * hz * np.cos(2 * np.pi * hz * t)
                writer.write_message('/hesa/twin/samples', t_ns, types[
                    'hesa_msgs/msg/TwinSample'](
                        header=Header(stamp=Time(sec=t_ns // 10**9, nanosec=t_ns % 10**9),
                                      frame_id='twin'),
                        excitation_id=excitation, displacement_m=z, velocity_m_per_s=v,
                        force_n=2000.0 * v, electrical_power_w=1.0, mechanical_power_w=2.0,
                        pressure_difference_pa=0.0, motor_flow_m3_per_s=0.0, emf_v=0.0))
    rrd = tmp_path / 't.rrd'
    done = run_cli('view', str(bag), '--save', str(rrd))
    assert done.returncode == 0, done.stderr
    assert "the twin's excitation 7 (twin): 500 samples, 2 periods logged (loop points " \
        '201..201), 0 period figures' in done.stdout
    assert 'note: the bag holds 2 excitations; the first is shown' in done.stdout
    assert 'note: its last period was cut short and is not drawn as a loop' in done.stdout
    ent = readback.read_entities(rrd)
    strips = [s for p in readback.loop_entities(ent, 'twin') for s in readback.strips(ent, p)]
    assert len(strips) == 2 and all(s.shape == (201, 2) for s in strips)
    assert readback.scalars(ent, views.SERIES_FORCE + '/twin').size == 500
