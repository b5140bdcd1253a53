"""A flood of bad rotor commands from a process of its own, for stress tests and the flood benchmark.

`CommandFlood` starts a plain rclpy publisher in a child process that sends one command
message, as given, at a fixed rate for a fixed wall time once the node under test
subscribes, and then reports how many it sent. A separate process, so that the flood does
not share the test's interpreter (and its GIL) with the probe that watches the node.
"""

from __future__ import annotations

import os
import selectors
import subprocess
import sys
from collections.abc import Sequence

from hexa_common.ros.domains import ros_environment
from hexa_common.ros.parent_watch import PARENT_PID_ENV

_FLOODER = '''
import sys, time, rclpy
from rclpy.node import Node
from sensor_msgs.msg import JointState
from hexa_common.ros.node_main import follow_parent
follow_parent()  # gone with the process that started it, even after its SIGKILL
topic, rate, seconds, stamp_ns = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), int(sys.argv[4])
names = sys.argv[6].split(',') if sys.argv[6] else []
rclpy.init()
node = Node('command_flood', start_parameter_services=False, enable_rosout=False)
publisher = node.create_publisher(JointState, topic, 10)
while publisher.get_subscription_count() == 0:
    time.sleep(0.01)  # polling for the node under test
message = JointState(name=names, velocity=[float(v) for v in sys.argv[5].split(',')])
message.header.stamp.sec, message.header.stamp.nanosec = divmod(stamp_ns, 10**9)
print('flooding', flush=True)
sent, started = 0, time.perf_counter()
while (elapsed := time.perf_counter() - started) < seconds:
    while sent < int(elapsed * rate):
        publisher.publish(message)
        sent += 1
    time.sleep(0.0005)  # the flood comes in bursts; the flooder does not spin a core of its own
print(sent, flush=True)
'''


class CommandFlood:
    """`rate` JointState commands a second on `topic` for `seconds` of wall time, from a child process."""

    def __init__(self, domain_id: int, topic: str, speeds: Sequence[float], *, rate: float, seconds: float,
                 stamp_ns: int = 1, names: Sequence[str] = ()) -> None:
        self.process = subprocess.Popen(
            [sys.executable, '-c', _FLOODER, topic, str(rate), str(seconds), str(stamp_ns),
             ','.join(map(str, speeds)), ','.join(names)],
            env=ros_environment(domain_id) | {PARENT_PID_ENV: str(os.getpid())}, stdout=subprocess.PIPE, text=True)

    def wait_started(self, timeout: float = 30.0) -> None:
        """Block until the node under test subscribes and the flood begins."""
        line = self._line(timeout)
        if line != 'flooding':
            raise RuntimeError(f'the command flood did not start: {line!r}')

    def done(self) -> bool:
        return self.process.poll() is not None

    def sent(self, timeout: float = 30.0) -> int:
        """How many commands went out; waits for the flood to end."""
        count = self._line(timeout)
        self.process.wait(timeout=timeout)
        return int(count)

    def close(self) -> None:
        if self.process.poll() is None:
            self.process.kill()
        self.process.wait()
        self.process.stdout.close()

    def _line(self, timeout: float) -> str:
        with selectors.DefaultSelector() as selector:
            selector.register(self.process.stdout, selectors.EVENT_READ)
            if not selector.select(timeout):
                raise TimeoutError(f'the command flood said nothing within {timeout} s')
        return self.process.stdout.readline().strip()
