"""Helpers for tests that run real nodes in separate processes and talk to them over DDS."""

import os
import shutil
import signal
import subprocess
import time


from hesa_bringup.client import DISCOVERY_SETTLE_S
from hesa_bringup.graph import node_command
# what a node's stop must never print (hesa_twin_pkg.node_common.run_node), for the tests
from hesa_twin_pkg.node_common import LATE_CALLBACK_MARKERS, ROSOUT_ON_DEAD_CONTEXT  # noqa: F401

_STARTED = []


def start_process(cmd, log_path=None, env=None):
    """Start ``cmd`` in its own process group, output to ``log_path`` (or discarded)."""
    out = open(log_path, 'wb') if log_path else subprocess.DEVNULL
    proc = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                            start_new_session=True, env=env)
    proc.log_path = log_path
    _STARTED.append(proc)
    return proc


def stop_process(proc, sig=signal.SIGINT, grace_s=10.0):
    """Signal the process group, wait, SIGKILL on timeout; return the exit code."""
    if proc.poll() is None:
        try:
            os.killpg(proc.pid, sig)
            os.killpg(proc.pid, signal.SIGCONT)  # a stopped process must run to exit
        except ProcessLookupError:
            pass
        try:
            proc.wait(timeout=grace_s)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    return proc.returncode


def kill_all_started():
    """Kill every process group these helpers started that is still alive."""
    for proc in _STARTED:
        if proc.poll() is None:
            try:
                os.killpg(proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            proc.wait()


class NodeProcesses:
    """The node processes of one test."""

    def __init__(self):
        self.procs = []

    def start(self, package, executable, log_path=None, name=None, **kwargs):
        proc = start_process(node_command(package, executable, name, **kwargs), log_path)
        self.procs.append(proc)
        return proc

    def stop_all(self):
        for proc in self.procs:
            stop_process(proc)


def wait_for_service(node, srv_type, name, timeout_s=120.0):
    """Create a client and wait until the service is discovered; return the client."""
    client = node.create_client(srv_type, name)
    if not client.wait_for_service(timeout_sec=timeout_s):
        raise AssertionError('service %s did not appear within %.0f s' % (name, timeout_s))
    time.sleep(DISCOVERY_SETTLE_S)  # the server must match our reader too (see RosClient)
    return client


def call(executor, client, request, timeout_s=60.0):
    """Call a service and spin until the answer arrives (AssertionError on timeout)."""
    future = client.call_async(request)
    deadline = time.monotonic() + timeout_s
    while not future.done():
        if time.monotonic() > deadline:
            raise AssertionError('no answer from %s within %.0f s'
                                 % (client.srv_name, timeout_s))
        executor.spin_once(timeout_sec=0.05)
    return future.result()


def run_cli(*args, timeout_s=120.0):
    """Run the ``hesa`` command-line client; return the CompletedProcess."""
    if shutil.which('hesa') is None:
        raise AssertionError('the hesa command is not on PATH: run the tests through '
                             'scripts/test.sh (it bootstraps and sources the workspace)')
    return subprocess.run(['hesa', *args], capture_output=True, text=True, timeout=timeout_s,
                          stdin=subprocess.DEVNULL, check=False)
