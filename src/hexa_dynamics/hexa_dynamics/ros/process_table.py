"""This machine's processes as Linux shows them in /proc: parents, descendants, a domain's nodes.

For the domain lock (whose run is this?), for tests that must find every node a suite left
running, and for the benchmark's memory figures. A process that ends while it is read is
skipped, never an error.
"""

from __future__ import annotations

import os
from pathlib import Path

NODE_PROGRAMS = (b'dynamics_node', b'controller_node', b'controller_host', b'bench_node')
_PROC = Path('/proc')


def parent_of(pid: int) -> int | None:
    """The parent's PID, or None when pid is gone."""
    try:
        return int((_PROC / str(pid) / 'stat').read_text().rsplit(')', 1)[1].split()[1])
    except (OSError, ValueError, IndexError):
        return None


def ancestors(pid: int | None = None) -> list[int]:
    """pid's parent, its parent, and so on up to (not including) PID 1; pid defaults to this process."""
    found: list[int] = []
    current = parent_of(os.getpid() if pid is None else pid)
    while current is not None and current > 1 and current not in found:
        found.append(current)
        current = parent_of(current)
    return found


def _pids() -> list[int]:
    return [int(entry.name) for entry in _PROC.iterdir() if entry.name.isdigit()]


def descendants(pid: int) -> list[int]:
    """pid and every process below it."""
    children: dict[int, list[int]] = {}
    for child in _pids():
        parent = parent_of(child)
        if parent is not None:
            children.setdefault(parent, []).append(child)
    found, pending = [], [pid]
    while pending:
        current = pending.pop()
        found.append(current)
        pending += children.get(current, [])
    return found


def node_processes(domain_id: int) -> list[int]:
    """PIDs of the suite's node processes running on a ROS domain (found by their environment)."""
    found = []
    for pid in _pids():
        try:
            environ = (_PROC / str(pid) / 'environ').read_bytes().split(b'\0')
            cmdline = (_PROC / str(pid) / 'cmdline').read_bytes()
        except OSError:
            continue
        if f'ROS_DOMAIN_ID={domain_id}'.encode() in environ and any(name in cmdline for name in NODE_PROGRAMS):
            found.append(pid)
    return found


def program_of(pid: int) -> str:
    """The name of the suite's node program pid runs ('bench_node'), or '' when it runs none or is gone."""
    try:
        cmdline = (_PROC / str(pid) / 'cmdline').read_bytes()
    except OSError:
        return ''
    return next((name.decode() for name in NODE_PROGRAMS if name in cmdline), '')


def child_running(pid: int, program: str) -> int:
    """The PID of a child of pid whose command line names program."""
    for child in _pids():
        try:
            if parent_of(child) == pid and program.encode() in (_PROC / str(child) / 'cmdline').read_bytes():
                return child
        except OSError:
            continue
    raise LookupError(f'no {program} under {pid}')


def catches(pid: int, signum: int) -> bool:
    """Whether pid has a handler of its own for signum (its SigCgt mask); False when it is gone."""
    try:
        status = (_PROC / str(pid) / 'status').read_text()
    except OSError:
        return False
    caught = next((line.split()[1] for line in status.splitlines() if line.startswith('SigCgt:')), '0')
    return bool(int(caught, 16) & (1 << (signum - 1)))
