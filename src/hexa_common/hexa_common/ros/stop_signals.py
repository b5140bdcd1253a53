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
that lands inside the import machinery is sent again 20 ms later and raised then. Which came
first is the order of arrival, read from the interpreter's wakeup fd, not the order in which
Python runs the handlers (by signal number).

Nodes also stop on SIGHUP, `PARENT_GONE`: the signal a node sends itself when the process that
started it dies (`node_main.follow_parent`, `parent_watch`), so that a node can tell that stop from one a
user asked for (the bench then skips its derived files to be gone in time).
"""

from __future__ import annotations

import contextlib
import importlib
import os
import signal
import sys
import threading
import weakref
from collections.abc import Iterator
from types import FrameType
from typing import NoReturn

STOP_SIGNALS = frozenset({signal.SIGINT, signal.SIGTERM})
PARENT_GONE = signal.SIGHUP  # a node's stop signal when the process that started it has died
_STARTING_BLOCKED = STOP_SIGNALS | {PARENT_GONE}
_immediate = [False]  # raise from the handler itself
_raised = [False]  # immediate: the first signal's Interrupted has been raised
_WEAKREF_FILE = weakref.__file__  # where the weak dictionaries' callbacks run
_retry = [0]  # the signal the handler sent again, to raise outside the import machinery; 0 = none pending
_arrivals = [-1, -1]  # the wakeup pipe (read, write): signal numbers in the order they arrived; -1 = none
_noting = [False]  # a handler is reading the arrivals: one nested in it returns at once (a flood nests deep)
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


def _arrived(signum: int) -> list[int]:
    """The signals that arrived since the last look, in the order they arrived.

    Python runs its handlers in signal-number order, not arrival order: a SIGTERM then a SIGINT
    that both land while the main thread is in C (a compiled sweep of the study, a fork) had
    their handlers run SIGINT first, and the command ended as if SIGINT came first. The
    interpreter writes each signal's number to the wakeup fd at arrival, so reading it gives
    the order; a handler that finds it empty was noted by an earlier one's read.
    """
    read, write = _arrivals
    if read < 0:
        return [signum]
    installed = signal.set_wakeup_fd(write, warn_on_full_buffer=False)  # handlers run in the main thread
    if installed != write:  # another library's wakeup fd since: no order to read here, and theirs goes back
        signal.set_wakeup_fd(installed)
        return [signum]
    try:
        return list(os.read(read, 4096))
    except BlockingIOError:
        return []


def _request_stop(signum: int, frame: FrameType | None) -> None:
    if _noting[0]:
        return  # nested in a handler that is reading the arrivals: it reads this one's too
    _noting[0] = True
    try:
        while True:
            arrived = _arrived(signum)
            for number in arrived:
                if number == _retry[0]:
                    _retry[0] = 0  # the handler's own second try (below), not a new signal
                elif number in _STARTING_BLOCKED:
                    STOP.note(number)
            if _arrivals[0] < 0 or not arrived:
                break
    finally:
        _noting[0] = False
    if not _immediate[0] or _raised[0] or not STOP.first:
        return
    if _in_import_machinery(frame) or _in_a_callback_python_only_reports(frame):
        # There an exception may land in a callback Python can only report ('Exception ignored in
        # ... _get_module_lock', '... WeakKeyDictionary.__init__.<locals>.remove'), and the stop would
        # be lost: try again 20 ms later, elsewhere.
        if not _retry[0]:
            _retry[0] = STOP.first
            retry = threading.Timer(IMPORT_RETRY, os.kill, (os.getpid(), STOP.first))
            retry.daemon = True
            retry.start()
        return
    _raised[0] = True
    raise Interrupted(STOP.first)  # the first signal, whichever handler runs first


def _in_a_callback_python_only_reports(frame: FrameType | None) -> bool:
    """Whether frame runs in a callback whose exception Python reports and drops: a weakref callback (the
    weak dictionaries' `remove`, `weakref.finalize`) or an object's `__del__`, which the garbage collector
    may run inside any line (seen in the twelve-signals test: a SIGTERM lost in WeakKeyDictionary's remove)."""
    while frame is not None:
        code = frame.f_code
        if code.co_name == '__del__' or code.co_filename == _WEAKREF_FILE:
            return True
        frame = frame.f_back
    return False


def _in_import_machinery(frame: FrameType | None) -> bool:
    """Whether frame runs inside an import: importlib's own code, or a module's body (or a C extension's
    initialisation calling into Python) that importlib runs. An exception raised there fails the import
    half done: a pybind11 extension (matplotlib's) then says 'initialization failed' and crashed the
    interpreter as it finalised (SIGABRT, seen in the twelve-signals test)."""
    while frame is not None:
        if frame.f_code.co_filename.startswith('<frozen importlib'):
            return True
        frame = frame.f_back
    return False


def catch_stop_signals(*, immediate: bool = False, hangup: bool = False) -> None:
    """SIGINT and SIGTERM, and SIGHUP if hangup (nodes), set STOP from now on (also when the
    parent shell ignored SIGINT; a command leaves SIGHUP as it found it, for nohup).

    A process started with them blocked (`blocked_while_starting`, as the suite starts its
    nodes) gets, now, any that arrived while the interpreter was still starting.
    """
    _immediate[0] = immediate
    if _arrivals[0] < 0 and threading.current_thread() is threading.main_thread():
        read, write = os.pipe()
        os.set_blocking(read, False)
        os.set_blocking(write, False)
        signal.set_wakeup_fd(write, warn_on_full_buffer=False)  # the order of arrival (_arrived)
        _arrivals[:] = [read, write]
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
    """Raise Interrupted for the first signal received, if one was; a safe point to stop at. It counts as
    the stop's one Interrupted: a handler that runs later (a second signal, or the retry of one that came
    inside an import) only notes its signal, and cannot raise again while the command handles this one."""
    if STOP.first:
        _raised[0] = True
        raise Interrupted(STOP.first)


@contextlib.contextmanager
def deferred() -> Iterator[None]:
    """Within the block a signal only sets STOP; `raise_if_stopped()` turns it into Interrupted."""
    before, _immediate[0] = _immediate[0], False
    try:
        yield
    finally:
        _immediate[0] = before


def launch(module: str) -> NoReturn:
    """A node's entry: catch the stop signals, import `module`, run its `main()`, and end the process
    with what it returns.

    The process ends there, without the interpreter's finalization: `main()` has destroyed its
    nodes and shut rclpy down, and what finalization would still do is collect rclpy's and Fast
    DDS's C++ objects, which once aborted a cleanly stopped bench (SIGABRT, 'Fatal Python error:
    Aborted' while garbage-collecting, exit -6) and can take a second (node_main._leave_now).
    An exception still unwinds as ever.
    """
    catch_stop_signals(hangup=True)
    try:
        code = importlib.import_module(module).main()
    finally:
        ignore_stop_signals()
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code if isinstance(code, int) else 0)


def ignore_stop_signals() -> None:
    """The process has stopped: a late signal must not kill it while the interpreter exits
    (Python puts back the default action of the handlers it installed, not of ignored signals)."""
    for signum in _STARTING_BLOCKED:
        signal.signal(signum, signal.SIG_IGN)
