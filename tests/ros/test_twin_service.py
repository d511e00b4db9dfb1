"""The twin node over real DDS: a separate process, called from this one and from the CLI."""

import math
import os
import signal
import threading
import time

from hesa_bringup.graph import node_command
from hesa_msgs.msg import Design, DutyCycle, Evaluation
from hesa_msgs.srv import EvaluateDesign, RunExcitation
from hesa_twin_pkg.core.batch import evaluate
from hesa_twin_pkg.core.catalogue import STUDY_DUTY_CYCLES
from hesa_twin_pkg.core.design import design_matrix, design_row
from hesa_twin_pkg.core.parameters import load_parameters
from hesa_twin_pkg.core.validity import Validity
import pytest
from ros_helpers import call, LATE_CALLBACK_MARKERS, ROSOUT_ON_DEAD_CONTEXT, run_cli, \
    start_process, stop_process, wait_for_service

SERVICE = '/hesa/twin/evaluate_design'


@pytest.fixture
def twin(node_processes, tmp_path):
    return node_processes.start('hesa_twin_pkg', 'twin_node', name='twin',
                                log_path=tmp_path / 'twin.log')


def _request(design=None, cycle='C2', amplitude_m=0.0, frequency_hz=0.0):
    return EvaluateDesign.Request(design=design or Design(),
                                  duty_cycle=DutyCycle(name=cycle, amplitude_m=amplitude_m,
                                                       frequency_hz=frequency_hz))


def test_evaluate_matches_a_direct_core_call(twin, ros_node):
    client = wait_for_service(ros_node.node, EvaluateDesign, SERVICE)
    params = load_parameters()

    # The Table III prototype (every field at its default) on C2.
    answer = call(ros_node.executor, client, _request())
    assert answer.error_code == EvaluateDesign.Response.SUCCESS, answer.message
    direct = evaluate(params, design_row(params)[None, :], [STUDY_DUTY_CYCLES['C2']])
    ev = answer.evaluation
    assert ev.valid == bool(direct.valid[0, 0])
    assert ev.eta_r == pytest.approx(float(direct.eta_r[0, 0]), rel=1e-12)
    assert ev.peak_damping_ns_per_m == pytest.approx(float(direct.c_pk_ns_per_m[0, 0]),
                                                     rel=1e-12)
    assert ev.mechanical_energy_j == pytest.approx(float(direct.e_mech_j[0, 0]), rel=1e-12)
    assert 0.0 < ev.eta_r < 1.0

    # A catalogue design on a custom cycle; R_i follows k_t as in the core.
    design = Design(bore_m=0.05, motor_displacement_m3=12.5e-6, gear_ratio=7.1,
                    torque_constant_nm_per_a=0.23)
    answer = call(ros_node.executor, client,
                  _request(design, cycle='', amplitude_m=0.01, frequency_hz=1.0))
    assert answer.error_code == EvaluateDesign.Response.SUCCESS, answer.message
    row = design_matrix(params, bore_m=0.05, motor_displacement_m3=12.5e-6, gear_ratio=7.1,
                        torque_constant_nm_per_a=0.23)
    from hesa_twin_pkg.core.catalogue import DutyCycle as CoreCycle
    direct = evaluate(params, row, [CoreCycle(0.01, 1.0)])
    assert answer.evaluation.eta_r == pytest.approx(float(direct.eta_r[0, 0]), rel=1e-12)
    assert answer.evaluation.feasible == bool(direct.feasible[0, 0])


def test_the_evaluation_message_names_every_validity_code_of_the_core():
    """A client reads validity_code against Evaluation's constants: they must be the core's."""
    in_msg = {name: getattr(Evaluation, name) for name in dir(Evaluation)
              if name.isupper() and isinstance(getattr(Evaluation, name), int)}
    want = {('VALID' if code == Validity.OK else code.name): int(code) for code in Validity}
    assert in_msg == want


@pytest.mark.parametrize('design, cycle, fragment', [
    (Design(bore_m=math.nan), 'C2', 'design.bore_m'),
    (Design(gear_ratio=-3.0), 'C2', 'design.gear_ratio'),
    (Design(), 'C9', 'C9'),
])
def test_malformed_request_is_refused_and_the_node_keeps_serving(
        twin, ros_node, design, cycle, fragment):
    client = wait_for_service(ros_node.node, EvaluateDesign, SERVICE)
    answer = call(ros_node.executor, client, _request(design, cycle))
    assert answer.error_code == EvaluateDesign.Response.INVALID_REQUEST
    assert fragment in answer.message
    answer = call(ros_node.executor, client, _request())
    assert answer.error_code == EvaluateDesign.Response.SUCCESS
    assert twin.poll() is None


def test_custom_cycle_with_bad_frequency_is_refused(twin, ros_node):
    client = wait_for_service(ros_node.node, EvaluateDesign, SERVICE)
    answer = call(ros_node.executor, client, _request(cycle='', amplitude_m=0.01,
                                                      frequency_hz=0.0))
    assert answer.error_code == EvaluateDesign.Response.INVALID_REQUEST
    assert 'frequency_hz' in answer.message


def test_a_twin_stopped_while_it_floods_its_topic_exits_without_a_late_callback_error(
        node_processes, ros_node, tmp_path):
    """A timer callback queued or running at the stop must not touch the destroyed node."""
    for attempt in range(2):  # 12 of 12 such stops printed one before run_node waited
        log = tmp_path / ('twin%d.log' % attempt)
        twin = node_processes.start('hesa_twin_pkg', 'twin_node', name='twin', log_path=log,
                                    ros_args=['-p', 'sample_rate_hz:=10000.0'])
        run = wait_for_service(ros_node.node, RunExcitation, '/hesa/twin/run_excitation')
        flood = call(ros_node.executor, run, RunExcitation.Request(
            duty_cycle=DutyCycle(name='C6'), periods=0, real_time_factor=1000.0))
        assert flood.error_code == RunExcitation.Response.SUCCESS, flood.message
        time.sleep(1.0)
        assert stop_process(twin, sig=signal.SIGTERM, grace_s=10.0) == 0, log.read_text()
        text = log.read_text()
        assert '[hesa.twin]: shutting down (SIGTERM)' in text, text
        for bad in LATE_CALLBACK_MARKERS:
            assert bad not in text, text


def test_repeated_signals_still_end_in_a_clean_exit(twin, ros_node):
    """A second signal cuts the stop short, later ones are ignored: never a death by signal."""
    wait_for_service(ros_node.node, EvaluateDesign, SERVICE)
    started = time.monotonic()
    for _ in range(4):  # with rclpy's handlers the second one killed the node (exit -2)
        if twin.poll() is not None:
            break
        os.killpg(twin.pid, signal.SIGINT)
        time.sleep(0.2)
    assert twin.wait(timeout=10.0) == 0, open(twin.log_path).read()
    assert time.monotonic() - started < 10.0


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
def test_node_exits_cleanly_on_signal(twin, ros_node, sig):
    wait_for_service(ros_node.node, EvaluateDesign, SERVICE)
    started = time.monotonic()
    code = stop_process(twin, sig=sig, grace_s=10.0)
    assert code == 0, open(twin.log_path).read()
    assert time.monotonic() - started < 10.0
    log = open(twin.log_path).read()
    # under the node's own name, while its context still serves /rosout (run_node)
    assert '[hesa.twin]: shutting down (%s)' % sig.name in log, log
    assert ROSOUT_ON_DEAD_CONTEXT not in log, log


def test_cli_evaluates_through_the_service(twin, ros_node):
    wait_for_service(ros_node.node, EvaluateDesign, SERVICE)
    done = run_cli('evaluate', '--cycle', 'C2', '--json')
    assert done.returncode == 0, done.stderr
    import json
    answer = json.loads(done.stdout)
    params = load_parameters()
    direct = evaluate(params, design_row(params)[None, :], [STUDY_DUTY_CYCLES['C2']])
    assert answer['evaluation']['eta_r'] == pytest.approx(float(direct.eta_r[0, 0]), rel=1e-12)
    human = run_cli('evaluate', '--bore-mm', '50', '--displacement-cc', '12.5',
                    '--gear-ratio', '7.1', '--kt', '0.23', '--cycle', 'C3')
    assert human.returncode == 0, human.stderr
    assert 'eta_r' in human.stdout and 'peak damping c_pk' in human.stdout


def test_cli_refusal_exits_non_zero_with_the_reason(twin, ros_node):
    wait_for_service(ros_node.node, EvaluateDesign, SERVICE)
    done = run_cli('evaluate', '--cycle', 'C7')
    assert done.returncode == 3
    assert 'C7' in done.stderr


def test_cli_without_a_node_fails_fast_and_clearly():
    started = time.monotonic()
    done = run_cli('evaluate', '--wait', '2')
    assert done.returncode == 2
    assert 'no node serves /hesa/twin/evaluate_design' in done.stderr
    assert time.monotonic() - started < 30.0


def test_killing_the_node_mid_call_gives_a_clear_error_within_the_timeout(tmp_path):
    from hesa_bringup.client import ClientError, RosClient
    twin = start_process(node_command('hesa_twin_pkg', 'twin_node', 'twin'),
                         tmp_path / 'twin.log')
    try:
        with RosClient() as ros:
            first = ros.call(EvaluateDesign, SERVICE, _request(), timeout_s=60.0,
                             discovery_timeout_s=60.0)
            assert first.error_code == EvaluateDesign.Response.SUCCESS
            # Freeze the node so the next call is certainly in flight, then kill it.
            twin.send_signal(signal.SIGSTOP)
            killer = threading.Timer(1.0, twin.kill)
            killer.start()
            started = time.monotonic()
            with pytest.raises(ClientError) as err:
                ros.call(EvaluateDesign, SERVICE, _request(), timeout_s=5.0)
            elapsed = time.monotonic() - started
            killer.join()
        message = str(err.value)
        assert 'did not answer within 5 s' in message or 'went away during the call' in message
        assert elapsed < 5.0 + 2.0
    finally:
        stop_process(twin)
