"""
Test-session setup shared by every test.

* DDS isolation: discovery stays on this host, and the session takes a ROS domain ID no other
  running session holds (an exclusive lock file per ID), so two test runs on one machine never
  see each other's nodes. It is set before anything imports rclpy, and child processes
  inherit it.
* Node processes started through :func:`ros_helpers.start_node` are killed in teardown, and
  once more at session end, even when a test fails or times out.
"""

import os

from hesa_bringup.domain import isolate, LOCK_DIR
import pytest

isolate()
os.environ.setdefault('PYTHONUNBUFFERED', '1')


def pytest_report_header(config):
    return 'ROS_DOMAIN_ID=%s (locked in %s), discovery %s' % (
        os.environ['ROS_DOMAIN_ID'], LOCK_DIR, os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'])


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
    from hesa_bringup.client import RosClient
    client = RosClient('hesa_test_client')
    try:
        yield client
    finally:
        client.close()
