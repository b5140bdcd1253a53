"""Console-script entries of hexa_bench, each catching SIGINT and SIGTERM from its first instruction.

`bench_node` stops at a callback boundary, like every node (`stop_signals.launch`). The
commands, `hexa_suite`, `hexa_campaign` and `bench_study`, end on the first signal with one line and status
128 + the signal (130 for SIGINT, 143 for SIGTERM), never a traceback, after stopping
whatever they started (see `stop_signals` for where the signal becomes `Interrupted`). An
error of the program itself ends it with one line and status 1; `HEXA_TRACEBACK=1` shows the
traceback instead.
Both signals are caught even when the parent shell ignores SIGINT (a script's `hexa_suite &`).
A command whose parent dies (a script killed with -9) stops as on SIGTERM, unless HEXA_DETACH=1
(`parent_watch`); its output then goes to /dev/null where the parent was its only reader.
"""

from __future__ import annotations

import importlib
import os
import select
import signal
import sys

from hexa_common.ros.parent_watch import followed_parent, gone_parent, orphaned_by, watch_parent
from hexa_common.ros.stop_signals import STOP, Interrupted, catch_stop_signals, ignore_stop_signals, launch


def _readerless_outputs_to_devnull() -> None:
    """stdout and stderr that were pipes to the dead parent alone: to /dev/null, so that the stop's own
    lines do not fail with BrokenPipeError half way (a pipe nobody reads polls as POLLERR)."""
    poller = select.poll()
    for fd in (1, 2):
        poller.register(fd, select.POLLOUT)  # a closed fd polls as POLLNVAL, and stays as it is
    devnull = os.open(os.devnull, os.O_WRONLY)
    for fd, events in poller.poll(0):
        if events & select.POLLERR:
            os.dup2(devnull, fd)
    os.close(devnull)


def _parent_gone(_parent: int) -> None:
    """From the watch's thread: stop as on SIGTERM, which the command's safe points turn into its stop."""
    _readerless_outputs_to_devnull()
    os.kill(os.getpid(), signal.SIGTERM)


def _command(label: str, module: str) -> int:
    catch_stop_signals(immediate=True)
    try:
        watch_parent(followed_parent(named=False), _parent_gone)  # inside: a parent gone already is a stop
        return importlib.import_module(module).main()
    except BrokenPipeError:
        # The reader went away (`hexa_suite --list | head`): stop quietly, as a shell tool does;
        # stdout goes to /dev/null so that the interpreter's last flush does not fail again.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 128 + signal.SIGPIPE
    except BaseException as error:  # noqa: BLE001 - a signal's Interrupted may come back wrapped
        # An import that catches the Interrupted raised in it re-raises something else `from` it
        # (seen mid-import of scipy.optimize): after a stop signal, whatever ends the command is that stop.
        signum = error.signum if isinstance(error, Interrupted) else STOP.first
        if not signum:
            if os.environ.get('HEXA_TRACEBACK') or not isinstance(error, Exception):
                raise
            # A bug of ours, not bad input (that is refused with exit 2 before anything starts): one line,
            # and the way to the traceback, which a user should not have to read.
            print(f'{label}: internal error: {type(error).__name__}: {error} (HEXA_TRACEBACK=1 {label} ... shows '
                  'where; please report it)', file=sys.stderr)
            return 1
        if gone_parent() and signum == signal.SIGTERM:
            print(f'\n{label}: {orphaned_by()}; everything it started has stopped', file=sys.stderr)
        else:
            print(f'\n{label}: interrupted by {signal.Signals(signum).name}; everything it started has stopped',
                  file=sys.stderr)
        return 128 + signum
    finally:
        ignore_stop_signals()  # done: a late signal must not kill the interpreter as it exits


def hexa_suite() -> int:
    return _command('hexa_suite', 'hexa_bench.bringup.launcher')


def hexa_campaign() -> int:
    return _command('hexa_campaign', 'hexa_bench.campaign.cli')


def bench_study() -> int:
    return _command('bench_study', 'hexa_bench.study.cli')


def bench_node() -> int:
    return launch('hexa_bench.recording.bench_node')
