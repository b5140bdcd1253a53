"""The shared-memory segments Fast DDS leaves in /dev/shm when one of its processes is killed, and their removal.

rmw_fastrtps_cpp gives each participant a segment of about half a megabyte, `/dev/shm/fastrtps_<16
characters>`, beside a lock file `<segment>_el` on which its living owner holds an flock. A process that
ends, even by SIGINT or SIGTERM, removes both; one killed by SIGKILL cannot, and they stay in memory until
the machine restarts. Fast DDS's own `fastdds shm clean` finds them by the same test: a free lock.
The suite kills a node only when it hangs (`hexa_bench.bringup.processes`), and tests kill nodes on
purpose; both remove what that left. (Fast DDS's port files, `fastrtps_port<N>`, are reused by port
number, so they do not pile up, and are left alone.)

A segment is removed only when its lock is free and the lock file is older than `min_age`: a process
creating a segment takes the lock as soon as it has made the file, so a young free lock may be one being
made. Only segments whose lock file changed at or after `since` are considered, so a caller removes what
its own run left, not what it finds from before.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import re
import time
from pathlib import Path

SHARED_MEMORY = Path('/dev/shm')
MIN_AGE = 2.0  # s: a lock file younger than this is never judged free
_SEGMENT_LOCK = re.compile(r'^fastrtps_[0-9a-z]{16}_el$')


def held(lock: Path) -> bool:
    """Whether a living process holds the flock on lock (a file that is gone is not held)."""
    try:
        descriptor = os.open(lock, os.O_RDWR)  # never O_CREAT: testing a lock must not make one
    except FileNotFoundError:
        return False
    except OSError:
        return True  # another user's (rw-r--r--) or not a file: not this process's to judge, so kept
    try:
        fcntl.flock(descriptor, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return True
    finally:
        os.close(descriptor)  # and with it the lock this took, if it took one
    return False


def remove_dead_segments(since: float = 0.0, *, min_age: float = MIN_AGE,
                         directory: Path = SHARED_MEMORY) -> list[str]:
    """Remove the Fast DDS segments no living process holds whose lock file changed at or after `since`
    (seconds since the epoch, as time.time()) and at least `min_age` s ago; the names removed."""
    try:
        names = os.listdir(directory)
    except OSError:
        return []  # no /dev/shm here: nothing of Fast DDS's to clean
    latest = time.time() - min_age
    removed = []
    for name in names:
        if not _SEGMENT_LOCK.match(name):
            continue
        lock = directory / name
        try:
            changed = lock.stat().st_mtime
        except FileNotFoundError:
            continue  # its owner just removed it
        if not since <= changed <= latest or held(lock):
            continue
        segment = directory / name[:-len('_el')]
        for path in (segment, lock):
            with contextlib.suppress(FileNotFoundError, PermissionError):
                path.unlink()
        removed.append(segment.name)
    return removed
