"""Installed node executables run as child processes, the way `ros2 run` starts them.

Each `NodeProcess` is its own process group on one ROS domain, stops when its
parent dies (HEXA_PARENT_PID), logs to a file and stops with a signal, bounded.
Without a log path of its own it logs to a temporary file, which it removes once the
node has ended with status 0 (its text stays readable as `output`) and keeps otherwise.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NamedTuple

from ament_index_python.packages import get_package_prefix

from hexa_common.ros.domains import held_lock_fds, ros_environment
from hexa_common.ros.parent_watch import PARENT_PID_ENV
from hexa_common.ros.shared_memory import remove_dead_segments
from hexa_common.ros.stop_signals import blocked_while_starting

ABORT_GRACE = 2.0  # s a hung node has to write its stacks after SIGABRT, before SIGKILL
TEARDOWN_RAN_OVER = 1  # the status faulthandler ends a node with when its teardown passes its limit
HANG_FRAMES = 4  # innermost Python frames of a hung node's main thread named in its summary line
_DUMPED_FRAME = re.compile(r'File "([^"]+)", line (\d+) in (\S+)')
_LAST_DUMP = re.compile(r'^(Fatal Python error: Aborted|Timeout \([\d:.]+\)!)$', re.MULTILINE)  # faulthandler's


class StopReport(NamedTuple):
    """How a node ended (`NodeProcess.ended`), for the run's summary."""

    name: str
    code: int  # its exit status; -SIGABRT when it hung and was aborted
    hang_site: str = ''  # where its main thread was if it hung (`hang_site`), else ''
    teardown_ran_over: bool = False  # its own work done, its middleware teardown passed its limit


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
        prefix: Sequence[str] = (),
    ) -> None:
        # prefix: a command that runs the node in its place (it must exec it, keeping the environment, as
        # `ip netns exec NAME` and `env` do), so that the child is the node and its signals reach it.
        arguments = [*prefix, executable_path(package, executable), '--ros-args', *ros_args]
        for name, value in (parameters or {}).items():
            arguments += ['-p', f'{name}:={_parameter_text(value)}']
        self.name = f'{package}/{executable}'
        self.hang_site = ''  # where its main thread was, if it hung at its stop (reap)
        self.teardown_ran_over = False  # its own work done, its middleware teardown passed its limit (reap)
        self.arguments = arguments
        # A temporary log goes once the node has ended cleanly (reap): benchmarks start hundreds of nodes.
        self._temporary_log = log_path is None
        self._final_output: str | None = None
        self._started = time.time()  # a killed node's Fast DDS segments are no older than this (reap)
        self.log_path = log_path or Path(tempfile.mkstemp(prefix=f'{executable}-', suffix='.log')[1])
        self._log = open(self.log_path, 'w')  # noqa: SIM115 - closed in stop()
        # HEXA_PARENT_PID: the node stops when this process dies, even by SIGKILL, and even when this one
        # is detached (HEXA_DETACH=1) or its parent dies before the node starts watching (parent_watch).
        with blocked_while_starting():
            self.process = subprocess.Popen(
                arguments, env=ros_environment(domain_id) | {PARENT_PID_ENV: str(os.getpid())} | (environment or {}),
                stdout=self._log, stderr=subprocess.STDOUT, start_new_session=True,
                pass_fds=held_lock_fds(),  # the domain stays locked until this node is gone, whatever happens to us
            )

    @property
    def output(self) -> str:
        """Everything the node printed so far."""
        if self._final_output is not None:
            return self._final_output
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
        """Wait up to timeout s for the node to end, then abort it and kill its process group; its exit status.

        A node that hangs gets SIGABRT first: its faulthandler (node_main) writes every
        thread's stack into its log, which says where it hung; -SIGABRT is then its status.
        A node ended by a signal, or whose teardown was cut, could not let Fast DDS remove its shared
        memory, so that is removed here (`shared_memory`).
        """
        try:
            self.process.wait(timeout=max(0.0, timeout))
        except subprocess.TimeoutExpired:
            self.process.send_signal(signal.SIGABRT)
            try:
                self.process.wait(timeout=ABORT_GRACE)
            except subprocess.TimeoutExpired:
                pass
            try:
                os.killpg(self.process.pid, signal.SIGKILL)  # whatever is left of it, and anything it started
            except ProcessLookupError:
                pass  # the abort ended the whole group
            self.process.wait(timeout=5.0)
        if self.process.returncode in (-signal.SIGABRT, TEARDOWN_RAN_OVER):  # aborted, or its teardown was cut
            self._log.flush()
            log = self.log_path.read_text(errors='replace')
            self.hang_site = hang_site(log)
            self.teardown_ran_over = self.process.returncode == TEARDOWN_RAN_OVER and teardown_ran_over(log)
        if self.process.returncode < 0 or self.teardown_ran_over:
            remove_dead_segments(since=self._started)
        self._log.close()
        if self._temporary_log and self.process.returncode == 0 and self._final_output is None:
            self._final_output = self.log_path.read_text(errors='replace')
            self.log_path.unlink(missing_ok=True)
        return self.process.returncode

    def ended(self, timeout: float) -> StopReport:
        """`reap(timeout)`, and how the node ended."""
        code = self.reap(timeout)
        return StopReport(self.name, code, self.hang_site, self.teardown_ran_over)


def _last_dump(log: str) -> tuple[str, str]:
    """faulthandler's last dump in a log: its first line and the stacks after it; ('', '') without one."""
    parts = _LAST_DUMP.split(log)  # text, header, stacks, header, stacks, ...
    return (parts[-2], parts[-1]) if len(parts) > 1 else ('', '')


def hang_site(log: str) -> str:
    """Where a node's main thread was when it hung, from the stacks its faulthandler wrote last into its log:
    'destroy_node (rclpy/node.py:1720) < run (ros/node_main.py:152) < ...', innermost first; '' without them.

    Two dumps end a hung node: 'Fatal Python error: Aborted' when the suite aborted it, and 'Timeout (...)!'
    when its own teardown ran past its limit (`node_main.bounded_teardown`). The main thread is the one whose
    stack starts in the script's `<module>`: an abort may land on any thread, and faulthandler names only the
    one it landed on ('Current thread').
    """
    for block in re.split(r'\n(?=(?:Current thread|Thread) 0x)', _last_dump(log)[1]):
        frames = _DUMPED_FRAME.findall(block)
        if frames and frames[-1][2] == '<module>':
            return ' < '.join(f'{function} ({"/".join(Path(path).parts[-2:])}:{line})'
                              for path, line, function in frames[:HANG_FRAMES])
    return ''


def teardown_ran_over(log: str) -> bool:
    """Whether the last dump in the log is the one a node writes when its teardown runs past its limit."""
    return _last_dump(log)[0].startswith('Timeout')


def _parameter_text(value: Any) -> str:
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, (list, tuple)):
        return '[' + ', '.join(_parameter_text(v) for v in value) + ']'
    return str(value)
