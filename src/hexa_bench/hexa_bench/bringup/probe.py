"""Bring-up's own node: it records topics, calls services and waits, by spinning, for conditions.

hexa_suite watches a flight through it, and the test tools (`hexa_bench.testing`) build on it.
`RosProbe` lives in its own rclpy context on a test's private domain. Nothing here sleeps to
synchronise: every wait polls a condition against a wall-clock deadline. It spins on the
suite's `LeanExecutor`: rclpy's SingleThreadedExecutor costs about a millisecond of CPU per
message in Python, and hexa_suite's probe hears /clock and odometry at every period.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Any

import rclpy
from rclpy.context import Context
from rclpy.executors import Executor
from rclpy.node import Node
from rclpy.qos import QoSProfile
from rclpy.signals import SignalHandlerOptions

from hexa_bench.bringup.processes import NodeProcess
from hexa_common.ros.lean_executor import LeanExecutor
from hexa_common.ros.stop_signals import raise_if_stopped


class RosProbe:
    """A client node that records topics and waits for conditions by spinning (hexa_suite's, and tests')."""

    def __init__(self, domain_id: int, name: str = 'hexa_test_probe', executor: type[Executor] = LeanExecutor) -> None:
        """`executor`: rclpy's SingleThreadedExecutor where a measurement must be of plain rclpy."""
        self.context = Context()
        # No rclpy signal handlers: Ctrl-C stays a KeyboardInterrupt for the caller to handle.
        rclpy.init(context=self.context, domain_id=domain_id, signal_handler_options=SignalHandlerOptions.NO)
        self.node = Node(name, context=self.context)
        self.executor = executor(context=self.context)
        self.executor.add_node(self.node)
        self.messages: dict[str, list[Any]] = {}
        self._publishers: dict[str, Any] = {}

    def subscribe(self, topic: str, message_type: type, qos: QoSProfile | int = 100,
                  callback: Callable[[Any], None] | None = None, keep: bool = True) -> list[Any]:
        """Record every message on topic; returns the (live) list it appends to.

        With keep=False the messages only go to callback and the list stays empty: a run
        that lasts hours must not hold every /clock message it heard.
        """
        received = self.messages.setdefault(topic, [])

        def on_message(msg: Any) -> None:
            if keep:
                received.append(msg)
            if callback is not None:
                callback(msg)

        self.node.create_subscription(message_type, topic, on_message, qos)
        return received

    def publisher(self, topic: str, message_type: type, qos: QoSProfile | int = 10) -> Any:
        if topic not in self._publishers:
            self._publishers[topic] = self.node.create_publisher(message_type, topic, qos)
        return self._publishers[topic]

    def publish(self, topic: str, msg: Any, qos: QoSProfile | int | None = None) -> None:
        self.publisher(topic, type(msg), qos if qos is not None else 10).publish(msg)

    def spin_until(self, condition: Callable[[], bool], timeout: float, what: str = 'condition',
                   watch: Sequence[NodeProcess] = (), poll_period: float = 0.0) -> None:
        """Spin until condition() is true; raise TimeoutError after timeout s of wall time.

        Processes in `watch` that exit meanwhile fail the wait at once, with their output.
        With poll_period > 0 it looks every poll_period s of wall time instead of at every
        message: a subscription of depth 1 then hands over only its newest message, and the
        ones in between cost nothing (hexa_suite follows /clock so while a flight runs).
        """
        deadline = time.monotonic() + timeout
        while not condition():
            raise_if_stopped()  # a command's SIGINT or SIGTERM ends the wait here, at a safe point
            for process in watch:
                if process.poll() is not None:
                    raise RuntimeError(f'{process.name} exited with {process.poll()} while waiting for {what}:\n'
                                       f'{process.output[-3000:]}')
            if time.monotonic() > deadline:
                raise TimeoutError(f'no {what} within {timeout} s')
            if poll_period > 0.0:
                time.sleep(poll_period)  # the poll interval: a newest-only topic overwrites meanwhile
                self.executor.spin_once(timeout_sec=0.0)
            else:
                self.executor.spin_once(timeout_sec=0.01)

    def spin_for_messages(self, topic: str, count: int, timeout: float, **kwargs: Any) -> list[Any]:
        received = self.messages[topic]
        self.spin_until(lambda: len(received) >= count, timeout, f'{count} messages on {topic}', **kwargs)
        return received

    def wait_for_subscribers(self, topic: str, count: int = 1, timeout: float = 20.0) -> None:
        publisher = self._publishers[topic]
        self.spin_until(lambda: publisher.get_subscription_count() >= count, timeout, f'a subscriber on {topic}')

    def set_parameter(self, node: str, name: str, value: Any, timeout: float = 30.0) -> Any:
        """Set one parameter of a running node through its service; returns the SetParametersResult."""
        from rcl_interfaces.srv import SetParameters
        from rclpy.parameter import Parameter

        request = SetParameters.Request(parameters=[Parameter(name, value=value).to_parameter_msg()])
        return self.call(SetParameters, f'{node}/set_parameters', request, timeout).results[0]

    def get_parameter(self, node: str, name: str, timeout: float = 30.0) -> Any:
        """The current value of one parameter of a running node."""
        from rcl_interfaces.srv import GetParameters
        from rclpy.parameter import parameter_value_to_python

        response = self.call(GetParameters, f'{node}/get_parameters', GetParameters.Request(names=[name]), timeout)
        return parameter_value_to_python(response.values[0])

    def call(self, service_type: type, service: str, request: Any, timeout: float = 30.0,
             retry_after: float = 1.0) -> Any:
        """Call a service and return its response, sending the request again if no answer comes.

        A client can see the service as ready before the server has matched the client's
        response reader, and that first response is then lost; so an unanswered request is
        withdrawn and resent every `retry_after` s until `timeout`. Only for idempotent requests.
        """
        client = self.node.create_client(service_type, service)
        try:
            deadline = time.monotonic() + timeout
            self.spin_until(client.service_is_ready, timeout, f'the {service} service')
            while True:
                future = client.call_async(request)
                attempt_end = min(deadline, time.monotonic() + retry_after)
                while not future.done() and time.monotonic() < attempt_end:
                    raise_if_stopped()
                    self.executor.spin_once(timeout_sec=0.01)
                if future.done():
                    return future.result()
                client.remove_pending_request(future)
                if time.monotonic() >= deadline:
                    raise TimeoutError(f'no answer from {service} within {timeout} s')
        finally:
            self.node.destroy_client(client)

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)
