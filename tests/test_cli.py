"""The hesa command line without a graph: help, pass-through commands."""

import json
import os
from pathlib import Path
import stat

from ros_helpers import run_cli

COMMANDS = ('evaluate', 'excite', 'stop-excitation', 'optimize', 'kfold', 'echo', 'param',
            'launch', 'demo', 'sweep', 'reproduce')


def test_help_lists_every_command():
    done = run_cli('--help')
    assert done.returncode == 0
    for command in COMMANDS:
        assert command in done.stdout
    for command in COMMANDS:
        assert run_cli(command, '--help').returncode == 0, command


def test_commands_a_test_starts_write_to_the_sessions_data_folder_not_the_users():
    """tests/conftest.py gives the session its own HESA_DATA_DIR; child processes inherit it."""
    data = Path(os.environ['HESA_DATA_DIR'])
    assert data.name.startswith('hesa-test-data-')
    done = run_cli('sweep', '--cycles', 'C6', '--stride', '997', '--no-progress',
                   timeout_s=300)
    assert done.returncode == 0, done.stderr
    written = Path(done.stdout.split(' -> ')[1].split()[0])
    assert written.parent == data / 'sweeps' and written.exists()


def test_sweep_through_the_cli_writes_a_table(tmp_path):
    out = tmp_path / 'sweep.parquet'
    rrd = tmp_path / 'sweep.rrd'
    done = run_cli('sweep', '--cycles', 'C6', '--stride', '997', '--output', str(out),
                   '--no-progress', '--rerun', str(rrd), timeout_s=300)
    assert done.returncode == 0, done.stderr
    # --rerun: the optimum table and the design-space map in a recording that reads back
    from hesa_viewer_pkg.core import readback, views
    ent = readback.read_entities(rrd)
    optima = ent[views.DESIGN_SPACE + '/optima']['TextDocument:text'][0][0]
    assert optima.startswith('# Sweep: feasible optimum per cycle') and '| C6 |' in optima
    assert any(path.startswith(views.DESIGN_MAP) for path in ent)
    rrd.unlink()
    import pandas as pd
    table = pd.read_parquet(out)
    assert len(table) == len(range(0, 82620, 997))
    assert set(table['cycle']) == {'C6'}
    assert table['eta_r'].notna().all()
    assert 'C6' in done.stdout
    mask = os.umask(0)
    os.umask(mask)
    assert stat.S_IMODE(os.stat(out).st_mode) == 0o666 & ~mask  # a table others can read
    assert os.listdir(tmp_path) == ['sweep.parquet']


def test_bad_arguments_exit_non_zero():
    assert run_cli('evaluate', '--bore-mm', 'wide').returncode == 2
    assert run_cli('no-such-command').returncode == 2


def test_a_missing_or_refused_parameter_file_is_one_line_and_exit_3(tmp_path):
    """Each command that loads twin parameters answers a bad file with its reason, no trace."""
    missing = tmp_path / 'missing.yaml'
    refused = tmp_path / 'refused.yaml'
    refused.write_text('rated_pressure_pa: 100000.0\n')  # below the initial pressure
    out = tmp_path / 'out'
    cases = [
        (('sweep', '--params', str(missing), '--stride', '997', '--no-progress',
          '--output', str(out / 'sweep.parquet')), 'missing.yaml'),
        (('sweep', '--params', str(refused), '--stride', '997', '--no-progress',
          '--output', str(out / 'sweep.parquet')), 'rated_pressure_pa'),
        (('reproduce', '--params', str(refused), '--output', str(out / 'r.json')),
         'rated_pressure_pa'),
        (('report', '--params', str(refused), '--output', str(out / 'report')),
         'rated_pressure_pa'),
        (('launch', '--params-file', str(missing)), 'missing.yaml'),
    ]
    for argv, reason in cases:
        done = run_cli(*argv, timeout_s=120)
        assert done.returncode == 3, (argv, done.stderr)
        assert 'Traceback' not in done.stderr, argv
        assert done.stderr.strip().splitlines()[-1].startswith('hesa %s: ' % argv[0]), argv
        assert reason in done.stderr, argv
    assert not out.exists()  # nothing written for a refused request


def test_an_output_that_names_a_folder_is_refused_before_the_work(tmp_path):
    """sweep, reproduce and calibrate check --output (and --pool) first, and leave nothing."""
    folder = tmp_path / 'a_folder'
    folder.mkdir()
    bag = Path(__file__).resolve().parents[1] / 'bags' / 'prototype_10mm_1hz'
    cases = [
        ('sweep', '--output', str(folder), '--stride', '997', '--no-progress'),
        ('reproduce', '--output', str(folder)),
        ('reproduce', '--pool', str(folder), '--output', str(tmp_path / 'r.json')),
        ('calibrate', str(bag), '--fit', 'polytropic_index', '--output', str(folder)),
        ('sweep', '--output', str(tmp_path / 'file.txt' / 'x.parquet'), '--stride', '997'),
    ]
    (tmp_path / 'file.txt').write_text('not a folder\n')
    for argv in cases:
        done = run_cli(*argv, timeout_s=120)
        assert done.returncode == 3, (argv, done.stderr)
        assert 'Traceback' not in done.stderr, argv
        assert 'folder' in done.stderr.splitlines()[-1], argv
    assert sorted(os.listdir(tmp_path)) == ['a_folder', 'file.txt']
    assert os.listdir(folder) == []


def test_view_saves_only_what_it_logged(tmp_path):
    """`hesa view --save`: refused inputs leave no recording (an earlier file untouched)."""
    from hesa_viewer_pkg.core import readback
    bag = Path(__file__).resolve().parents[1] / 'bags' / 'prototype_10mm_1hz'
    earlier = tmp_path / 'earlier.rrd'
    earlier.write_bytes(b'an earlier recording')
    missing = tmp_path / 'no_such_bag'
    for argv in (('view', '--save', str(earlier), str(missing)),
                 ('view', '--save', str(tmp_path / 'new.rrd'),
                  '--params', str(tmp_path / 'missing.yaml'), str(bag))):
        done = run_cli(*argv, timeout_s=120)
        assert done.returncode == 3, (argv, done.stderr)
        assert 'Traceback' not in done.stderr and 'saved' not in done.stdout, argv
    assert sorted(os.listdir(tmp_path)) == ['earlier.rrd']
    assert earlier.read_bytes() == b'an earlier recording'
    # one bag refused among good ones: the good one is saved, the exit code says one failed
    done = run_cli('view', '--save', str(tmp_path / 'one.rrd'), str(bag), str(missing),
                   timeout_s=120)
    assert done.returncode == 3, done.stderr
    assert 'no_such_bag' in done.stderr and 'saved' in done.stdout
    assert sorted(os.listdir(tmp_path)) == ['earlier.rrd', 'one.rrd']
    ent = readback.read_entities(tmp_path / 'one.rrd')
    assert len(readback.loop_entities(ent, 'rig')) > 0


def test_reproduce_refuses_bad_numbers_and_another_runs_pool_before_the_work(tmp_path, capsys):
    from hesa_optimizer_pkg.core.reproduce import main as reproduce_main
    import pytest
    for argv in (('--trials', '0'), ('--particles', '-1'), ('--kfold-budget', 'x'),
                 ('--cycle', 'C9')):
        with pytest.raises(SystemExit) as done:    # the verb's own parser, in this process
            reproduce_main([*argv, '--output', str(tmp_path / 'r.json')])
        assert done.value.code == 2, argv
        assert argv[0] in capsys.readouterr().err.splitlines()[-1], argv
    pool = tmp_path / 'pool.json'
    pool.write_text(json.dumps({'format': 'hesa-kfold-memory-pool', 'version': 1,
                                'run': {'seed': 99}, 'groups': [], 'complete': False,
                                'summary': None}))
    before = pool.read_bytes()
    done = run_cli('reproduce', '--pool', str(pool), '--output', str(tmp_path / 'r.json'),
                   '--skip-exhaustive', timeout_s=120)
    assert done.returncode == 3, done.stderr
    assert 'Traceback' not in done.stderr
    assert 'holds a run with other settings' in done.stderr.splitlines()[-1]
    assert pool.read_bytes() == before and os.listdir(tmp_path) == ['pool.json']


def test_view_replay_and_record_refuse_bad_numbers_before_anything_starts(tmp_path):
    bag = str(Path(__file__).resolve().parents[1] / 'bags' / 'prototype_10mm_1hz')
    for argv in (('--keep', '0'), ('--grpc-port', '70000'), ('--duration', 'nan'),
                 ('--keep', 'x')):
        done = run_cli('view', *argv, '--save', str(tmp_path / 'v.rrd'), bag)
        assert done.returncode == 2 and argv[0] in done.stderr, (argv, done.stderr)
    for rate in ('0', '-1', 'nan', '2000'):
        done = run_cli('replay', bag, '--rate', rate)
        assert done.returncode == 3, (rate, done.stderr)
        assert 'must be in (0, 1000]' in done.stderr and 'replaying' not in done.stderr, rate
    import pytest
    from hesa_bringup.cli import build_parser
    parser = build_parser()
    for argv in (('--clock-hz', 'nan'), ('--clock-hz', '1e9'), ('--delay', 'nan'),
                 ('--delay', '-1'), ('--wait-for-subscribers', 'inf')):
        with pytest.raises(SystemExit) as refused:   # the parser, in this process
            parser.parse_args(['replay', bag, *argv])
        assert refused.value.code == 2, argv
    for duration in ('nan', '-1'):   # NaN had recorded until Ctrl-C, like 0
        with pytest.raises(SystemExit) as refused:
            parser.parse_args(['record', '--output', str(tmp_path / 'b'), '--duration', duration])
        assert refused.value.code == 2, duration
    assert os.listdir(tmp_path) == []


def test_sweep_rerun_and_report_outputs_are_checked_before_the_work(tmp_path):
    a_file = tmp_path / 'a_file.txt'
    a_file.write_text('not a folder\n')
    table = tmp_path / 'sweep.parquet'
    for rerun, reason in ((tmp_path / 'missing' / 'x.rrd', 'does not exist'),
                          (tmp_path, 'it is a folder')):
        # the full sweep (no --stride) would take minutes: the refusal comes first
        done = run_cli('sweep', '--no-progress', '--output', str(table), '--rerun', str(rerun),
                       timeout_s=60)
        assert done.returncode == 3 and reason in done.stderr, done.stderr
    # k-fold's recording is checked before its job is sent (no graph runs here: the check
    # answers first)
    done = run_cli('kfold', '--rerun', str(tmp_path / 'missing' / 'k.rrd'), timeout_s=60)
    assert done.returncode == 3 and 'does not exist' in done.stderr, done.stderr
    done = run_cli('report', '--output', str(a_file), timeout_s=60)
    assert done.returncode == 3 and 'is a file' in done.stderr, done.stderr
    assert sorted(os.listdir(tmp_path)) == ['a_file.txt']


def test_numbers_a_message_cannot_hold_are_usage_errors():
    """A negative count or budget for a uint32 field was a SystemError traceback (exit 1)."""
    for argv in (('excite', '--periods', '-1'), ('optimize', '--budget', '-5'),
                 ('kfold', '--particles', '-1'), ('optimize', '--iterations', str(2**32)),
                 ('echo', '/hesa/twin/efficiency', '--count', '-1'),
                 ('evaluate', '--timeout', '-1'), ('demo', '--timeout', 'nan')):
        done = run_cli(*argv)
        assert done.returncode == 2, (argv, done.stderr)
        assert 'Traceback' not in done.stderr and argv[-2] in done.stderr, argv


def test_demo_refuses_a_bag_it_cannot_validate_and_a_bad_rate_before_the_work(tmp_path):
    """These failed only after the graph's k-fold study, one with a traceback (exit 1)."""
    import numpy as np
    from hesa_rig_pkg.core.recording import RigRecord, RunInfo, write_runs
    t = np.arange(0.0, 5.0, 0.001)
    still = np.zeros_like(t)
    write_runs(tmp_path / 'at_rest', [RigRecord(RunInfo(), t, still, still, still, still)])
    for argv, reason in ((('--bag', str(tmp_path / 'at_rest')), 'never changes'),
                         (('--replay-rate', '0'), '--replay-rate: rate 0.0 must be in')):
        done = run_cli('demo', *argv, '--save', str(tmp_path / 'demo.rrd'), timeout_s=60)
        assert done.returncode == 3, (argv, done.stderr)
        assert 'Traceback' not in done.stderr and reason in done.stderr, (argv, done.stderr)
        assert 'starting the HESA graph' not in done.stderr, argv
    assert sorted(os.listdir(tmp_path)) == ['at_rest']


def test_param_refuses_a_missing_name_or_value_before_asking_a_node():
    """No graph runs here: each answer comes at once, with its reason, never a traceback."""
    for args, reason in ((('get', 'twin'), 'give a parameter name'),
                         (('set', 'twin'), 'give a parameter name'),
                         (('set', 'twin', 'bore_m'), 'give a value'),
                         (('get', 'twin', 'bore_m', '3'), 'takes no value'),
                         (('list', 'twin', 'bore_m'), 'takes no parameter name'),
                         (('set', 'twin', 'bore_m', '[1,'), "'[1,' is not valid YAML: line 1"),
                         (('set', 'twin', 'bore_m', '{a: 1}'), "'{a: 1}' reads as a dict"),
                         (('set', 'twin', 'bore_m', 'null'), 'cannot be unset')):
        done = run_cli('param', *args, '--wait', '0', timeout_s=60)
        assert done.returncode == 3 and reason in done.stderr, (args, done.stderr)
        assert 'Traceback' not in done.stderr
    done = run_cli('param', '--wait', '-1', 'list', 'twin')
    assert done.returncode == 2 and '--wait' in done.stderr
