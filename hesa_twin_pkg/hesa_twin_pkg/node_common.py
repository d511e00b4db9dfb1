"""Run a node until SIGINT or SIGTERM, then tear it down cleanly (shared by every HESA node)."""

from pathlib import Path
import re
import signal
import sys
import threading
import time

import rclpy
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
from rclpy.signals import SignalHandlerOptions

from .core.errors import TwinError

#: After a stop signal, the node's long work (``node.busy()``) gets this long [s] to end while
#: the node can still answer, publish and log; well inside the 10 s a supervisor waits.
STOP_DRAIN_S = 5.0
#: Then the executor serves this long [s] more, so the answers of the work that ended reach
#: their clients (an action's result goes out in a task of its own, after the job's callback).
STOP_SETTLE_S = 0.3
#: Callbacks already running when dispatch stops get this long [s] to return before the node
#: is destroyed (one that touched the node after it would raise "cannot use Destroyable").
STOP_QUIESCE_S = 2.0
#: The spin wakes at least this often [s] to see a stop signal (Python runs its signal
#: handlers between bytecodes, not inside the executor's wait).
SPIN_SLICE_S = 0.1

#: Exit status of a node whose parameters were refused at start (the reason on stderr).
EXIT_REFUSED_AT_START = 2

#: What rcl prints when a log line is published on a context already shut down.
ROSOUT_ON_DEAD_CONTEXT = 'Failed to publish log message to rosout'
#: What a node's log shows when a callback outlived its node or context (rcl's rosout error,
#: an unretrieved task exception, a coroutine never awaited, a traceback): an ordered stop
#: prints none of them (the tests and benchmarks/node_stop.py look for them).
LATE_CALLBACK_MARKERS = (ROSOUT_ON_DEAD_CONTEXT, 'never retrieved', 'never awaited', 'Traceback')


class StartRefused(Exception):
    """A node's constructor refuses its configuration (a file a parameter names, say)."""


def declare_parameters(node, table):
    """
    Declare a node's parameters from ``{name: (default, description, range, read_only)}``.

    ``range`` is None or ``(low, high)``, declared as the descriptor's floating-point range
    for a float default and its integer range otherwise, so that rclpy refuses a value outside
    it, with the range in the reason, at start (a launch file, ``--ros-args -p``) and at run
    time (``hesa param set``). ``read_only``: read once at start, so a later set is refused
    instead of silently having no effect.
    """
    from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
    for name, (default, text, bounds, read_only) in table.items():
        descriptor = ParameterDescriptor(description=text, read_only=read_only)
        if bounds is not None and isinstance(default, float):
            descriptor.floating_point_range = [FloatingPointRange(
                from_value=float(bounds[0]), to_value=float(bounds[1]))]
        elif bounds is not None:
            descriptor.integer_range = [IntegerRange(from_value=int(bounds[0]),
                                                     to_value=int(bounds[1]), step=1)]
        node.declare_parameter(name, default, descriptor)


def ros_arguments_reason(err):
    """Return rcl's reason for refusing a command line, less the C source locations it appends."""
    return re.sub(r',? at /\S+:\d+', '', str(err)).strip()


def run_node(node_class, args=None, num_threads=4):
    """
    Spin ``node_class()`` on a multi-threaded executor until SIGINT or SIGTERM; return 0.

    The process handles the signals itself instead of rclpy's handlers, which shut the
    context down at once: a job then died mid-iteration on a destroyed handle, its client got
    no answer, and a callback's last log line hit /rosout on a dead context. Here a signal
    only asks for the stop, and the node goes down in order:

    1. ``"shutting down"`` is logged under the node's name (console and /rosout);
    2. ``node.on_stop_requested()``, when the node has it, lets it end long work (the
       optimizer cancels its jobs, which answer CANCELLED and keep their finished groups);
    3. the executor keeps serving while ``node.busy()`` (when the node has it) is true, at
       most ``STOP_DRAIN_S``, then ``STOP_SETTLE_S`` more; a second signal cuts this short;
    4. no callback may start any more: the queued ones are cancelled, the running ones get
       ``STOP_QUIESCE_S`` to return (a timer publishing a flood, say);
    5. the node is destroyed, then the context is shut down; if no callback was left
       running, later signals are ignored while the process exits.
    """
    stop, hurry = threading.Event(), threading.Event()
    received = []

    def on_signal(signum, frame):
        received.append(signal.Signals(signum).name)
        (hurry if stop.is_set() else stop).set()

    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, on_signal)
    node, quiet = None, False
    name = Path(sys.argv[0]).name or 'node'
    try:
        try:
            rclpy.init(args=sys.argv if args is None else args,
                       signal_handler_options=SignalHandlerOptions.NO)
        except RuntimeError as err:
            # rcl refuses the command line (``-p`` without ``:=``, a ``--params-file`` that
            # cannot be read); its RCLError is private to rclpy, a RuntimeError in public
            print('%s: refused at start: %s' % (name, ros_arguments_reason(err)),
                  file=sys.stderr, flush=True)
            return EXIT_REFUSED_AT_START
        try:
            node = node_class()  # a signal during a slow constructor stops right after it
        except (ParameterException, TwinError, OSError, StartRefused) as err:
            # a value refused at start (out of its declared range, of the wrong type, twin
            # constants the core refuses, a file a parameter names that cannot be read): the
            # reason in one line and exit 2, as a command-line tool refuses its arguments
            print('%s: refused at start: %s' % (name, err), file=sys.stderr, flush=True)
            return EXIT_REFUSED_AT_START
        executor = MultiThreadedExecutor(num_threads=num_threads)
        executor.add_node(node)
        try:
            while not stop.is_set() and rclpy.ok():
                executor.spin_once(timeout_sec=SPIN_SLICE_S)
            node.get_logger().info('shutting down (%s)' % ', '.join(received or ['context']))
            if hasattr(node, 'on_stop_requested'):
                node.on_stop_requested()
            if not _drain(executor, getattr(node, 'busy', lambda: False),
                          time.monotonic() + STOP_DRAIN_S, hurry):
                node.get_logger().warning('work still running after %s; stopping anyway' % (
                    'a second signal' if hurry.is_set() else '%.0f s' % STOP_DRAIN_S))
        except ExternalShutdownException:
            pass
        quiet = _quiesce(executor, STOP_QUIESCE_S)
        if not quiet:
            node.get_logger().warning('a callback still runs after %.0f s; destroying the node '
                                      'under it' % STOP_QUIESCE_S)
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    if quiet:
        # nothing runs any more and the exit is short: a late signal (a third Ctrl-C, or a
        # supervisor's second SIGINT) must not turn it into a death by signal. Python puts
        # back the default handler, which kills, when it finalizes; SIG_IGN it leaves alone.
        # A process whose callback still ran keeps the default, so a signal can still end it.
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, signal.SIG_IGN)
    return 0


def _drain(executor, busy, deadline, hurry):
    """Spin until ``busy()`` has been false for ``STOP_SETTLE_S``; False when cut short."""
    quiet_since = None
    while not hurry.is_set() and rclpy.ok():
        now = time.monotonic()
        if busy():
            quiet_since = None
            if now >= deadline:
                return False
        elif quiet_since is None:
            quiet_since = now
        elif now - quiet_since >= STOP_SETTLE_S:
            return True
        # the main loop's slice: rclpy starts a new wait generator whenever it changes
        executor.spin_once(timeout_sec=SPIN_SLICE_S)
    return not busy()


def _quiesce(executor, timeout_s):
    """
    Let no callback start, cancel the queued ones, wait for the running ones; True if none runs.

    rclpy (Jazzy) has no public call for this (``Executor.shutdown(timeout_sec)`` does not
    wait), so it uses three of the executor's attributes: ``_executor`` (the thread pool of a
    MultiThreadedExecutor), ``_tasks`` (the callbacks made ready) and ``_work_tracker`` (the
    callbacks running). An attribute a later rclpy lacks is skipped, not an error.
    """
    executor.shutdown(timeout_sec=0.0)
    pool = getattr(executor, '_executor', None)
    if pool is not None:
        pool.shutdown(wait=False, cancel_futures=True)
    for task, _, _ in list(getattr(executor, '_tasks', ())):
        if not task.executing() and not task.done():
            task.cancel()  # closes its coroutine: no "never awaited" warning at exit
    tracker = getattr(executor, '_work_tracker', None)
    return tracker is None or tracker.wait(timeout_s)


def message_fields(msg):
    """Return a message as plain nested data (lists, dicts, numbers, strings)."""
    if hasattr(msg, 'get_fields_and_field_types'):
        return {name: message_fields(getattr(msg, name))
                for name in msg.get_fields_and_field_types()}
    if isinstance(msg, (list, tuple)) or hasattr(msg, 'tolist'):
        return [message_fields(v) for v in (msg.tolist() if hasattr(msg, 'tolist') else msg)]
    if isinstance(msg, bytes):
        return list(msg)
    return msg


def message_digest(msg):
    """
    Return a digest of a message's content (what a goal rejection names its goal by).

    Not of its CDR bytes: those carry uninitialized alignment padding, so the same message
    serializes to different bytes.
    """
    import hashlib
    import json
    text = json.dumps(message_fields(msg), sort_keys=True, default=repr)
    return hashlib.sha256(text.encode()).hexdigest()[:32]
