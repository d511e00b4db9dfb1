"""The hesa command line without a graph: help, pass-through commands."""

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


def test_sweep_through_the_cli_writes_a_table(tmp_path):
    out = tmp_path / 'sweep.parquet'
    done = run_cli('sweep', '--cycles', 'C6', '--stride', '997', '--output', str(out),
                   '--no-progress', timeout_s=300)
    assert done.returncode == 0, done.stderr
    import pandas as pd
    table = pd.read_parquet(out)
    assert len(table) == len(range(0, 82620, 997))
    assert set(table['cycle']) == {'C6'}
    assert table['eta_r'].notna().all()
    assert 'C6' in done.stdout


def test_bad_arguments_exit_non_zero():
    assert run_cli('evaluate', '--bore-mm', 'wide').returncode == 2
    assert run_cli('no-such-command').returncode == 2
