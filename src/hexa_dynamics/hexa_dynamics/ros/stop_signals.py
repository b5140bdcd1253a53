"""SIGINT and SIGTERM (and, in nodes, SIGHUP) as a request to stop, caught from a process's first instruction.

Importing rclpy and the message packages takes most of a second; a signal in that time
would otherwise kill a node with a traceback (SIGINT) or status -15 (SIGTERM). The console
scripts therefore enter through `launch` (nodes) or `catch_stop_signals(immediate=True)`
(commands) before importing anything heavy. No rclpy here.

A signal sets `STOP`. Nodes stop at the next callback boundary (`node_main.run`). Commands
get `Interrupted` (a KeyboardInterrupt carrying the signal), raised either by the handler
itself while `immediate` (pure computation: imports, the study) or, inside `deferred()`, by
`raise_if_stopped()` at a safe point: an exception raised from a handler in the middle of
subprocess or rclpy code can leave a lock held and hang the stop that follows. Only the
first signal is raised; later ones are noted, so a second Ctrl-C never breaks a stop. One
that lands inside the import machinery is sent again 20 ms later and raised then.

Nodes also stop on SIGHUP, `PARENT_GONE`: the signal Linux sends them when the process that
started them dies (`node_main.follow_parent`), so that a node can tell that stop from one a
user asked for (the bench then skips its derived files to be gone in time).
"""

from __future__ import annotations

import contextlib
import importlib
import os
import signal
import threading
from collections.abc import Iterator
from types import FrameType

STOP_SIGNALS = frozenset({signal.SIGINT, signal.SIGTERM})
PARENT_GONE = signal.SIGHUP  # a node's stop signal when the process that started it has died
_STARTING_BLOCKED = STOP_SIGNALS | {PARENT_GONE}
_immediate = [False]  # raise from the handler itself
_retry_pending = [False]  # the handler has sent the signal again, to raise it outside the import machinery
IMPORT_RETRY = 0.02  # s of wall time


class StopRequest:
    """Whether SIGINT or SIGTERM came, the first of them, and how many.

    The signal handler writes it, so it takes no lock: a handler may run in the middle of
    another (a parent killed with SIGKILL sends its children one SIGTERM per thread it had),
    and `threading.Event.set` would then wait forever for the lock its own thread holds.
    """

    def __init__(self) -> None:
        self.first = 0  # the first signal's number; 0 = none yet
        self.count = 0

    def is_set(self) -> bool:
        return self.count > 0

    def note(self, signum: int) -> None:
        if not self.first:
            self.first = signum
        self.count += 1


STOP = StopRequest()  # noted by SIGINT or SIGTERM


class Interrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM arrived; `signum` says which. Exit with 128 + signum."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


def _request_stop(signum: int, frame: FrameType | None) -> None:
    if _retry_pending[0]:
        # The handler's own second try (below), or another signal that came first: one of the two is
        # left uncounted, and the other is counted when it lands, so the count stays right.
        _retry_pending[0] = False
    else:
        STOP.note(signum)
    if not _immediate[0] or STOP.count != 1:
        return
    if _in_import_machinery(frame):
        # There an exception may land in a callback Python can only report ('Exception ignored in
        # ... _get_module_lock'), and the stop would be lost: try again 20 ms later, elsewhere.
        _retry_pending[0] = True
        retry = threading.Timer(IMPORT_RETRY, os.kill, (os.getpid(), signum))
        retry.daemon = True
        retry.start()
        return
    raise Interrupted(STOP.first)  # the first signal, even when a later one lands before the retry


def _in_import_machinery(frame: FrameType | None) -> bool:
    return frame is not None and frame.f_code.co_filename.startswith('<frozen importlib')


def catch_stop_signals(*, immediate: bool = False, hangup: bool = False) -> None:
    """SIGINT and SIGTERM, and SIGHUP if hangup (nodes), set STOP from now on (also when the
    parent shell ignored SIGINT; a command leaves SIGHUP as it found it, for nohup).

    A process started with them blocked (`blocked_while_starting`, as the suite starts its
    nodes) gets, now, any that arrived while the interpreter was still starting.
    """
    _immediate[0] = immediate
    for signum in (*STOP_SIGNALS, *((PARENT_GONE,) if hangup else ())):
        signal.signal(signum, _request_stop)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, _STARTING_BLOCKED)


@contextlib.contextmanager
def blocked_while_starting() -> Iterator[None]:
    """Start child processes in this block: they inherit the stop signals blocked, so a signal
    during their interpreter's start waits for `catch_stop_signals` instead of a traceback."""
    before = signal.pthread_sigmask(signal.SIG_BLOCK, _STARTING_BLOCKED)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, before)  # any signal that came meanwhile lands now


def raise_if_stopped() -> None:
    """Raise Interrupted for the first signal received, if one was; a safe point to stop at."""
    if STOP.first:
        raise Interrupted(STOP.first)


@contextlib.contextmanager
def deferred() -> Iterator[None]:
    """Within the block a signal only sets STOP; `raise_if_stopped()` turns it into Interrupted."""
    before, _immediate[0] = _immediate[0], False
    try:
        yield
    finally:
        _immediate[0] = before


def launch(module: str) -> int:
    """A node's entry: catch the stop signals, then import `module` and return what its `main()` returns."""
    catch_stop_signals(hangup=True)
    try:
        return importlib.import_module(module).main()
    finally:
        ignore_stop_signals()


def ignore_stop_signals() -> None:
    """The process has stopped: a late signal must not kill it while the interpreter exits
    (Python puts back the default action of the handlers it installed, not of ignored signals)."""
    for signum in _STARTING_BLOCKED:
        signal.signal(signum, signal.SIG_IGN)
