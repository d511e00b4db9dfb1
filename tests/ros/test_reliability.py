"""
Reliability of the graph over real DDS (issue 11), and one source of twin parameters (13).

Bounded excitations and requests, honest codes, goal-time rejections with their reasons.
"""

import time

from action_msgs.msg import GoalStatus
from hesa_bringup.client import GoalRejected, RosClient
from hesa_bringup.graph import node_command
from hesa_msgs.action import KFold as KFoldAction, Optimize as OptimizeAction
from hesa_msgs.msg import DutyCycle, KFoldGoal, OptimizeGoal, TwinEfficiency, TwinSample
from hesa_msgs.srv import EvaluateDesign, KFold, Optimize, RunExcitation
from hesa_optimizer_pkg.jobs import make_evaluator, run_optimize
from hesa_twin_pkg.core.catalogue import STUDY_DUTY_CYCLES
from hesa_twin_pkg.core.parameters import load_parameters
from hesa_twin_pkg.topics import EFFICIENCY_QOS, SAMPLES_QOS
from optimizer_goals import OPT
import pytest
from rclpy.action import ActionClient
from ros_helpers import call, DISCOVERY_SETTLE_S, LATE_CALLBACK_MARKERS, run_cli, \
    start_process, stop_process, wait_for_service
from std_srvs.srv import Trigger

TWIN = '/hesa/twin'
LOW = DutyCycle(amplitude_m=0.01, frequency_hz=1e-5)  # 12.5 million steps per period


@pytest.fixture(scope='module')
def graph(tmp_path_factory):
    """Start a twin publishing at 10 kHz and an optimizer with one job slot (per module)."""
    tmp = tmp_path_factory.mktemp('reliability')
    twin = start_process(node_command('hesa_twin_pkg', 'twin_node', 'twin', ros_args=[
        '-p', 'sample_rate_hz:=10000.0']), tmp / 'twin.log')
    optimizer = start_process(node_command(
        'hesa_optimizer_pkg', 'optimizer_node', 'optimizer', ros_args=[
            '-p', 'max_concurrent_jobs:=1', '-p', 'memory_pool_dir:=%s' % (tmp / 'pools')]),
        tmp / 'optimizer.log')
    yield twin, optimizer
    assert stop_process(twin) == 0 and stop_process(optimizer) == 0
    for log in ('twin.log', 'optimizer.log'):
        text = (tmp / log).read_text()
        for bad in LATE_CALLBACK_MARKERS:
            assert bad not in text, text


def _spin(ros_node, seconds):
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        ros_node.executor.spin_once(timeout_sec=0.02)


def _spin_until_quiet(ros_node, received, quiet_s, timeout_s):
    """Spin until `received` has not grown for `quiet_s`; fail after `timeout_s`."""
    deadline = time.monotonic() + timeout_s
    size, since = len(received), time.monotonic()
    while time.monotonic() - since < quiet_s:
        assert time.monotonic() < deadline, 'the stream never fell quiet'
        ros_node.executor.spin_once(timeout_sec=0.02)
        if len(received) != size:
            size, since = len(received), time.monotonic()


def _spin_until(ros_node, predicate, timeout_s):
    deadline = time.monotonic() + timeout_s
    while not predicate():
        assert time.monotonic() < deadline, 'timed out'
        ros_node.executor.spin_once(timeout_sec=0.02)


def test_flood_is_bounded_stop_is_prompt_and_a_new_excitation_publishes(graph, ros_node):
    samples, periods = [], []
    flood_reader = ros_node.node.create_subscription(TwinSample, TWIN + '/samples',
                                                     samples.append, SAMPLES_QOS)
    ros_node.node.create_subscription(TwinEfficiency, TWIN + '/efficiency', periods.append,
                                      EFFICIENCY_QOS)
    run = wait_for_service(ros_node.node, RunExcitation, TWIN + '/run_excitation', 180)
    stop = wait_for_service(ros_node.node, Trigger, TWIN + '/stop_excitation')
    for factor in (1e6, 1e8, float('nan'), -1.0, 0.001):
        bad = call(ros_node.executor, run, RunExcitation.Request(
            duty_cycle=DutyCycle(name='C2'), real_time_factor=factor))
        assert bad.error_code == RunExcitation.Response.INVALID_REQUEST, factor
        assert 'real_time_factor' in bad.message and '1000' in bad.message
    # 1000 samples per period of C6, 1000x real time: 10 million samples fall due a second
    flood = call(ros_node.executor, run, RunExcitation.Request(
        duty_cycle=DutyCycle(name='C6'), periods=0, real_time_factor=1000.0))
    assert flood.error_code == RunExcitation.Response.SUCCESS, flood.message
    assert flood.excitation_id > 0
    _spin_until(ros_node, lambda: len(samples) > 2000, 30.0)
    _spin(ros_node, 2.0)
    stopped = call(ros_node.executor, stop, Trigger.Request())
    assert stopped.success and 'skipped' in stopped.message
    published = int(stopped.message.split(':')[1].split()[0])
    # The publisher keeps 10 s of history for readers starved of CPU, so a loaded machine still
    # delivers the flood's queued samples after the stop. Nothing published after it means: the
    # stream falls quiet (a twin still publishing never would), having brought no more samples
    # than the stop reported published.
    _spin_until_quiet(ros_node, samples, quiet_s=2.0, timeout_s=90.0)
    count = len(samples)
    assert count <= published
    assert {s.excitation_id for s in samples} == {flood.excitation_id}
    assert {p.excitation_id for p in periods} == {flood.excitation_id}

    # A new excitation after the flood publishes, under its own id, exactly its periods. It is
    # read by a new reader: the flood's reader is reliable and in order, so on a slow machine
    # it may still be draining up to the 10 s of history the publisher keeps (tens of seconds
    # for a Python reader), and a new volatile reader starts with nothing of the flood.
    ros_node.node.destroy_subscription(flood_reader)
    fresh = []
    ros_node.node.create_subscription(TwinSample, TWIN + '/samples', fresh.append, SAMPLES_QOS)
    _spin_until(ros_node, lambda: ros_node.node.count_publishers(TWIN + '/samples') >= 1, 30.0)
    _spin(ros_node, DISCOVERY_SETTLE_S)   # the twin's writer matches the new reader too
    again = call(ros_node.executor, run, RunExcitation.Request(
        duty_cycle=DutyCycle(name='C5'), periods=2, real_time_factor=1.0))
    assert again.error_code == RunExcitation.Response.SUCCESS, again.message
    assert again.excitation_id != flood.excitation_id
    per_period = int(again.message.split(': ')[1].split()[0])
    # (a Python subscriber spinning once per message may lose some of 10,000 samples/s from
    # the keep-last 1000 queue; the efficiency topic is latest-state, depth 1, so a starved
    # reader may see only the last of the two periods, 0.2 s apart, but never a third)

    def indices():
        return [p.period_index for p in periods if p.excitation_id == again.excitation_id]
    _spin_until(ros_node, lambda: 1 in indices(), 30.0)
    _spin_until(ros_node, lambda: len(fresh) > 0, 30.0)
    _spin_until_quiet(ros_node, fresh, quiet_s=1.0, timeout_s=60.0)
    assert 0 < len(fresh) <= 2 * per_period
    assert {s.excitation_id for s in fresh} == {again.excitation_id}
    assert indices() in ([0, 1], [1])
    nothing = run_cli('stop-excitation')
    assert nothing.returncode == 3 and 'no excitation was running' in nothing.stderr


def test_oversized_requests_are_refused_at_once_naming_the_limit(graph, ros_node):
    evaluate = wait_for_service(ros_node.node, EvaluateDesign, TWIN + '/evaluate_design', 180)
    run = wait_for_service(ros_node.node, RunExcitation, TWIN + '/run_excitation')
    optimize = wait_for_service(ros_node.node, Optimize, OPT + '/optimize', 180)
    started = time.monotonic()
    for client, request in ((evaluate, EvaluateDesign.Request(duty_cycle=LOW)),
                            (run, RunExcitation.Request(duty_cycle=LOW)),
                            (optimize, Optimize.Request(goal=OptimizeGoal(duty_cycle=LOW)))):
        answer = call(ros_node.executor, client, request)
        assert answer.error_code == 1, answer.message
        assert 'max_grid_steps' in answer.message
    assert time.monotonic() - started < 10.0  # refused, not computed (58 s, 3.6 GB before)
    # 10 kHz publishing multiplies the grid: 0.01 Hz fits evaluate, not an excitation
    slow = DutyCycle(amplitude_m=0.01, frequency_hz=0.01)
    answer = call(ros_node.executor, run, RunExcitation.Request(duty_cycle=slow))
    assert answer.error_code == 1 and 'sample_rate_hz' in answer.message
    huge = OptimizeGoal(duty_cycle=DutyCycle(name='C2'), method='pso', particles=1000,
                        iterations=10000)
    answer = call(ros_node.executor, optimize, Optimize.Request(goal=huge))
    assert answer.error_code == 1 and 'max_job_evaluations' in answer.message
    negative = OptimizeGoal(duty_cycle=DutyCycle(name='C2'), seed=-1)
    answer = call(ros_node.executor, optimize, Optimize.Request(goal=negative))
    assert answer.error_code == 1 and 'seed' in answer.message
    kfold = wait_for_service(ros_node.node, KFold, OPT + '/kfold')
    answer = call(ros_node.executor, kfold, KFold.Request(goal=KFoldGoal(seed=-5)))
    assert answer.error_code == 1 and 'seed' in answer.message


def test_busy_and_refused_goals_are_rejected_at_goal_time_with_the_reason(graph, ros_node):
    action = ActionClient(ros_node.node, KFoldAction, OPT + '/kfold_action')
    assert action.wait_for_server(timeout_sec=180.0)
    time.sleep(DISCOVERY_SETTLE_S)
    long = KFoldGoal(particles=30, iterations=2000, seed=1, run_name='busy')
    sent = action.send_goal_async(KFoldAction.Goal(goal=long))
    _spin_until(ros_node, sent.done, 30.0)
    handle = sent.result()
    assert handle.accepted
    try:
        # the only job slot is taken: the service answers BUSY, an action goal is rejected
        optimize = wait_for_service(ros_node.node, Optimize, OPT + '/optimize')
        small = OptimizeGoal(duty_cycle=DutyCycle(name='C2'), particles=6, iterations=3)
        answer = call(ros_node.executor, optimize, Optimize.Request(goal=small))
        assert answer.error_code == Optimize.Response.BUSY, answer.message
        assert 'max_concurrent_jobs' in answer.message
        with RosClient() as other:
            with pytest.raises(GoalRejected) as err:
                other.run_action(OptimizeAction, OPT + '/optimize_action',
                                 OptimizeAction.Goal(goal=small))
        assert err.value.code == OptimizeAction.Result.BUSY
        assert 'max_concurrent_jobs' in str(err.value)
        busy = run_cli('optimize', '--cycle', 'C2', '--particles', '6', '--iterations', '3')
        assert busy.returncode == 5 and 'max_concurrent_jobs' in busy.stderr, busy.stderr
    finally:
        cancel = handle.cancel_goal_async()
        result = handle.get_result_async()
        _spin_until(ros_node, result.done, 60.0)
        assert cancel.done()
    assert result.result().status == GoalStatus.STATUS_CANCELED
    refused = run_cli('optimize', '--cycle', 'C2', '--seed', '-1')
    assert refused.returncode == 3, refused.stderr
    assert 'rejected the goal: seed must be >= 0' in refused.stderr
    refused = run_cli('kfold', '--cycles', 'C2', 'C9')
    assert refused.returncode == 3 and 'C9' in refused.stderr


def test_the_optimizer_optimizes_the_twin_nodes_current_parameters(graph, ros_node):
    optimize = wait_for_service(ros_node.node, Optimize, OPT + '/optimize', 180)
    goal = OptimizeGoal(duty_cycle=DutyCycle(name='C3'), method='hi_pso', particles=6,
                        iterations=3, seed=2)
    before = call(ros_node.executor, optimize, Optimize.Request(goal=goal), 120)
    assert before.error_code == 0, before.message
    assert before.result.parameters_fingerprint == load_parameters().fingerprint()
    assert run_cli('param', 'set', 'twin', 'external_resistance_ohm', '5.0').returncode == 0
    try:
        after = call(ros_node.executor, optimize, Optimize.Request(goal=goal), 120)
        assert after.error_code == 0, after.message
        params = load_parameters(external_resistance_ohm=5.0)
        assert after.result.parameters_fingerprint == params.fingerprint()
        assert 'twin node /hesa/twin' in after.message
        direct = run_optimize(make_evaluator(params), STUDY_DUTY_CYCLES['C3'], 'hi_pso', 6, 3,
                              0, 2)
        assert after.result.best_evaluation.eta_r == pytest.approx(direct.best_objective,
                                                                   rel=1e-12)
        assert after.result.best_design.external_resistance_ohm == 5.0
        assert after.result.best_evaluation.eta_r != before.result.best_evaluation.eta_r
        kfold = wait_for_service(ros_node.node, KFold, OPT + '/kfold')
        answer = call(ros_node.executor, kfold, KFold.Request(goal=KFoldGoal(
            cycles=['C5', 'C6'], method='hi_pso', particles=6, iterations=3)), 300)
        assert answer.error_code == 0, answer.message
        assert answer.result.parameters_fingerprint == params.fingerprint()
        assert {g.parameters_fingerprint for g in answer.result.groups} == \
            {params.fingerprint()}
    finally:
        run_cli('param', 'set', 'twin', 'external_resistance_ohm',
                str(load_parameters().external_resistance_ohm))
