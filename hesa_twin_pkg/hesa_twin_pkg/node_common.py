"""Run a node until SIGINT or SIGTERM, then tear it down cleanly (shared by every HESA node)."""

import signal
import sys
import threading
import time

import rclpy
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
from rclpy.signals import SignalHandlerOptions

#: After a stop signal, running callbacks get this long [s] to finish while the node can
#: still answer, publish and log; well inside the 10 s a supervisor waits before SIGKILL.
STOP_DRAIN_S = 5.0
#: The spin wakes at least this often [s] to see a stop signal (Python runs its signal
#: handlers between bytecodes, not inside the executor's wait).
SPIN_SLICE_S = 0.1


def run_node(node_class, args=None, num_threads=4, drain_s=STOP_DRAIN_S):
    """
    Spin ``node_class()`` on a multi-threaded executor until SIGINT or SIGTERM; return 0.

    The process handles the signals itself instead of rclpy's handlers, which shut the
    context down at once: a job then died mid-iteration on a destroyed handle, its client got
    no answer, and a callback's last log line hit /rosout on a dead context. Here a signal
    only asks for the stop, and the node goes down in order:

    1. ``"shutting down"`` is logged under the node's name (console and /rosout);
    2. ``node.on_stop_requested()``, when the node has it, lets it end long work (the
       optimizer cancels its jobs, which answer CANCELLED and keep their finished groups);
    3. the executor keeps serving until no callback runs, at most ``drain_s`` (a second
       signal cuts this short);
    4. the node is destroyed, then the context is shut down.
    """
    stop, hurry = threading.Event(), threading.Event()
    received = []

    def on_signal(signum, frame):
        received.append(signal.Signals(signum).name)
        (hurry if stop.is_set() else stop).set()

    previous = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    node = None
    try:
        rclpy.init(args=sys.argv if args is None else args,
                   signal_handler_options=SignalHandlerOptions.NO)
        node = node_class()  # a signal during a slow constructor stops right after it
        executor = MultiThreadedExecutor(num_threads=num_threads)
        executor.add_node(node)
        try:
            while not stop.is_set() and rclpy.ok():
                executor.spin_once(timeout_sec=SPIN_SLICE_S)
            node.get_logger().info('shutting down (%s)' % ', '.join(received or ['context']))
            if hasattr(node, 'on_stop_requested'):
                node.on_stop_requested()
            busy = _drain(executor, time.monotonic() + drain_s, hurry)
            if busy:
                node.get_logger().warning(
                    '%d callback(s) still running after %s; stopping anyway'
                    % (busy, 'a second signal' if hurry.is_set() else '%.0f s' % drain_s))
        except ExternalShutdownException:
            pass
        executor.shutdown(timeout_sec=0.0)
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return 0


def _drain(executor, deadline, hurry):
    """Spin until no callback of ``executor`` runs; return how many still run at the end."""
    while True:
        # rclpy keeps its submitted callbacks (tasks) here; a coroutine waiting on a future
        # (an action's result request) stays among them until it has answered
        running = sum(1 for task in getattr(executor, '_futures', ()) if not task.done())
        if not running or hurry.is_set() or time.monotonic() >= deadline or not rclpy.ok():
            return running
        executor.spin_once(timeout_sec=0.05)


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
