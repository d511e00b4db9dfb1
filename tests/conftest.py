"""
Test-session setup shared by every test.

* DDS isolation: discovery stays on this host, and the session takes a ROS domain ID no other
  running session holds (an exclusive lock file per ID), so two test runs on one machine never
  see each other's nodes. It is set before anything imports rclpy, and child processes
  inherit it.
* Node processes started through :func:`ros_helpers.start_node` are killed in teardown, and
  once more at session end, even when a test fails or times out.
"""

import fcntl
import os
from pathlib import Path
import tempfile

import pytest

_LOCK_DIR = Path(tempfile.gettempdir()) / 'hesa-ros-domains'
#: Fast DDS derives its ports from the domain ID; 0..101 keep them below 32768 on Linux.
_DOMAIN_IDS = range(1, 102)
_domain_lock = None


def _claim_domain_id():
    """Lock and return the first free domain ID (the lock lives as long as this process)."""
    global _domain_lock
    _LOCK_DIR.mkdir(exist_ok=True)
    start = os.getpid() % len(_DOMAIN_IDS)
    for k in range(len(_DOMAIN_IDS)):
        domain = _DOMAIN_IDS[(start + k) % len(_DOMAIN_IDS)]
        handle = open(_LOCK_DIR / ('domain-%d.lock' % domain), 'w')
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            handle.close()
            continue
        handle.write(str(os.getpid()))
        handle.flush()
        _domain_lock = handle
        return domain
    raise RuntimeError('no free ROS domain ID in %s' % _LOCK_DIR)


os.environ['ROS_DOMAIN_ID'] = str(_claim_domain_id())
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.setdefault('PYTHONUNBUFFERED', '1')


def pytest_report_header(config):
    return 'ROS_DOMAIN_ID=%s (locked in %s), discovery %s' % (
        os.environ['ROS_DOMAIN_ID'], _LOCK_DIR, os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'])


def pytest_sessionfinish(session, exitstatus):
    from ros_helpers import kill_all_started
    kill_all_started()


@pytest.fixture
def node_processes():
    """Start node processes for one test; every one is stopped in teardown."""
    from ros_helpers import NodeProcesses
    procs = NodeProcesses()
    try:
        yield procs
    finally:
        procs.stop_all()


@pytest.fixture
def ros_node():
    """Provide an in-process client node (private rclpy context) for one test."""
    from ros_helpers import RosTestNode
    client = RosTestNode()
    try:
        yield client
    finally:
        client.close()
