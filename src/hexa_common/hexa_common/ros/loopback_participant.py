"""The process that starts the nodes talks to them over loopback UDP, never shared memory.

Fast DDS guards each participant's shared-memory receive port with a mutex inside the shared
segment. A process SIGKILLed while its listener holds that mutex leaves it locked, and every
later publish into that port, from every node, waits out the lock's timeout, about 1 s each
(gdb on an orphaned node: rcl_publish > SharedMemManager::Port::try_push >
interprocess_mutex::lock). The suite is the process users SIGKILL; its nodes, orphaned,
then took seconds to stop, publish by publish. So the suite's own participant receives over
UDP only, and a dead suite leaves nothing for a node to wait on.

rmw_fastrtps adds shared memory to every participant whenever ROS_AUTOMATIC_DISCOVERY_RANGE
is LOCALHOST, so this participant takes SYSTEM_DEFAULT with `config/fastdds_loopback_udp.xml`,
which binds UDP to 127.0.0.1 only and uses no multicast: it never leaves the machine either.
The nodes it starts get the environment back as it was (`child_environment`), LOCALHOST and
shared memory among themselves, so the lockstep loop between them is as fast as before.
"""

from __future__ import annotations

import os
from pathlib import Path

from ament_index_python.packages import get_package_share_directory

PROFILES_FILE_ENV = 'FASTRTPS_DEFAULT_PROFILES_FILE'  # the name Fast DDS 2.14 (Jazzy) reads
RANGE_ENV = 'ROS_AUTOMATIC_DISCOVERY_RANGE'
_REPLACED: dict[str, str | None] = {}  # what receive_over_loopback_udp changed, and the value before


def loopback_profile() -> Path:
    """The Fast DDS profile of a loopback-UDP-only participant."""
    return Path(get_package_share_directory('hexa_common')) / 'config' / 'fastdds_loopback_udp.xml'


def receive_over_loopback_udp() -> None:
    """Make this process's participants loopback UDP only. Call it before the process's first
    rclpy.init: Fast DDS reads its profiles once, at the first participant."""
    if _REPLACED:
        return
    for name, value in ((RANGE_ENV, 'SYSTEM_DEFAULT'), (PROFILES_FILE_ENV, str(loopback_profile()))):
        _REPLACED[name] = os.environ.get(name)
        os.environ[name] = value


def child_environment(env: dict[str, str]) -> dict[str, str]:
    """env (a copy of this process's) with what `receive_over_loopback_udp` changed put back."""
    for name, before in _REPLACED.items():
        if before is None:
            env.pop(name, None)
        else:
            env[name] = before
    return env
