"""
The optimizer node refuses malformed requests with a reason and keeps serving.

One node serves every case of this module (``served_optimizer``): it must still answer
after all of them. It lives in its own module so that no other test's optimizer node of
the same name runs beside it.
"""

import math

from hesa_msgs.msg import Design, DutyCycle, KFoldGoal, OptimizeGoal
from hesa_msgs.srv import KFold, Optimize
from optimizer_goals import OPT, optimize_request, SMALL
import pytest
from ros_helpers import call, NodeProcesses, wait_for_service


@pytest.fixture(scope='module')
def served_optimizer(tmp_path_factory):
    """One optimizer node for every case here (a node start per case saved)."""
    folder = tmp_path_factory.mktemp('served_optimizer')
    procs = NodeProcesses()
    try:
        yield procs.start('hesa_optimizer_pkg', 'optimizer_node', name='optimizer',
                          log_path=folder / 'optimizer.log',
                          ros_args=['-p', 'memory_pool_dir:=%s' % (folder / 'pools')])
    finally:
        procs.stop_all()


@pytest.mark.parametrize('change, fragment', [
    ({'duty_cycle': DutyCycle(name='C0')}, 'C0'),
    ({'duty_cycle': DutyCycle(amplitude_m=math.nan, frequency_hz=1.0)}, 'amplitude_m'),
    ({'method': 'simulated_annealing'}, 'method'),
    ({'particles': 5000}, 'particles'),
    ({'iterations': 10**6}, 'iterations'),
    ({'fixed': Design(bore_m=0.05)}, 'fixed.bore_m'),
    ({'fixed': Design(external_resistance_ohm=-1.0)}, 'external_resistance_ohm'),
])
def test_malformed_optimize_request_is_refused_and_the_node_keeps_serving(
        served_optimizer, ros_node, change, fragment):
    client = wait_for_service(ros_node.node, Optimize, OPT + '/optimize')
    goal = OptimizeGoal(duty_cycle=DutyCycle(name='C2'), **SMALL)
    for key, value in change.items():
        setattr(goal, key, value)
    answer = call(ros_node.executor, client, Optimize.Request(goal=goal), 60)
    assert answer.error_code == Optimize.Response.INVALID_REQUEST
    assert fragment in answer.message
    again = call(ros_node.executor, client, optimize_request(), 120)
    assert again.error_code == Optimize.Response.SUCCESS
    assert served_optimizer.poll() is None


@pytest.mark.parametrize('change, fragment', [
    ({'cycles': ['C2', 'C8']}, 'C8'),
    ({'cycles': ['C2']}, 'at least two'),
    ({'method': 'pso'}, 'Hi-PSO'),
    ({'run_name': '../escape'}, 'run_name'),
])
def test_malformed_kfold_request_is_refused(served_optimizer, ros_node, change, fragment):
    client = wait_for_service(ros_node.node, KFold, OPT + '/kfold')
    goal = KFoldGoal(**SMALL)
    for key, value in change.items():
        setattr(goal, key, value)
    answer = call(ros_node.executor, client, KFold.Request(goal=goal), 60)
    assert answer.error_code == KFold.Response.INVALID_REQUEST
    assert fragment in answer.message
    assert served_optimizer.poll() is None
