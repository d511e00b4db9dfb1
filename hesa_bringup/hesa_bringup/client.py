"""A short-lived ROS client for the command line: call a service, never hang."""

import time

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node


class ClientError(RuntimeError):
    """No answer: no server, the server went away, or it did not answer in time."""


class RosClient:
    """One node in a private context, created per command and closed after it."""

    def __init__(self, name='hesa_cli'):
        self._context = Context()
        rclpy.init(context=self._context, signal_handler_options=rclpy.signals.
                   SignalHandlerOptions.NO)
        self.node = Node(name, context=self._context, start_parameter_services=False)
        self._executor = SingleThreadedExecutor(context=self._context)
        self._executor.add_node(self.node)

    def close(self):
        self._executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self._context)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def spin_once(self, timeout_s):
        self._executor.spin_once(timeout_sec=timeout_s)

    def call(self, srv_type, name, request, timeout_s=10.0, discovery_timeout_s=5.0):
        """
        Call ``name`` and return the response.

        Raises ClientError when no server appears within ``discovery_timeout_s``, when the
        server disappears during the call (a crashed node), or when no answer arrives within
        ``timeout_s``.
        """
        client = self.node.create_client(srv_type, name)
        try:
            deadline = time.monotonic() + discovery_timeout_s
            while not client.service_is_ready():
                if time.monotonic() > deadline:
                    raise ClientError('no node serves %s (waited %.0f s); is the graph running? '
                                      'start it with: hesa launch' % (name, discovery_timeout_s))
                self.spin_once(0.05)
            future = client.call_async(request)
            deadline = time.monotonic() + timeout_s
            while not future.done():
                if time.monotonic() > deadline:
                    raise ClientError('%s did not answer within %.0f s' % (name, timeout_s))
                if not client.service_is_ready():
                    raise ClientError('the node serving %s went away during the call' % name)
                self.spin_once(0.05)
            return future.result()
        finally:
            self.node.destroy_client(client)
