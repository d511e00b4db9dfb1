"""
Test-session setup shared by every test.

* DDS isolation: discovery stays on this host, and the session takes a ROS domain ID no other
  running session holds (an exclusive lock file per ID), so two test runs on one machine never
  see each other's nodes. It is set before anything imports rclpy, and child processes
  inherit it.
* Node processes started through :func:`ros_helpers.start_node` are killed in teardown, and
  once more at session end, even when a test fails or times out.
* The user's data folder stays out of it: the session (each pytest worker) sets
  ``HESA_DATA_DIR`` to a folder of its own, removed at its end, so nodes and commands a test
  starts neither read the user's cached sweeps (k-fold would print their robust optimum)
  nor write pools, recordings or reports there.
"""

import os
import shutil
import tempfile

from hesa_bringup.domain import isolate, LOCK_DIR
import pytest

isolate()
os.environ.setdefault('PYTHONUNBUFFERED', '1')
_DATA_DIR = tempfile.mkdtemp(prefix='hesa-test-data-')
os.environ['HESA_DATA_DIR'] = _DATA_DIR


def pytest_report_header(config):
    return 'ROS_DOMAIN_ID=%s (locked in %s), discovery %s, data folder %s' % (
        os.environ['ROS_DOMAIN_ID'], LOCK_DIR, os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'],
        _DATA_DIR)


def pytest_sessionfinish(session, exitstatus):
    from ros_helpers import kill_all_started
    kill_all_started()
    shutil.rmtree(_DATA_DIR, ignore_errors=True)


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
    from hesa_bringup.client import RosClient
    client = RosClient('hesa_test_client')
    try:
        yield client
    finally:
        client.close()
