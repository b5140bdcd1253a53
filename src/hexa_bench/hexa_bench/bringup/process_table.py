"""The suite's node processes among this machine's: which run on a domain, which program a PID runs.

Bring-up knows the programs it starts; the generic /proc reading is `hexa_common.ros.processes`.
"""

from __future__ import annotations

from hexa_common.ros.processes import PROC, arguments, pids

NODE_PROGRAMS = ('dynamics_node', 'controller_node', 'controller_host', 'bench_node')


def node_processes(domain_id: int) -> list[int]:
    """PIDs of the suite's node processes running on a ROS domain (found by their environment)."""
    found = []
    for pid in pids():
        if not program_of(pid):  # most processes: their environment need not be read
            continue
        try:
            environ = (PROC / str(pid) / 'environ').read_bytes().split(b'\0')
        except OSError:
            continue
        if f'ROS_DOMAIN_ID={domain_id}'.encode() in environ:
            found.append(pid)
    return found


def program_of(pid: int) -> str:
    """The name of the suite's node program pid runs ('bench_node'), or '' when it runs none or is gone."""
    command = '\0'.join(arguments(pid))
    return next((name for name in NODE_PROGRAMS if name in command), '')
