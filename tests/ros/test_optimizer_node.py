"""The optimizer node over real DDS: services and actions checked against direct core calls."""

import json
import signal
import subprocess
import threading
import time

from action_msgs.msg import GoalStatus
from hesa_msgs.action import KFold as KFoldAction, Optimize as OptimizeAction
from hesa_msgs.msg import Design, DutyCycle, KFoldGoal, OptimizeGoal, Progress
from hesa_msgs.srv import EvaluateDesign, KFold, Optimize
from hesa_optimizer_pkg.core.kfold import kfold_learning
from hesa_optimizer_pkg.jobs import make_evaluator, run_optimize
from hesa_twin_pkg.core.catalogue import STUDY_DUTY_CYCLES
from hesa_twin_pkg.core.parameters import load_parameters
import numpy as np
from optimizer_goals import OPT, optimize_request, SMALL
import pytest
from rclpy.action import ActionClient
from ros_helpers import call, DISCOVERY_SETTLE_S, LATE_CALLBACK_MARKERS, stop_process, \
    wait_for_service


@pytest.fixture
def optimizer(node_processes, tmp_path):
    return node_processes.start('hesa_optimizer_pkg', 'optimizer_node', name='optimizer',
                                log_path=tmp_path / 'optimizer.log',
                                ros_args=['-p', 'memory_pool_dir:=%s' % (tmp_path / 'pools')])


@pytest.fixture
def twin(node_processes, tmp_path):
    return node_processes.start('hesa_twin_pkg', 'twin_node', name='twin',
                                log_path=tmp_path / 'twin.log')


def _direct_optimize(cycle='C2', method='hi_pso', **kw):
    kw = {**SMALL, **kw}
    return run_optimize(make_evaluator(load_parameters()), STUDY_DUTY_CYCLES[cycle], method,
                        kw['particles'], kw['iterations'], kw.get('budget', 0), kw['seed'])


def _design_values(d):
    return [d.bore_m, d.motor_displacement_m3, d.gear_ratio, d.torque_constant_nm_per_a]


@pytest.mark.parametrize('method', ['hi_pso', 'hi_pso_standard', 'hi_pso_improved', 'pso'])
def test_optimize_service_equals_the_core(optimizer, ros_node, method):
    client = wait_for_service(ros_node.node, Optimize, OPT + '/optimize')
    answer = call(ros_node.executor, client, optimize_request(method=method), 300)
    assert answer.error_code == Optimize.Response.SUCCESS, answer.message
    direct = _direct_optimize(method=method)
    r = answer.result
    assert _design_values(r.best_design) == pytest.approx(list(direct.best_values), rel=1e-12)
    assert r.best_evaluation.eta_r == pytest.approx(direct.best_objective, rel=1e-12)
    assert r.best_evaluation.feasible == direct.best_feasible
    assert r.evaluations == direct.n_evaluations
    assert list(r.best_eta_r_history) == pytest.approx(
        [h.best_objective for h in direct.history])
    assert r.method == method and r.duty_cycle.frequency_hz == 1.5


def test_kfold_service_equals_the_core(optimizer, ros_node, tmp_path):
    client = wait_for_service(ros_node.node, KFold, OPT + '/kfold')
    goal = KFoldGoal(cycles=['C2', 'C5', 'C6'], method='hi_pso', run_name='svc', **SMALL)
    answer = call(ros_node.executor, client, KFold.Request(goal=goal), 600)
    assert answer.error_code == KFold.Response.SUCCESS, answer.message
    k = answer.result
    cycles = {n: STUDY_DUTY_CYCLES[n] for n in ('C2', 'C5', 'C6')}
    direct = kfold_learning(make_evaluator(load_parameters()), tmp_path / 'direct.json',
                            cycles=cycles, seed=7, variant='study',
                            optimizer_options={'n_particles': 6, 'n_iterations': 4})
    assert list(k.cycle_names) == ['C2', 'C5', 'C6']
    np.testing.assert_allclose(np.reshape(k.cross_test_eta_r, (3, 3)),
                               direct.cross_test.to_numpy(), rtol=1e-12)
    np.testing.assert_allclose(np.reshape(k.cross_test_c_pk_ns_per_m, (3, 3)),
                               direct.cross_test_c_pk.to_numpy(), rtol=1e-12)
    assert list(k.testing_mean_eta_r) == pytest.approx(
        list(direct.statistics['testing_mean_eta_r']), rel=1e-12)
    assert k.cycle_names[k.chosen_group] == direct.choice.group
    assert k.choice_rule == direct.choice.rule
    with open(k.memory_pool_path) as f:
        pool = json.load(f)  # readable without the project
    assert pool['complete'] and [g['group'] for g in pool['groups']] == ['C2', 'C5', 'C6']


class ActionRunner:
    """Send an action goal from the test node and collect feedback and progress."""

    def __init__(self, ros_node, action_type, name):
        self.ros = ros_node
        self.client = ActionClient(ros_node.node, action_type, name)
        assert self.client.wait_for_server(timeout_sec=120.0)
        time.sleep(DISCOVERY_SETTLE_S)
        self.feedback = []
        self.progress = []
        ros_node.node.create_subscription(Progress, OPT + '/progress', self.progress.append, 100)

    def send(self, goal):
        future = self.client.send_goal_async(goal, feedback_callback=self.feedback.append)
        self.spin_until(future.done, 30.0)
        handle = future.result()
        assert handle.accepted
        return handle

    def spin_until(self, predicate, timeout_s):
        deadline = time.monotonic() + timeout_s
        while not predicate():
            assert time.monotonic() < deadline, 'timed out'
            self.ros.executor.spin_once(timeout_sec=0.05)


def test_optimize_action_gives_feedback_progress_and_the_core_result(optimizer, ros_node):
    runner = ActionRunner(ros_node, OptimizeAction, OPT + '/optimize_action')
    time.sleep(0.5)  # progress subscription matched
    goal = OptimizeGoal(duty_cycle=DutyCycle(name='C3'), method='hi_pso', particles=6,
                        iterations=8, seed=3)
    handle = runner.send(OptimizeAction.Goal(goal=goal))
    result = handle.get_result_async()
    runner.spin_until(result.done, 300.0)
    assert result.result().status == GoalStatus.STATUS_SUCCEEDED
    r = result.result().result
    assert r.error_code == OptimizeAction.Result.SUCCESS, r.message
    direct = _direct_optimize('C3', particles=6, iterations=8, seed=3)
    assert r.result.best_evaluation.eta_r == pytest.approx(direct.best_objective, rel=1e-12)
    iterations = [f.feedback.progress.iteration for f in runner.feedback]
    assert iterations and iterations == sorted(iterations)
    assert runner.feedback[-1].feedback.progress.iterations == 8
    runner.spin_until(lambda: len(runner.progress) >= len(runner.feedback), 10.0)
    assert {p.job for p in runner.progress} == {'optimize'}
    assert max(p.best_eta_r for p in runner.progress) == pytest.approx(direct.best_objective)


def test_cancelling_a_kfold_action_stops_it_promptly(optimizer, ros_node, twin):
    runner = ActionRunner(ros_node, KFoldAction, OPT + '/kfold_action')
    goal = KFoldGoal(method='hi_pso_improved', particles=30, iterations=2000, seed=1,
                     run_name='cancel')
    handle = runner.send(KFoldAction.Goal(goal=goal))
    result = handle.get_result_async()
    runner.spin_until(lambda: len(runner.feedback) >= 3, 120.0)

    # While the k-fold runs: the twin answers, and the optimizer serves another job.
    evaluate = wait_for_service(ros_node.node, EvaluateDesign, '/hesa/twin/evaluate_design')
    answer = call(ros_node.executor, evaluate,
                  EvaluateDesign.Request(duty_cycle=DutyCycle(name='C1')), 60)
    assert answer.error_code == EvaluateDesign.Response.SUCCESS
    optimize = wait_for_service(ros_node.node, Optimize, OPT + '/optimize')
    other = call(ros_node.executor, optimize, optimize_request(), 120)
    assert other.error_code == Optimize.Response.SUCCESS, other.message
    assert not result.done()

    cancel = handle.cancel_goal_async()
    started = time.monotonic()
    runner.spin_until(result.done, 30.0)
    assert time.monotonic() - started < 10.0
    assert cancel.done()
    assert result.result().status == GoalStatus.STATUS_CANCELED
    assert result.result().result.error_code == KFoldAction.Result.CANCELLED
    assert 'cancelled' in result.result().result.message


def test_a_stop_mid_kfold_answers_cancelled_with_the_reason_and_keeps_finished_groups(
        node_processes, ros_node, tmp_path):
    """SIGTERM mid-job: each client gets an answer, the node exits 0 at once, the pool stays."""
    log = tmp_path / 'optimizer.log'
    optimizer = node_processes.start('hesa_optimizer_pkg', 'optimizer_node', name='optimizer',
                                     log_path=log, ros_args=[
                                         '-p', 'memory_pool_dir:=%s' % (tmp_path / 'pools')])
    runner = ActionRunner(ros_node, KFoldAction, OPT + '/kfold_action')
    goal = KFoldGoal(method='hi_pso_improved', particles=30, iterations=300, seed=1,
                     run_name='stopped')
    handle = runner.send(KFoldAction.Goal(goal=goal))
    result = handle.get_result_async()
    runner.spin_until(lambda: runner.feedback and runner.feedback[-1].feedback.progress.group
                      >= 3, 180.0)  # groups 1 and 2 are in the pool
    optimize = wait_for_service(ros_node.node, Optimize, OPT + '/optimize')
    service = optimize.call_async(optimize_request(method='pso', particles=300,
                                                   iterations=1000))
    runner.spin_until(lambda: any(p.job == 'optimize' for p in runner.progress), 60.0)

    stopped = {}
    stopper = threading.Thread(target=lambda: stopped.update(
        code=stop_process(optimizer, sig=signal.SIGTERM, grace_s=10.0)))
    started = time.monotonic()
    stopper.start()
    runner.spin_until(lambda: result.done() and service.done() and not stopper.is_alive(),
                      15.0)
    assert stopped['code'] == 0 and time.monotonic() - started < 10.0
    answer = result.result()
    # the client did not cancel: the goal is aborted, with the code and the reason
    assert answer.status == GoalStatus.STATUS_ABORTED
    assert answer.result.error_code == KFoldAction.Result.CANCELLED
    assert 'shutting down' in answer.result.message
    assert 'finished groups are kept in' in answer.result.message
    # the service job running beside it is answered too
    assert service.result().error_code == Optimize.Response.CANCELLED
    assert 'shutting down' in service.result().message
    pool = json.loads((tmp_path / 'pools' / 'stopped.json').read_text())
    assert not pool['complete'] and len(pool['groups']) >= 2
    text = log.read_text()
    assert '[hesa.optimizer]: shutting down (SIGTERM)' in text, text
    for bad in (*LATE_CALLBACK_MARKERS, 'failed'):
        assert bad not in text, text


def test_two_clients_at_once_are_both_served(optimizer, ros_node):
    wait_for_service(ros_node.node, Optimize, OPT + '/optimize')
    cmd = ['hesa', 'optimize', '--service', '--json', '--method', 'hi_pso', '--particles', '6',
           '--iterations', '4', '--wait', '30']
    procs = [subprocess.Popen(cmd + ['--cycle', c, '--seed', '7'], stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True) for c in ('C2', 'C4')]
    outs = [p.communicate(timeout=300) for p in procs]
    for proc, (out, err), cycle in zip(procs, outs, ('C2', 'C4')):
        assert proc.returncode == 0, err
        answer = json.loads(out)
        direct = _direct_optimize(cycle)
        assert answer['result']['best_evaluation']['eta_r'] == pytest.approx(
            direct.best_objective, rel=1e-12)


def test_fixed_fields_reach_the_twin(optimizer, ros_node):
    client = wait_for_service(ros_node.node, Optimize, OPT + '/optimize')
    answer = call(ros_node.executor, client,
                  optimize_request(fixed=Design(external_resistance_ohm=35.0)), 120)
    assert answer.error_code == Optimize.Response.SUCCESS, answer.message
    assert answer.result.best_design.external_resistance_ohm == 35.0
    direct = run_optimize(make_evaluator(load_parameters(), {'external_resistance_ohm': 35.0}),
                          STUDY_DUTY_CYCLES['C2'], 'hi_pso', 6, 4, 0, 7)
    assert answer.result.best_evaluation.eta_r == pytest.approx(direct.best_objective, rel=1e-12)


def test_an_evaluate_call_is_answered_during_a_long_service_job(optimizer, twin, ros_node):
    kfold = wait_for_service(ros_node.node, KFold, OPT + '/kfold')
    evaluate = wait_for_service(ros_node.node, EvaluateDesign, '/hesa/twin/evaluate_design')
    optimize = wait_for_service(ros_node.node, Optimize, OPT + '/optimize')
    goal = KFoldGoal(cycles=['C1', 'C4', 'C5'], method='hi_pso_improved', particles=20,
                     iterations=300, seed=2, run_name='long')
    future = kfold.call_async(KFold.Request(goal=goal))
    time.sleep(1.0)
    done = threading.Event()
    answer = call(ros_node.executor, evaluate,
                  EvaluateDesign.Request(duty_cycle=DutyCycle(name='C2')), 60)
    assert answer.error_code == EvaluateDesign.Response.SUCCESS
    quick = call(ros_node.executor, optimize, optimize_request(), 120)
    assert quick.error_code == Optimize.Response.SUCCESS
    assert not future.done(), 'the k-fold job should still be running'
    done.set()
    deadline = time.monotonic() + 600
    while not future.done():
        assert time.monotonic() < deadline
        ros_node.executor.spin_once(timeout_sec=0.1)
    assert future.result().error_code == KFold.Response.SUCCESS


def test_a_run_name_with_other_settings_is_refused_with_the_reason(optimizer, ros_node):
    client = wait_for_service(ros_node.node, KFold, OPT + '/kfold')
    goal = KFoldGoal(cycles=['C5', 'C6'], method='hi_pso', run_name='shared', **SMALL)
    first = call(ros_node.executor, client, KFold.Request(goal=goal), 300)
    assert first.error_code == KFold.Response.SUCCESS, first.message
    goal.seed = 8  # same run name, other settings: resuming would mix two runs
    second = call(ros_node.executor, client, KFold.Request(goal=goal), 300)
    assert second.error_code == KFold.Response.INVALID_REQUEST
    assert 'seed' in second.message and 'shared.json' in second.message
