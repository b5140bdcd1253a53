"""A process of the suite ends when the process that started it ends, however that ends (kill -9 too).

A thread waits for the parent's exit on a pidfd and then calls the process's own stop: a node
sends itself PARENT_GONE (SIGHUP, `node_main.follow_parent`), a command (hexa_suite,
hexa_campaign, bench_study) SIGTERM, which stops what it started as a user's SIGTERM does
(`hexa_bench.entry`). The thread sleeps in the kernel until then: no wake-ups, no CPU. Where
pidfd_open is refused (Linux before 5.3, a strict seccomp profile), it polls instead.

Not PR_SET_PDEATHSIG: Linux sends that when the *thread* that started the process exits, so a
script that starts hexa_suite from a worker thread which then returns would stop its run, and a
many-threaded parent killed with -9 sends it once per thread. A pidfd stands for the process.

`HEXA_DETACH=1` opts out, for a run meant to outlive its shell
(`HEXA_DETACH=1 nohup hexa_suite waypoints &`); a detached hexa_suite's nodes still follow
hexa_suite, which names itself to them in HEXA_PARENT_PID (the test harness does the same).
A named parent that died before the watch began is caught too.
"""

from __future__ import annotations

import os
import select
import sys
import threading
import time
from collections.abc import Callable

DETACH_ENV = 'HEXA_DETACH'  # '1': follow no parent (a node still follows one HEXA_PARENT_PID names)
PARENT_PID_ENV = 'HEXA_PARENT_PID'  # set by whoever starts a node, to its own PID
POLL = 0.1  # s: how often the fallback looks at the parent's PID
_gone = [0]  # the PID of the followed parent once it has died; 0 = it has not (or none is followed)


def gone_parent() -> int:
    """The PID of the followed parent if it has died (its death is then what stops this process), else 0."""
    return _gone[0]


def orphaned_by() -> str:
    """For a command's last line: why it stopped, once gone_parent(), and how to keep a run going without it."""
    return f'the process that started it, PID {gone_parent()}, died; {DETACH_ENV}=1 keeps a run going without it'


def followed_parent(*, named: bool) -> int | None:
    """The PID to follow: HEXA_PARENT_PID if `named` and set, else the parent now unless detached;
    None when there is nothing to follow (detached, or started by init: a container's entry point)."""
    named_pid = os.environ.get(PARENT_PID_ENV, '') if named else ''
    if named_pid.isdigit() and int(named_pid) > 0:
        return int(named_pid)
    if named_pid:  # set, but to no PID: a typo, or an export gone wrong; the real parent is followed instead
        _say(f'{PARENT_PID_ENV}={named_pid!r} is no process ID; following the parent process instead')
    if os.environ.get(DETACH_ENV) == '1':
        return None
    parent = os.getppid()
    return parent if parent > 1 else None


def watch_parent(parent: int | None, on_gone: Callable[[int], None]) -> None:
    """Call on_gone(parent) once `parent` is no longer this process's parent: from a daemon thread, or at
    once if it is already gone. None: nothing to watch."""
    if parent is None:
        return
    pidfd = None
    if os.getppid() == parent:
        try:
            pidfd = os.pidfd_open(parent)
        except (AttributeError, OSError):  # not Linux, too old a kernel, refused, or gone just now
            pidfd = None
    if os.getppid() != parent:  # gone before the watch began (and pidfd, if any, is a stranger's)
        if pidfd is not None:
            os.close(pidfd)
        # Said here, as the stop that follows is silent: a stale HEXA_PARENT_PID exported in a shell lands here.
        _say(f'the process it follows (PID {parent}) is not its parent, so it has died: stopping')
        _gone[0] = parent
        on_gone(parent)
        return
    threading.Thread(target=_wait_then_call, args=(parent, pidfd, on_gone), name='hexa-parent-watch',
                     daemon=True).start()


def _say(line: str) -> None:
    """One line on stderr, named after the program; nothing if stderr is gone (a dead parent's pipe)."""
    try:
        print(f'{os.path.basename(sys.argv[0]) or "python"}: {line}', file=sys.stderr, flush=True)
    except (OSError, ValueError):
        pass


def _wait_then_call(parent: int, pidfd: int | None, on_gone: Callable[[int], None]) -> None:
    if pidfd is not None:
        select.select([pidfd], [], [])  # readable once the parent has exited; the GIL is free meanwhile
        os.close(pidfd)
    else:
        while os.getppid() == parent:
            time.sleep(POLL)  # the fallback's poll: no pidfd to block on
    _gone[0] = parent
    on_gone(parent)
