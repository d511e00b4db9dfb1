"""
The launcher as a supervisor, and the graph's exposure (issue 11, items 5 and 6).

One ``hesa launch`` for the module: no socket beyond loopback, a second graph refused, a
killed node named and respawned, no orphans after SIGKILL of the launcher; and a client that
notices a vanished action server within 5 s.
"""

import os
import re
import shutil
import signal
import subprocess
import threading
import time

from hesa_bringup.client import ClientError, RosClient
from hesa_bringup.graph import node_command
from hesa_msgs.action import KFold as KFoldAction
from hesa_msgs.msg import KFoldGoal
from hesa_msgs.srv import EvaluateDesign
import pytest
from ros_helpers import run_cli, start_process, stop_process, wait_for_service


def _pids(log_path, name):
    return [int(p) for p in re.findall(r'\[launch\] started %s \(pid (\d+)\)' % name,
                                       log_path.read_text())]


def _alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    with open('/proc/%d/stat' % pid) as f:
        return f.read().split(') ')[1][0] != 'Z'


def _wait(predicate, timeout_s):
    deadline = time.monotonic() + timeout_s
    while not predicate():
        assert time.monotonic() < deadline, 'timed out'
        time.sleep(0.1)


def _sockets(pid):
    """Return the local addresses of the sockets of process ``pid`` (ss -tunap)."""
    out = subprocess.run(['ss', '-tunapH'], capture_output=True, text=True, check=True).stdout
    return [line.split()[4] for line in out.splitlines() if 'pid=%d,' % pid in line]


@pytest.fixture
def launched(tmp_path, ros_node):
    log = tmp_path / 'launch.log'
    proc = start_process(['hesa', 'launch'], log)
    wait_for_service(ros_node.node, EvaluateDesign, '/hesa/twin/evaluate_design')
    yield proc, log
    stop_process(proc)


def test_supervised_loopback_graph(launched, ros_node, tmp_path):
    proc, log = launched
    twin, optimizer = _pids(log, 'twin')[0], _pids(log, 'optimizer')[0]

    # exposure: every node socket is on loopback (no 0.0.0.0, no LAN address)
    have_ss = shutil.which('ss') is not None
    for pid in (twin, optimizer) if have_ss else ():
        addresses = _sockets(pid)
        assert addresses, 'ss found no socket of pid %d' % pid
        assert all(a.startswith('127.') for a in addresses), addresses

    # a second graph in the same domain is refused, with the reason
    second = run_cli('launch', timeout_s=60)
    assert second.returncode == 3 and 'another HESA graph' in second.stderr, second.stderr
    assert 'ROS_DOMAIN_ID' in second.stderr

    # a killed node is named, with how it died, and respawned
    os.kill(twin, signal.SIGKILL)
    _wait(lambda: len(_pids(log, 'twin')) == 2, 30.0)
    text = log.read_text()
    assert 'node twin (pid %d) died: killed by SIGKILL' % twin in text
    assert 'respawning twin in 1 s' in text
    done = run_cli('evaluate', '--cycle', 'C2', '--wait', '60')
    assert done.returncode == 0, done.stderr
    assert _alive(optimizer)  # the rest of the graph kept running

    # no orphans: SIGKILL of the launcher takes its nodes with it
    nodes = [_pids(log, 'twin')[-1], optimizer]
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    _wait(lambda: not any(_alive(p) for p in nodes), 15.0)
    if not have_ss:
        pytest.skip('the socket check needs ss (Debian package iproute2); the rest passed')


def test_an_action_client_notices_a_vanished_server_within_5_s(tmp_path):
    optimizer = start_process(node_command('hesa_optimizer_pkg', 'optimizer_node', 'optimizer',
                                           ros_args=['-p', 'memory_pool_dir:=%s' % tmp_path]),
                              tmp_path / 'optimizer.log')
    outcome = {}

    def run():
        with RosClient() as ros:
            goal = KFoldGoal(particles=30, iterations=2000, seed=1, run_name='vanish')
            try:
                ros.run_action(KFoldAction, '/hesa/optimizer/kfold_action',
                               KFoldAction.Goal(goal=goal), discovery_timeout_s=60.0,
                               feedback=lambda f: outcome.setdefault('running', True))
            except ClientError as err:
                outcome['error'] = (str(err), time.monotonic())

    try:
        thread = threading.Thread(target=run, daemon=True)
        thread.start()
        _wait(lambda: 'running' in outcome, 120.0)
        killed = time.monotonic()
        optimizer.send_signal(signal.SIGKILL)
        thread.join(timeout=30.0)
        assert 'error' in outcome
        message, when = outcome['error']
        assert 'went away' in message
        assert when - killed < 5.0
    finally:
        stop_process(optimizer)


def test_a_node_that_refuses_its_parameters_at_start_stops_the_graph_at_once(tmp_path):
    """No respawns of a start that would be refused the same way: exit 3 with the reason."""
    params = tmp_path / 'refused.yaml'
    params.write_text('/hesa/twin:\n  ros__parameters:\n    publish_period_s: -1.0\n')
    log = tmp_path / 'launch.log'
    proc = start_process(['hesa', 'launch', '--params-file', str(params)], log)
    try:
        code = proc.wait(timeout=60)
    finally:
        stop_process(proc)
    text = log.read_text()
    assert code == 3, text[-3000:]
    assert 'publish_period_s out of range' in text
    assert 'twin refused its parameters at start' in text
    assert 'respawning' not in text and len(_pids(log, 'twin')) == 1
    assert 'Traceback' not in text


def test_a_ctrl_c_while_the_nodes_still_start_stops_each_in_order(tmp_path):
    """A Ctrl-C while the nodes still import: each starts, then stops; no traceback."""
    log = tmp_path / 'launch.log'
    proc = start_process(['hesa', 'launch'], log)
    try:
        _wait(lambda: len(re.findall(r'\[launch\] started ', log.read_text())) >= 4, 30)
        os.kill(proc.pid, signal.SIGINT)     # the launcher alone, as a terminal's Ctrl-C does
        code = proc.wait(timeout=60)
    finally:
        stop_process(proc)
    text = log.read_text()
    assert code == 0, text[-3000:]
    assert 'Traceback' not in text and 'KeyboardInterrupt' not in text, text[-3000:]
    for name in ('twin', 'optimizer', 'rig', 'recorder'):
        assert re.search(r'\[%s\] .*shutting down \(SIGINT\)' % name, text), text[-3000:]
