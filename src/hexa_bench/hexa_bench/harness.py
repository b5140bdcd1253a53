"""Tools for topic-based integration tests against the suite's real node executables.

- `private_domain()` reserves a ROS_DOMAIN_ID (1-100) no other process on this machine holds,
  through a lock file, so parallel test runs never see each other.
- `NodeProcess` starts an installed executable (what `ros2 run` would start) as its own
  process on that domain, and stops it with SIGINT, bounded.
- `RosProbe` is a test-side node in its own rclpy context on the same domain: it records
  what it subscribes to, publishes, and waits, by spinning, until a condition holds or a
  deadline passes. Nothing here sleeps to synchronise.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import signal
import subprocess
import tempfile
import time
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

import rclpy
from ament_index_python.packages import get_package_prefix
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions

DOMAIN_RANGE = range(1, 101)
_LOCK_DIR = Path(tempfile.gettempdir()) / 'hexa_ros_domains'


@contextlib.contextmanager
def private_domain() -> Iterator[int]:
    """A ROS_DOMAIN_ID that no other holder of this lock uses until the block ends."""
    _LOCK_DIR.mkdir(exist_ok=True)
    start = os.getpid() % len(DOMAIN_RANGE)
    for offset in range(len(DOMAIN_RANGE)):
        domain = DOMAIN_RANGE[(start + offset) % len(DOMAIN_RANGE)]
        handle = open(_LOCK_DIR / f'{domain}.lock', 'w')  # noqa: SIM115 - held for the block
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            handle.close()
            continue
        try:
            yield domain
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)
            handle.close()
        return
    raise RuntimeError('all ROS domain ids 1-100 are held by other test processes')


def ros_environment(domain_id: int) -> dict[str, str]:
    """This process's environment, pinned to one domain and to localhost discovery."""
    env = dict(os.environ)
    env['ROS_DOMAIN_ID'] = str(domain_id)
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    env['PYTHONUNBUFFERED'] = '1'
    return env


def executable_path(package: str, executable: str) -> str:
    """Where `ros2 run package executable` finds the program."""
    path = Path(get_package_prefix(package)) / 'lib' / package / executable
    if not os.access(path, os.X_OK):
        raise FileNotFoundError(f'{path} is not an executable; was the workspace built?')
    return str(path)


class NodeProcess:
    """One installed node executable running as a child process."""

    def __init__(
        self,
        package: str,
        executable: str,
        domain_id: int,
        *,
        ros_args: Sequence[str] = (),
        parameters: dict[str, Any] | None = None,
        log_path: Path | None = None,
        environment: dict[str, str] | None = None,
    ) -> None:
        arguments = [executable_path(package, executable), '--ros-args', *ros_args]
        for name, value in (parameters or {}).items():
            arguments += ['-p', f'{name}:={_parameter_text(value)}']
        self.name = f'{package}/{executable}'
        self.arguments = arguments
        self.log_path = log_path or Path(tempfile.mkstemp(prefix=f'{executable}-', suffix='.log')[1])
        self._log = open(self.log_path, 'w')  # noqa: SIM115 - closed in stop()
        # HEXA_PARENT_PID: the node asks Linux to end it when this process dies, even by SIGKILL.
        self.process = subprocess.Popen(
            arguments, env=ros_environment(domain_id) | {'HEXA_PARENT_PID': str(os.getpid())} | (environment or {}),
            stdout=self._log, stderr=subprocess.STDOUT, start_new_session=True,
        )

    @property
    def output(self) -> str:
        """Everything the node printed so far."""
        if not self._log.closed:
            self._log.flush()
        return self.log_path.read_text()

    def poll(self) -> int | None:
        return self.process.poll()

    def wait(self, timeout: float) -> int:
        return self.process.wait(timeout=timeout)

    def stop(self, sig: int = signal.SIGINT, timeout: float = 5.0) -> int:
        """Signal the node and wait for it; kill its whole process group if it hangs."""
        self.signal(sig)
        return self.reap(timeout)

    def signal(self, sig: int = signal.SIGINT) -> None:
        """Send sig if the node still runs (the first half of a stop, so many can stop at once)."""
        if self.process.poll() is None:
            self.process.send_signal(sig)

    def reap(self, timeout: float) -> int:
        """Wait up to timeout s for the node to end, then kill its process group; its exit status."""
        try:
            self.process.wait(timeout=max(0.0, timeout))
        except subprocess.TimeoutExpired:
            os.killpg(self.process.pid, signal.SIGKILL)
            self.process.wait(timeout=5.0)
        self._log.close()
        return self.process.returncode


class RosProbe:
    """A test-side node that records topics and waits for conditions by spinning."""

    def __init__(self, domain_id: int, name: str = 'hexa_test_probe') -> None:
        self.context = Context()
        # No rclpy signal handlers: Ctrl-C stays a KeyboardInterrupt for the caller to handle.
        rclpy.init(context=self.context, domain_id=domain_id, signal_handler_options=SignalHandlerOptions.NO)
        self.node = Node(name, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.messages: dict[str, list[Any]] = {}
        self._publishers: dict[str, Any] = {}

    def subscribe(self, topic: str, message_type: type, qos: QoSProfile | int = 100,
                  callback: Callable[[Any], None] | None = None) -> list[Any]:
        """Record every message on topic; returns the (live) list it appends to."""
        received = self.messages.setdefault(topic, [])

        def on_message(msg: Any) -> None:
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
                   watch: Sequence[NodeProcess] = ()) -> None:
        """Spin until condition() is true; raise TimeoutError after timeout s of wall time.

        Processes in `watch` that exit meanwhile fail the wait at once, with their output.
        """
        deadline = time.monotonic() + timeout
        while not condition():
            for process in watch:
                if process.poll() is not None:
                    raise RuntimeError(f'{process.name} exited with {process.poll()} while waiting for {what}:\n'
                                       f'{process.output[-3000:]}')
            if time.monotonic() > deadline:
                raise TimeoutError(f'no {what} within {timeout} s')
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


def best_effort(depth: int = 100) -> QoSProfile:
    return QoSProfile(depth=depth, reliability=ReliabilityPolicy.BEST_EFFORT)


def _parameter_text(value: Any) -> str:
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, (list, tuple)):
        return '[' + ', '.join(_parameter_text(v) for v in value) + ']'
    return str(value)


class LockstepResponder:
    """Answers each odometry message with a rotor command stamped with its stamp.

    `command(odometry)` returns the rotor speeds; every message received is answered,
    republished duplicates included, as a simple controller would.
    """

    def __init__(self, probe: RosProbe, command: Callable[[Any], Sequence[float]], namespace: str = '') -> None:
        from nav_msgs.msg import Odometry
        from sensor_msgs.msg import JointState

        from hexa_dynamics.conversions import command_to_msg, ns_from_time

        prefix = f'{namespace.rstrip("/")}/' if namespace else ''
        self._publisher = probe.publisher(f'{prefix}command/motor_speed', JointState)
        self._to_msg, self._ns = command_to_msg, ns_from_time
        self._command = command
        self.states = probe.subscribe(f'{prefix}odom', Odometry, callback=self._answer)

    def _answer(self, odometry: Any) -> None:
        self._publisher.publish(self._to_msg(self._command(odometry), self._ns(odometry.header.stamp)))

    def stamps_ns(self) -> list[int]:
        return [self._ns(msg.header.stamp) for msg in self.states]


class LockstepRecorder:
    """Makes a probe a lockstep recorder: a world that names it waits until the probe holds each state.

    Start the dynamics node with `lockstep_recorders: [probe.node.get_fully_qualified_name()]`;
    `states` and `commands` then hold every state and every answer of the flight (repeats
    included, as received), however slowly the test process keeps up.
    """

    def __init__(self, probe: RosProbe, namespace: str = '') -> None:
        from nav_msgs.msg import Odometry
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Header

        from hexa_bench.ledger import RecordLedger
        from hexa_dynamics.conversions import ns_from_time, time_from_ns
        from hexa_dynamics.topics import RECORDED_QOS, recorded_topic

        prefix = f'{namespace.rstrip("/")}/' if namespace else ''
        state, command = f'{prefix}odom', f'{prefix}command/motor_speed'
        self._ledger = RecordLedger([state], command_topics=[command])
        self._ns, self._time, self._node = ns_from_time, time_from_ns, probe.node
        self._word = Header(frame_id=probe.node.get_fully_qualified_name())
        self._publisher = probe.node.create_publisher(Header, recorded_topic(self._word.frame_id), RECORDED_QOS)
        self.states = probe.subscribe(state, Odometry, qos=10_000, callback=lambda m: self._heard(state, m))
        self.commands = probe.subscribe(command, JointState, qos=10_000, callback=lambda m: self._heard(command, m))

    def _heard(self, topic: str, msg: Any) -> None:
        self._ledger.accept(topic, self._ns(msg.header.stamp))
        if self._ledger.advance(lambda t: self._node.count_publishers(t) > 0):
            self._word.stamp = self._time(self._ledger.recorded_ns)
        if self._ledger.recorded_ns >= 0:
            self._publisher.publish(self._word)  # again on a repeat: the world may not have heard


def status_values(status: Any) -> dict[str, str]:
    """The key/value pairs of one DiagnosticStatus, with its level and message as `_level`, `_message`."""
    level = status.level[0] if isinstance(status.level, bytes) else status.level
    return {kv.key: kv.value for kv in status.values} | {'_level': str(level), '_message': status.message}


def diagnostic_values(array: Any, name_contains: str = '') -> dict[str, str]:
    """The key/value pairs of the first status in a DiagnosticArray whose name matches."""
    for status in array.status:
        if name_contains in status.name:
            return status_values(status)
    return {}


def recorded_counts(values: dict[str, str]) -> dict[str, int]:
    """Messages recorded by topic, from the values of one bench status."""
    return {k[len('messages '):]: int(v) for k, v in values.items() if k.startswith('messages ')}


def bench_counts(diagnostics: Sequence[Any]) -> dict[str, int]:
    """Messages the bench has recorded, by topic, from its newest status in a /diagnostics list."""
    for msg in reversed(diagnostics):
        values = diagnostic_values(msg, 'hexa_bench')
        if values:
            return recorded_counts(values)
    return {}
