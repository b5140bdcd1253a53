"""Fixtures for tests that run the real node executables over real topics.

Each test gets its own ROS_DOMAIN_ID (1-100, held by a lock file for the test's duration),
a probe node in its own rclpy context on that domain, and a factory for node processes
that are all stopped, bounded, when the test ends.
"""

import os
import subprocess
import sys

import pytest

os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')

from hexa_bench.bringup.processes import NodeProcess  # noqa: E402
from hexa_bench.testing.probe import RosProbe  # noqa: E402
from hexa_dynamics.ros.domains import private_domain  # noqa: E402


@pytest.fixture
def domain_id():
    with private_domain() as domain:
        yield domain


@pytest.fixture
def probe(domain_id):
    ros_probe = RosProbe(domain_id)
    yield ros_probe
    ros_probe.close()


@pytest.fixture
def start_node(domain_id, tmp_path):
    started = []

    def start(package, executable, **kwargs):
        kwargs.setdefault('log_path', tmp_path / f'{executable}-{len(started)}.log')
        process = NodeProcess(package, executable, domain_id, **kwargs)
        started.append(process)
        return process

    yield start
    for process in started:
        process.stop()


@pytest.fixture
def busy_cores():
    """Two busy loops, one per core, for the length of a test: CI shares its cores like this."""
    loops = [subprocess.Popen([sys.executable, '-c', 'while True: pass']) for _ in range(2)]
    yield
    for loop in loops:
        loop.kill()
        loop.wait()
