"""stop_process_group ends a child and the helpers it started, and waits until they are gone."""

import subprocess
import sys
import time

from hesa_viewer_pkg.core.processes import live_members, stop_process_group

#: A parent that starts a helper which ignores SIGTERM and writes a file after a while,
#: the way a Chromium helper wrote into a removed profile.
PARENT = r'''
import subprocess, sys, time
helper = """
import signal, sys, time
signal.signal(signal.SIGTERM, signal.SIG_IGN)
print('ready', flush=True)
time.sleep(1.5)
open(sys.argv[1], 'w').write('late')
time.sleep(60)
"""
subprocess.Popen([sys.executable, '-c', helper, sys.argv[1]], stdout=sys.stdout)
time.sleep(60)
'''


def _start(tmp_path):
    proc = subprocess.Popen([sys.executable, '-c', PARENT, str(tmp_path / 'late.txt')],
                            stdout=subprocess.PIPE, start_new_session=True)
    assert proc.stdout.readline().strip() == b'ready'
    return proc


def test_the_whole_group_is_gone_when_it_returns(tmp_path):
    proc = _start(tmp_path)
    assert len(live_members(proc.pid)) == 2
    t0 = time.monotonic()
    stop_process_group(proc, grace_s=0.5)
    assert live_members(proc.pid) == []
    assert proc.returncode is not None
    assert time.monotonic() - t0 < 5
    time.sleep(2.0)     # past the helper's write: it was killed before it
    assert not (tmp_path / 'late.txt').exists()


def test_terminating_only_the_parent_leaves_the_helper(tmp_path):
    """What the former stop did: the helper survives and writes (the test above can fail)."""
    proc = _start(tmp_path)
    proc.terminate()
    proc.wait()
    try:
        assert len(live_members(proc.pid)) == 1
        deadline = time.monotonic() + 5
        while not (tmp_path / 'late.txt').exists() and time.monotonic() < deadline:
            time.sleep(0.05)
        assert (tmp_path / 'late.txt').exists()
    finally:
        stop_process_group(proc, grace_s=0.5)
    assert live_members(proc.pid) == []


def test_a_finished_program_returns_at_once():
    proc = subprocess.Popen([sys.executable, '-c', 'pass'], start_new_session=True)
    proc.wait()
    t0 = time.monotonic()
    stop_process_group(proc)
    assert time.monotonic() - t0 < 1
