"""Each test that talks over DDS gets a ROS_DOMAIN_ID of its own, on localhost only; Hypothesis
keeps its caches outside the source tree (a change under src/ would make bootstrap rebuild)."""

import os
import tempfile
import time
from pathlib import Path

import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
os.environ.setdefault('HYPOTHESIS_STORAGE_DIRECTORY', str(Path(tempfile.gettempdir()) / 'hexa_hypothesis'))

from hexa_common.ros.domains import private_domain  # noqa: E402


@pytest.fixture
def domain_id():
    with private_domain() as domain:
        yield domain


class Peer:
    """A plain rclpy node in a context of its own, to talk to a node under test and wait for it."""

    def __init__(self, domain: int) -> None:
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain, signal_handler_options=SignalHandlerOptions.NO)
        self.node = Node('lean_peer', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def until(self, condition, timeout: float, what: str) -> None:
        """Spin until condition() holds; fail after timeout s of wall time."""
        deadline = time.monotonic() + timeout
        while not condition():
            assert time.monotonic() < deadline, f'no {what} within {timeout} s'
            self.executor.spin_once(timeout_sec=0.01)

    def call(self, service_type, name: str, request, timeout: float = 10.0):
        """The response to an idempotent request, sent again each second (a first response can be lost
        while the server's writer is still matching the client)."""
        client = self.node.create_client(service_type, name)
        self.until(client.service_is_ready, timeout, f'the {name} service')
        future = [client.call_async(request), time.monotonic()]

        def answered() -> bool:
            if not future[0].done() and time.monotonic() - future[1] > 1.0:
                client.remove_pending_request(future[0])
                future[:] = [client.call_async(request), time.monotonic()]
            return future[0].done()

        self.until(answered, timeout, f'an answer from {name}')
        return future[0].result()

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


@pytest.fixture
def peer(domain_id):
    talker = Peer(domain_id)
    yield talker
    talker.close()
