"""
Ctrl-C and SIGTERM for the ``hesa`` command line: a KeyboardInterrupt, never mid-ROS-call.

Python raises KeyboardInterrupt wherever the main thread is when the signal arrives. Inside
rclpy's executor that can be the middle of a pybind11 conversion (a feedback message taken
from the wait set), and the interrupt then comes out as ``TypeError: Unable to convert
function return value to a Python type!``: the client's cancel never ran, exit 1 with a
traceback (a SIGTERM to ``hesa kfold`` during its feedback, in a rehearsal of 2026-12-25).

:func:`install` puts a handler on SIGINT and SIGTERM that raises KeyboardInterrupt at once,
except inside a :func:`deferred` block (``RosClient.spin_once`` runs in one): there it is
raised when the block ends, a spin slice later (50-100 ms). SIGTERM is taken as Ctrl-C, so
every verb's Ctrl-C path runs for a process manager's stop too.
"""

import contextlib
import signal
import threading

#: The signals that interrupted this process, in order (``hesa``'s exit status reads them).
received = []
_local = threading.local()   # the handler runs in the main thread: its own depth counts


def _handler(signum, frame):
    received.append(signum)
    if getattr(_local, 'depth', 0):
        _local.pending = True
        return
    raise KeyboardInterrupt


@contextlib.contextmanager
def deferred():
    """Hold a KeyboardInterrupt from the signals until the block ends (then raise it)."""
    _local.depth = getattr(_local, 'depth', 0) + 1
    try:
        yield
    finally:
        _local.depth -= 1
    if not _local.depth and getattr(_local, 'pending', False):
        _local.pending = False
        raise KeyboardInterrupt


@contextlib.contextmanager
def calling(action):
    """
    For the block, SIGINT and SIGTERM call ``action()`` and raise nothing; then restore.

    For loops that spin an executor of their own and end themselves at a safe point
    (``hesa record`` between two spins, the live bridge of ``hesa view``).
    """
    previous = {s: signal.signal(s, lambda signum, frame: action())
                for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        restore(previous)


def install():
    """Handle SIGINT and SIGTERM as above (main thread only); return the previous handlers."""
    received.clear()
    _local.pending = False
    return {s: signal.signal(s, _handler) for s in (signal.SIGINT, signal.SIGTERM)}


def restore(previous):
    """Put back the handlers :func:`install` returned."""
    for sig, handler in previous.items():
        signal.signal(sig, handler)
