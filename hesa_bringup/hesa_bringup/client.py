"""A short-lived ROS client for the command line: services, actions, topics; never hangs."""

import json
import time

import rclpy
from rclpy.action import ActionClient
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy

from .interrupts import deferred


#: Time after a server is discovered before the first request (see RosClient._discover).
DISCOVERY_SETTLE_S = 0.5
#: QoS of the client's request writer and response reader. rclpy's default keeps 10
#: responses; under several concurrent clients about 0.2 % of the answers were dropped from
#: that queue before they were read (36 of 19,043 calls timed out), none with 1000.
CLIENT_QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
#: How long a rejected goal waits for its reason on the server's ~/goal_rejections [s].
REJECTION_REASON_WAIT_S = 2.0


class ClientError(RuntimeError):
    """No answer: no server, the server went away, or it did not answer in time."""


class GoalRejected(ClientError):
    """The action server rejected the goal; ``code`` is its error code (BUSY, ...)."""

    def __init__(self, message, code=None):
        super().__init__(message)
        self.code = code


class RosClient:
    """One node and its executor in a private rclpy context, created per use, then closed."""

    def __init__(self, name='hesa_cli'):
        self._context = Context()
        rclpy.init(context=self._context, signal_handler_options=rclpy.signals.
                   SignalHandlerOptions.NO)
        self.node = Node(name, context=self._context, start_parameter_services=False)
        self.executor = SingleThreadedExecutor(context=self._context)
        self.executor.add_node(self.node)

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self._context)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def spin_once(self, timeout_s):
        """Spin once; a Ctrl-C or SIGTERM meanwhile is raised after it (``interrupts``)."""
        with deferred():
            self.executor.spin_once(timeout_sec=timeout_s)

    def call(self, srv_type, name, request, timeout_s=10.0, discovery_timeout_s=5.0):
        """
        Call ``name`` and return the response.

        Raises ClientError when no server appears within ``discovery_timeout_s``, when the
        server disappears during the call (a crashed node), or when no answer arrives within
        ``timeout_s``.
        """
        client = self.node.create_client(srv_type, name, qos_profile=CLIENT_QOS)
        try:
            self._discover(client.service_is_ready, name, discovery_timeout_s)
            return self._wait(client.call_async(request), name, timeout_s,
                              client.service_is_ready)
        finally:
            self.node.destroy_client(client)

    def run_action(self, action_type, name, goal, feedback=None, timeout_s=3600.0,
                   discovery_timeout_s=5.0):
        """
        Send ``goal`` to the action server ``name``; return (status, result).

        ``feedback(msg)`` gets every feedback message. Ctrl-C (KeyboardInterrupt) cancels the
        goal and waits for the server to report the cancelled result. Raises ClientError like
        :meth:`call`, and GoalRejected (with the server's reason, from its
        ``~/goal_rejections`` topic next to the action) when the goal is rejected.
        """
        from hesa_twin_pkg.node_common import message_digest
        from std_msgs.msg import String
        client = ActionClient(self.node, action_type, name, goal_service_qos_profile=CLIENT_QOS,
                              result_service_qos_profile=CLIENT_QOS,
                              cancel_service_qos_profile=CLIENT_QOS)
        digest = message_digest(goal)
        reasons = []

        def on_rejection(msg):
            try:
                entry = json.loads(msg.data)
            except ValueError:
                return
            if entry.get('goal_digest') == digest:
                reasons.append(entry)

        rejections = self.node.create_subscription(
            String, name.rsplit('/', 1)[0] + '/goal_rejections', on_rejection,
            QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
        try:
            self._discover(client.server_is_ready, name, discovery_timeout_s)
            sent = client.send_goal_async(
                goal, feedback_callback=None if feedback is None else
                (lambda msg: feedback(msg.feedback)))
            handle = self._wait(sent, name, 30.0, client.server_is_ready)
            if not handle.accepted:
                deadline = time.monotonic() + REJECTION_REASON_WAIT_S
                while not reasons and time.monotonic() < deadline:
                    self.spin_once(0.05)
                if not reasons:
                    raise GoalRejected('%s rejected the goal (it gave no reason)' % name)
                raise GoalRejected('%s rejected the goal: %s' % (name, reasons[0]['reason']),
                                   reasons[0].get('error_code'))
            result = handle.get_result_async()
            try:
                done = self._wait(result, name, timeout_s, client.server_is_ready)
            except KeyboardInterrupt:
                self._wait(handle.cancel_goal_async(), name, 30.0, client.server_is_ready)
                done = self._wait(result, name, 60.0, client.server_is_ready)
            return done.status, done.result
        finally:
            self.node.destroy_subscription(rejections)
            client.destroy()

    def _discover(self, server_ready, name, timeout_s):
        """
        Wait until the server is discovered, then let discovery settle.

        DDS discovery is not symmetric: the client can see the server before the server has
        matched the client's response reader, and a response sent then is dropped ("failed to
        send response (timeout)"). Half a second after discovery both sides have matched.
        """
        deadline = time.monotonic() + timeout_s
        while not server_ready():
            if time.monotonic() > deadline:
                raise ClientError('no node serves %s (waited %.0f s); is the graph running? '
                                  'start it with: hesa launch' % (name, timeout_s))
            self.spin_once(0.05)
        settle = time.monotonic() + DISCOVERY_SETTLE_S
        while time.monotonic() < settle:
            self.spin_once(0.05)

    def _wait(self, future, name, timeout_s, server_ready):
        deadline = time.monotonic() + timeout_s
        while not future.done():
            if time.monotonic() > deadline:
                raise ClientError('%s did not answer within %.0f s' % (name, timeout_s))
            if not server_ready():
                raise ClientError('the node serving %s went away during the call' % name)
            self.spin_once(0.05)
        return future.result()

    def echo(self, msg_type, topic, qos, count, on_message, timeout_s=None):
        """Call ``on_message`` for up to ``count`` messages (0 = until Ctrl-C or timeout)."""
        received = []

        def callback(msg):
            received.append(msg)
            on_message(msg)

        sub = self.node.create_subscription(msg_type, topic, callback, qos)
        deadline = None if timeout_s is None else time.monotonic() + timeout_s
        try:
            while not count or len(received) < count:
                if deadline is not None and time.monotonic() > deadline:
                    break
                self.spin_once(0.1)
        finally:
            self.node.destroy_subscription(sub)
        return len(received)
