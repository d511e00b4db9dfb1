"""
Ending a child program together with every process it started.

The viewer's children (``rerun --serve-web``, headless Chromium) run in their own session
(``start_new_session=True``) and start helpers of their own: the SDK's ``rerun`` script runs
the ``rerun_cli/rerun`` binary, Chromium its renderer, GPU and network-service processes.
Signalling only the child left those behind: an orphaned binary serving a port, or a
Chromium helper writing into a profile folder after it had been removed (an
``hesa-chromium-*/Default`` folder was left in /tmp).
"""

import os
import signal
import subprocess
import time


def live_members(pgid):
    """Process ids of process group ``pgid`` that are not zombies (read from /proc)."""
    alive = []
    for entry in os.listdir('/proc'):
        if not entry.isdigit():
            continue
        try:
            with open('/proc/%s/stat' % entry, 'rb') as f:
                stat = f.read()
        except OSError:     # it ended while we looked
            continue
        fields = stat[stat.rindex(b')') + 2:].split()   # the fields after "pid (comm) "
        if fields[0] != b'Z' and int(fields[2]) == pgid:
            alive.append(int(entry))
    return alive


def stop_process_group(proc: subprocess.Popen, grace_s=5.0):
    """
    End ``proc`` (started with ``start_new_session=True``) and every member of its group.

    The group gets SIGTERM; whatever of it is still running ``grace_s`` later gets SIGKILL.
    Returns once no member is left (zombies aside), or ``grace_s`` after the SIGKILL when a
    member survives even that (it is then left alone rather than waited for forever).
    """
    def signal_group(sig):
        try:
            os.killpg(proc.pid, sig)
        except (ProcessLookupError, PermissionError):
            pass

    signal_group(signal.SIGTERM)
    try:
        proc.wait(timeout=grace_s)
    except subprocess.TimeoutExpired:
        pass
    for next_signal in (signal.SIGKILL, None):
        end = time.monotonic() + grace_s
        while live_members(proc.pid) and time.monotonic() < end:
            time.sleep(0.05)
        if next_signal is None or not live_members(proc.pid):
            break
        signal_group(next_signal)
    if proc.poll() is None:
        proc.wait()     # killed above: reap it
