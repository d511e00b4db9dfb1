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
