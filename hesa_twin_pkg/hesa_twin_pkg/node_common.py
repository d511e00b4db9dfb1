"""Run a node until SIGINT or SIGTERM, then tear it down cleanly (shared by every HESA node)."""

import sys

import rclpy
from rclpy._rclpy_pybind11 import RCLError
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
import rclpy.logging


def run_node(node_class, args=None, num_threads=4):
    """
    Spin ``node_class()`` on a multi-threaded executor until the process is told to stop.

    rclpy's own handlers turn SIGINT and SIGTERM into a context shutdown, which ends the spin;
    the node is then destroyed and the process exits 0, so a supervisor (``hesa launch``, a
    test fixture, systemd) can stop it without a traceback.
    """
    rclpy.init(args=sys.argv if args is None else args)
    node = None
    try:
        node = node_class()
        executor = MultiThreadedExecutor(num_threads=num_threads)
        executor.add_node(node)
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RCLError:
        # a signal shut the context down while the executor was building its wait set (an
        # rclpy race): that is the stop we were asked for, not a failure
        if rclpy.ok():
            raise
    finally:
        if node is not None:
            # logged on the console only, under a child name that has no /rosout entry: the
            # signal has already shut the context down, and destroy_node() defers the node's
            # own teardown (its /rosout entry included) while a callback still holds one of
            # its entities (a timer publishing when the signal came), so the node's own name
            # would try /rosout on the dead context ("Failed to publish log message to
            # rosout: publisher's context is invalid"; seen in a CI rehearsal)
            name = node.get_logger().name
            node.destroy_node()
            rclpy.logging.get_logger(name + '.process').info('shutting down')
        rclpy.try_shutdown()
    return 0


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
