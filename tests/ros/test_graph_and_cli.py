"""The graph as users start it (hesa launch, parameter files) and the CLI against it."""

import json
import os
import signal
import subprocess
import time

from hesa_bringup.graph import GRAPH_NODES
from hesa_msgs.srv import EvaluateDesign, Optimize
from hesa_optimizer_pkg.core.kfold import kfold_learning
from hesa_optimizer_pkg.jobs import make_evaluator
from hesa_twin_pkg.core.batch import evaluate
from hesa_twin_pkg.core.catalogue import STUDY_DUTY_CYCLES
from hesa_twin_pkg.core.design import design_row
from hesa_twin_pkg.core.parameters import load_parameters
import pytest
from ros_helpers import run_cli, start_process, stop_process, wait_for_service


@pytest.fixture
def graph(tmp_path, ros_node):
    """
    Start the whole graph the way users start it, from a parameter file.

    Its data folder is the test's (``tmp_path / 'data'``), not the user's: the optimizer
    reads cached sweeps from there.
    """
    params = tmp_path / 'graph.yaml'
    params.write_text(
        '/hesa/twin:\n'
        '  ros__parameters:\n'
        '    external_resistance_ohm: 30.0\n'
        '    sample_rate_hz: 50.0\n'
        '/hesa/optimizer:\n'
        '  ros__parameters:\n'
        '    memory_pool_dir: %s\n' % (tmp_path / 'pools'))
    proc = start_process(['hesa', 'launch', '--params-file', str(params)],
                         tmp_path / 'launch.log',
                         env=dict(os.environ, HESA_DATA_DIR=str(tmp_path / 'data')))
    wait_for_service(ros_node.node, EvaluateDesign, '/hesa/twin/evaluate_design')
    wait_for_service(ros_node.node, Optimize, '/hesa/optimizer/optimize')
    yield proc
    stop_process(proc)


def test_launch_loads_the_parameter_file_and_stops_cleanly_on_ctrl_c(graph, tmp_path):
    done = run_cli('evaluate', '--cycle', 'C2', '--json')
    assert done.returncode == 0, done.stderr
    params = load_parameters(external_resistance_ohm=30.0)
    direct = evaluate(params, design_row(params)[None, :], [STUDY_DUTY_CYCLES['C2']])
    assert json.loads(done.stdout)['evaluation']['eta_r'] == pytest.approx(
        float(direct.eta_r[0, 0]), rel=1e-12)
    got = run_cli('param', 'get', 'twin', 'sample_rate_hz')
    assert got.returncode == 0 and got.stdout.strip() == '50.0'

    started = time.monotonic()
    graph.send_signal(signal.SIGINT)
    code = graph.wait(timeout=30)
    log = (tmp_path / 'launch.log').read_text()
    assert code == 0, log[-3000:]     # the launcher names a node that did not stop cleanly
    assert time.monotonic() - started < 30
    assert all('[%s]' % name in log for _, _, name in GRAPH_NODES)
    assert log.count('shutting down') == len(GRAPH_NODES)  # every node stopped cleanly


def test_parameters_out_of_range_are_refused_at_run_time_with_a_reason(graph):
    refused = run_cli('param', 'set', 'twin', 'motor_mechanical_efficiency', '1.5')
    assert refused.returncode == 3
    assert 'motor_mechanical_efficiency' in refused.stderr
    refused = run_cli('param', 'set', 'twin', 'sample_rate_hz', '-5.0')
    assert refused.returncode == 3 and 'refused' in refused.stderr
    refused = run_cli('param', 'set', 'optimizer', 'max_concurrent_jobs', '99')
    assert refused.returncode == 3
    # an integer written as a whole float is sent as an integer; a fraction is refused
    accepted = run_cli('param', 'set', 'optimizer', 'max_concurrent_jobs', '2.0')
    assert accepted.returncode == 0, accepted.stderr
    got = run_cli('param', 'get', 'optimizer', 'max_concurrent_jobs')
    assert got.returncode == 0 and got.stdout.strip() == '2'
    refused = run_cli('param', 'set', 'optimizer', 'max_concurrent_jobs', '2.5')
    assert refused.returncode == 3 and 'refused' in refused.stderr
    # a double given as YAML's int or in plain scientific notation (a string to YAML 1.1)
    accepted = run_cli('param', 'set', 'twin', 'energy_balance_tolerance', '2e-4')
    assert accepted.returncode == 0, accepted.stderr
    got = run_cli('param', 'get', 'twin', 'energy_balance_tolerance')
    assert got.returncode == 0 and float(got.stdout) == 2e-4
    refused = run_cli('param', 'set', 'twin', 'energy_balance_tolerance', '0')
    assert refused.returncode == 3 and 'energy_balance_tolerance' in refused.stderr
    refused = run_cli('param', 'set', 'twin', 'energy_balance_tolerance', 'tight')
    assert refused.returncode == 3 and 'refused' in refused.stderr
    for action in (('get',), ('set', '1.0')):   # an undeclared name (was an IndexError)
        refused = run_cli('param', action[0], 'twin', 'no_such_parameter', *action[1:])
        assert refused.returncode == 3, refused.stderr
        assert "/hesa/twin has no parameter 'no_such_parameter'" in refused.stderr
    accepted = run_cli('param', 'set', 'twin', 'external_resistance_ohm', '25')
    assert accepted.returncode == 0, accepted.stderr
    done = run_cli('evaluate', '--cycle', 'C3', '--json')
    params = load_parameters(external_resistance_ohm=25.0)
    direct = evaluate(params, design_row(params)[None, :], [STUDY_DUTY_CYCLES['C3']])
    assert json.loads(done.stdout)['evaluation']['eta_r'] == pytest.approx(
        float(direct.eta_r[0, 0]), rel=1e-12)
    listed = run_cli('param', 'list', 'twin')
    assert 'external_resistance_ohm' in listed.stdout and 'sample_rate_hz' in listed.stdout


def test_cli_optimize_kfold_excite_and_echo(graph, tmp_path, monkeypatch):
    # a sweep of the graph's twin on exactly the k-fold's cycles, in the graph's data folder:
    # hesa kfold prints its robust optimum beside the choice (issue 12, item 6)
    from hesa_optimizer_pkg.core.kfold import robust_from_sweep
    from hesa_optimizer_pkg.core.twin import run_sweep, sweep_path
    from hesa_twin_pkg.core.catalogue import learning_space_grid
    monkeypatch.setenv('HESA_DATA_DIR', str(tmp_path / 'data'))
    twin = load_parameters(external_resistance_ohm=30.0)
    run_sweep(twin, ['C6', 'C5'], sweep_path(twin, ['C6', 'C5']), progress=False,
              designs=learning_space_grid()[::97])
    robust = robust_from_sweep(twin, ['C5', 'C6'])
    assert robust['n_feasible_on_all'] > 0
    done = run_cli('optimize', '--cycle', 'C5', '--method', 'hi_pso', '--particles', '6',
                   '--iterations', '3', '--seed', '1')
    assert done.returncode == 0, done.stderr
    assert 'best design: D' in done.stdout and 'eta_r' in done.stdout
    done = run_cli('kfold', '--cycles', 'C5', 'C6', '--method', 'hi_pso', '--particles', '6',
                   '--iterations', '3', '--json')
    assert done.returncode == 0, done.stderr
    answer = json.loads(done.stdout)
    assert answer['result']['cycle_names'] == ['C5', 'C6']
    # the optimizer optimizes the running twin: its parameter file sets R_ex 30 Ohm
    params = load_parameters(external_resistance_ohm=30.0)
    assert answer['result']['parameters_fingerprint'] == params.fingerprint()
    direct = kfold_learning(make_evaluator(params), tmp_path / 'direct.json',
                            cycles={n: STUDY_DUTY_CYCLES[n] for n in ('C5', 'C6')}, seed=0,
                            variant='study',
                            optimizer_options={'n_particles': 6, 'n_iterations': 3})
    assert answer['result']['cross_test_eta_r'] == pytest.approx(
        list(direct.cross_test.to_numpy().ravel()), rel=1e-12)
    assert answer['result']['cycle_names'][answer['result']['chosen_group']] == \
        direct.choice.group
    rrd = tmp_path / 'kfold.rrd'
    human = run_cli('kfold', '--cycles', 'C5', 'C6', '--method', 'hi_pso', '--particles', '6',
                    '--iterations', '3', '--rerun', str(rrd))  # same goal: resumes the run
    assert 'chosen global design' in human.stdout and 'k-fold cross test' in human.stdout
    best = robust['best_mean']
    assert 'robust optimum from the sweep (%d designs feasible on all cycles), by eta_r:' % (
        robust['n_feasible_on_all']) in human.stdout
    assert '  best mean        D %.0f mm  D_m %.1f cc/rev  n_g %.1f  k_t %.3f N m/A  mean eta_r ' \
        '%.4f' % (best['D'], best['D_m'], best['n_g'], best['k_t'], best['mean']) in human.stdout
    # --rerun: the same result in a recording (cross-test values, the chosen row)
    from hesa_viewer_pkg.core import readback, views
    ent = readback.read_entities(rrd)
    chosen = direct.choice.group
    assert ent[views.KFOLD_MATRIX + '/chosen']['LineStrips2D:labels'][0] == [
        'chosen: learned on %s' % chosen]
    labels = ent[views.KFOLD_MATRIX + '/values']['Points2D:labels'][0]
    assert labels[0].split()[0] == '%.3f' % direct.cross_test.to_numpy()[0, 0]

    echo = subprocess.Popen(['hesa', 'echo', '/hesa/twin/samples', '--count', '5', '--json',
                             '--timeout', '60'], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    time.sleep(2.0)
    excite = run_cli('excite', '--cycle', 'C6', '--periods', '2', '--real-time-factor', '1')
    assert excite.returncode == 0, excite.stderr
    out, err = echo.communicate(timeout=90)
    assert echo.returncode == 0, err
    samples = [json.loads(line) for line in out.splitlines()]
    assert len(samples) == 5 and all('force_n' in s for s in samples)
    # without --json: YAML documents ending in '---', as ros2 topic echo (was the Python repr)
    import yaml
    shown = run_cli('echo', '/hesa/twin/efficiency', '--count', '1', '--timeout', '30')
    assert shown.returncode == 0, shown.stderr
    assert shown.stdout.rstrip().endswith('---')
    (period,) = [d for d in yaml.safe_load_all(shown.stdout) if d]
    assert period['duty_cycle']['name'] == 'C6' and 0 < period['evaluation']['eta_r'] < 1, period
    unknown = run_cli('echo', '/hesa/nothing')
    assert unknown.returncode == 3 and '/hesa/twin/samples' in unknown.stderr


def test_sigterm_on_hesa_kfold_cancels_its_job_on_the_node(graph, ros_node, tmp_path):
    """A client stopped by SIGTERM (``timeout``, a process manager) cancels, as Ctrl-C does."""
    from hesa_msgs.msg import Progress
    from hesa_twin_pkg.topics import EVENTS_QOS
    seen = []
    ros_node.node.create_subscription(Progress, '/hesa/optimizer/progress',
                                      seen.append, EVENTS_QOS)
    log = tmp_path / 'kfold.log'
    # three groups of 100 particles x 1,000 iterations: about 30 s here when left to finish
    proc = start_process(['hesa', 'kfold', '--cycles', 'C1', 'C2', 'C3', '--particles', '100',
                          '--iterations', '1000', '--run-name', 'sigterm', '--no-progress'],
                         log)
    try:
        deadline = time.monotonic() + 60.0
        while not seen:
            assert proc.poll() is None and time.monotonic() < deadline, log.read_text()
            ros_node.spin_once(0.1)
        started = time.monotonic()
        proc.send_signal(signal.SIGTERM)
        code = proc.wait(timeout=60)
    finally:
        stop_process(proc)
    text = log.read_text()
    assert code == 4, text              # EXIT_CANCELLED: the node answered the cancel
    assert 'cancel' in text.lower() and 'Traceback' not in text, text
    assert time.monotonic() - started < 20.0
    # the node is free again: a job of the same kind runs at once
    done = run_cli('kfold', '--cycles', 'C1', 'C2', '--particles', '4', '--iterations', '2',
                   '--run-name', 'after', '--no-progress', timeout_s=120)
    assert done.returncode == 0, done.stderr
