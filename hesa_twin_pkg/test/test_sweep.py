"""The exhaustive sweep command and its Parquet table."""

from hesa_twin_pkg.core.catalogue import learning_space_grid, STUDY_DUTY_CYCLES
from hesa_twin_pkg.core.design import DESIGN_FIELDS
from hesa_twin_pkg.core.sweep import optimum_table, robust_designs, run_sweep
from hesa_twin_pkg.sweep_cli import main
import numpy as np
import pandas as pd
import pytest


def test_run_sweep_writes_a_pandas_table(params, tmp_path):
    grid = learning_space_grid()[::211]
    out = tmp_path / 'sweep.parquet'
    df = run_sweep(params, ['C2', 'C5'], out, progress=False, designs=grid)
    back = pd.read_parquet(out)
    assert len(back) == len(df) == 2 * len(grid)
    for col in DESIGN_FIELDS + ('cycle', 'eta_r', 'eta_load', 'e_mech_j', 'e_ele_j', 'e_load_j',
                                'p_mech_mean_w', 'p_ele_mean_w', 'p_load_mean_w',
                                'c_pk_ns_per_m', 'c_eq_ns_per_m', 'peak_force_n', 'feasible',
                                'valid', 'reason', 'reason_name'):
        assert col in back.columns, col
    assert set(back['cycle']) == {'C2', 'C5'}
    assert back['valid'].dtype == bool
    assert np.isfinite(back.select_dtypes('number').to_numpy()).all()
    tab = optimum_table(df)
    assert list(tab['cycle']) == ['C2', 'C5']
    for _, row in tab.iterrows():
        sub = df[(df['cycle'] == row['cycle']) & df['feasible']]
        assert row['eta_r'] == sub['eta_r'].max()
        assert row['c_pk'] <= params.damping_bound_ns_per_m
    best_mean, best_worst, n_all = robust_designs(df)
    assert n_all > 0 and best_mean['mean_eta_r'].is_monotonic_decreasing
    assert best_worst['min_eta_r'].is_monotonic_decreasing
    # under eta_load the columns are named, sorted and computed by eta_load, not eta_r
    load_mean, load_worst, n_load = robust_designs(df, top=3, objective='eta_load')
    assert n_load == n_all and 'mean_eta_r' not in load_mean.columns
    feasible_on_all = df.groupby('design_id', observed=True)['feasible'].all()
    per_design = df[df['design_id'].isin(feasible_on_all[feasible_on_all].index)] \
        .groupby('design_id', observed=True)['eta_load']
    assert load_mean['mean_eta_load'].iloc[0] == per_design.mean().max()
    assert load_worst['min_eta_load'].iloc[0] == per_design.min().max()


def test_sweep_command_prints_the_tables(tmp_path, capsys):
    out = tmp_path / 's.parquet'
    assert main(['--cycles', 'C5', 'C6', '--output', str(out), '--stride', '307',
                 '--no-progress']) == 0
    text = capsys.readouterr().out
    assert 'feasible optimum' in text and 'best mean eta_r' in text
    assert 'best worst-case eta_r' in text and 'mm' in text and 'cc/rev' in text
    assert out.exists()
    assert list(STUDY_DUTY_CYCLES)[4] in text


def test_the_sweep_command_refuses_a_stride_or_top_below_its_range(tmp_path, capsys):
    """``--stride 0`` had run the full sweep (taken as 1), ``--top -3`` listed fewer designs."""
    for argv in (('--stride', '0'), ('--stride', '-5'), ('--top', '-3'), ('--stride', 'x')):
        with pytest.raises(SystemExit) as refused:
            main([*argv, '--output', str(tmp_path / 's.parquet'), '--no-progress'])
        assert refused.value.code == 2, argv
        assert argv[0] in capsys.readouterr().err, argv
    assert list(tmp_path.iterdir()) == []
    # an --output not named .parquet had got Parquet bytes under a .csv name
    with pytest.raises(SystemExit) as refused:
        main(['--output', str(tmp_path / 's.csv'), '--stride', '997', '--no-progress'])
    assert refused.value.code == 2 and 'ends in .parquet' in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_the_twin_code_digest_covers_the_model_and_not_the_command_lines():
    """A command-line or file-handling edit must not invalidate every cached sweep and pool."""
    from hesa_twin_pkg.core import revision, sweep
    names = [f.name for f in revision.fingerprinted_files()]
    for model in ('kernel.py', 'model.py', 'physics.py', 'batch.py', 'parameters.py',
                  'catalogue.py', 'design.py', 'validity.py', 'sweep.py'):
        assert model in names, model
    assert 'paths.py' not in names and 'revision.py' not in names
    assert not hasattr(sweep, 'main') and not hasattr(sweep, 'argparse')


def test_sweep_records_fingerprint_preset_and_objective(tmp_path, monkeypatch, capsys):
    from hesa_twin_pkg.core.parameters import load_parameters
    from hesa_twin_pkg.core.sweep import default_output, read_fingerprint
    import pyarrow.parquet as pq
    monkeypatch.setenv('HESA_DATA_DIR', str(tmp_path / 'data'))
    gear = load_parameters(preset='gear-motor')
    assert main(['--preset', 'gear-motor', '--objective', 'eta_load', '--cycles', 'C5',
                 '--stride', '997', '--no-progress']) == 0
    text = capsys.readouterr().out
    assert 'max eta_load' in text and 'gear-motor' in text
    path = default_output(gear, ['C5'], 997)
    assert path.parent == tmp_path / 'data' / 'sweeps'
    assert path.name.startswith(gear.fingerprint() + '-')
    assert path.name.endswith('-stride997.parquet')
    assert path.exists() and read_fingerprint(path) == gear.fingerprint()
    meta = pq.read_schema(path).metadata
    assert meta[b'hesa.preset'] == b'gear-motor' and meta[b'hesa.objective'] == b'eta_load'
    # --params takes a ROS parameter file (its twin section), like hesa launch
    ros = tmp_path / 'p.yaml'
    ros.write_text('/hesa/twin:\n  ros__parameters:\n    external_resistance_ohm: 30.0\n')
    out = tmp_path / 'o.parquet'
    assert main(['--params', str(ros), '--cycles', 'C6', '--stride', '997', '--no-progress',
                 '--output', str(out)]) == 0
    assert read_fingerprint(out) == load_parameters(ros).fingerprint()
    assert not list(tmp_path.glob('*.tmp'))


def test_a_sweep_of_fewer_cycles_keeps_its_own_name(tmp_path, monkeypatch, capsys):
    """
    `hesa sweep --cycles C2` had written over the six-cycle sweep of the same parameters.

    The default name was the parameters' fingerprint alone, which the landscape suite and
    k-fold's robust optimum read as the sweep of all six cycles.
    """
    from hesa_twin_pkg.core.parameters import load_parameters
    from hesa_twin_pkg.core.paths import sweep_file
    monkeypatch.setenv('HESA_DATA_DIR', str(tmp_path))
    fp = load_parameters().fingerprint()
    assert main(['--stride', '997', '--no-progress']) == 0
    full = tmp_path / 'sweeps' / ('%s-stride997.parquet' % fp)
    assert sorted(pd.read_parquet(full)['cycle'].astype(str).unique()) == list(STUDY_DUTY_CYCLES)
    before = full.read_bytes()
    assert main(['--cycles', 'C3', 'C1', '--stride', '997', '--no-progress']) == 0
    assert full.read_bytes() == before
    (part,) = set((tmp_path / 'sweeps').iterdir()) - {full}
    assert sorted(pd.read_parquet(part)['cycle'].astype(str).unique()) == ['C1', 'C3']
    capsys.readouterr()
    # one name per set of cycles, whatever their order; the six in any order are the full one
    assert part == sweep_file(fp, ['C1', 'C3'], 997) == sweep_file(fp, ['C3', 'C1'], 997)
    assert sweep_file(fp, list(STUDY_DUTY_CYCLES)[::-1]) == sweep_file(fp) == \
        tmp_path / 'sweeps' / ('%s.parquet' % fp)
    # other amplitudes under study names are other cycles
    moved = dict(STUDY_DUTY_CYCLES, C1=STUDY_DUTY_CYCLES['C2'])
    assert sweep_file(fp, moved) != sweep_file(fp)


def test_a_sweep_on_other_duty_cycles_from_the_command_line(tmp_path, monkeypatch, capsys):
    """
    --duty-cycle AMPLITUDE_MM FREQUENCY_HZ sweeps cycles other than C1..C6.

    The issue's twin variants include other duty cycles; hesa sweep took the six study
    cycles only, so such a variant could not be made from the command line for the
    benchmark's --sweep.
    """
    from hesa_twin_pkg.core.catalogue import DutyCycle
    from hesa_twin_pkg.core.parameters import load_parameters
    from hesa_twin_pkg.core.paths import sweep_file
    monkeypatch.setenv('HESA_DATA_DIR', str(tmp_path))
    params = load_parameters()
    assert main(['--duty-cycle', '30', '1', '--duty-cycle', '12.5', '2.5', '--cycles', 'C2',
                 '--stride', '997', '--no-progress']) == 0
    assert '30mm-1Hz' in capsys.readouterr().out
    cycles = {'C2': STUDY_DUTY_CYCLES['C2'], '30mm-1Hz': DutyCycle(0.030, 1.0),
              '12.5mm-2.5Hz': DutyCycle(0.0125, 2.5)}
    path = sweep_file(params.fingerprint(), cycles, 997)
    got = pd.read_parquet(path)
    want = run_sweep(params, cycles, None, progress=False, designs=learning_space_grid()[::997])
    assert list(got['cycle'].cat.categories) == list(cycles)
    assert np.array_equal(got['amplitude_m'].to_numpy(), want['amplitude_m'].to_numpy())
    assert np.array_equal(got['eta_r'].to_numpy(), want['eta_r'].to_numpy())
    # without --cycles, only the cycles given
    assert main(['--duty-cycle', '30', '1', '--stride', '997', '--no-progress']) == 0
    only = sweep_file(params.fingerprint(), {'30mm-1Hz': DutyCycle(0.030, 1.0)}, 997)
    assert list(pd.read_parquet(only)['cycle'].cat.categories) == ['30mm-1Hz']
    # a cycle the twin cannot run is a usage error, before anything is swept
    files = sorted(tmp_path.rglob('*'))
    for bad, said in ((['0', '1'], 'the amplitude must be a finite number > 0 mm'),
                      (['nan', '1'], 'the amplitude must be'),
                      (['30', '0'], 'frequency_hz must be finite and > 0'),
                      (['30', 'inf'], 'frequency_hz must be finite and > 0')):
        with pytest.raises(SystemExit) as refused:
            main(['--duty-cycle', *bad, '--stride', '997', '--no-progress'])
        assert refused.value.code == 2 and said in capsys.readouterr().err, bad
    assert sorted(tmp_path.rglob('*')) == files
