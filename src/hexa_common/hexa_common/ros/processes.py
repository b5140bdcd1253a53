"""This machine's processes as Linux shows them in /proc: parents, descendants, children, handlers.

For the domain lock (whose run is this?), for tests that must find every node a suite left
running, and for the benchmark's memory figures; which of them are the suite's nodes is
bring-up's knowledge (`hexa_bench.bringup.process_table`). A process that ends while it is read is
skipped, never an error.
"""

from __future__ import annotations

import os
import signal
import subprocess
from pathlib import Path

PROC = Path('/proc')


def stop_child(process: subprocess.Popen, sig: int = signal.SIGINT, grace: float = 5.0) -> int:
    """Send `sig` to a child this process started, wait up to `grace` s, then SIGKILL it: its exit status
    (-SIGKILL when it had to be killed). Nothing waits for ever, and nothing is left running."""
    if process.poll() is None:
        process.send_signal(sig)
    try:
        return process.wait(timeout=grace)
    except subprocess.TimeoutExpired:
        process.kill()
        return process.wait()


def parent_of(pid: int) -> int | None:
    """The parent's PID, or None when pid is gone."""
    try:
        return int((PROC / str(pid) / 'stat').read_text().rsplit(')', 1)[1].split()[1])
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


def pids() -> list[int]:
    """Every PID /proc lists now."""
    return [int(entry.name) for entry in PROC.iterdir() if entry.name.isdigit()]


def arguments(pid: int) -> list[str]:
    """pid's command line, its program first; [] when pid is gone (or is a kernel thread, which has none)."""
    try:
        text = os.fsdecode((PROC / str(pid) / 'cmdline').read_bytes())
    except OSError:
        return []
    return text.removesuffix('\0').split('\0') if text else []


def descendants(pid: int) -> list[int]:
    """pid and every process below it."""
    children: dict[int, list[int]] = {}
    for child in pids():
        parent = parent_of(child)
        if parent is not None:
            children.setdefault(parent, []).append(child)
    found, pending = [], [pid]
    while pending:
        current = pending.pop()
        found.append(current)
        pending += children.get(current, [])
    return found


def running(pid: int) -> bool:
    """Whether pid is a process that has not ended: a zombie, ended but not yet reaped, is not running."""
    try:
        return b'State:\tZ' not in (PROC / str(pid) / 'status').read_bytes()
    except OSError:
        return False


def child_running(pid: int, program: str) -> int:
    """The PID of a child of pid whose command line names program."""
    for child in pids():
        if parent_of(child) == pid and program in '\0'.join(arguments(child)):
            return child
    raise LookupError(f'no {program} under {pid}')


def catches(pid: int, signum: int) -> bool:
    """Whether pid has a handler of its own for signum (its SigCgt mask); False when it is gone."""
    try:
        status = (PROC / str(pid) / 'status').read_text()
    except OSError:
        return False
    caught = next((line.split()[1] for line in status.splitlines() if line.startswith('SigCgt:')), '0')
    return bool(int(caught, 16) & (1 << (signum - 1)))
