"""ROS domain ids reserved per run, and the environment a node process of one domain gets.

`private_domain()` reserves a ROS_DOMAIN_ID through a lock file, so parallel test runs and
suites never see each other: a free one in 1-100, or the one asked for (any valid id, 0-101
or 215-232), which fails with `DomainBusyError` when another run holds it. A process started
by the holder (a test that passes its domain on) shares the holder's reservation.

The lock outlives its holder until the holder's children are gone: they inherit the lock
file (`held_lock_fds()`, passed to every node process) and the lock is released only when
the last of them exits, so a suite killed with SIGKILL keeps its domain until its nodes
have followed it.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO

from hexa_common.ros.loopback_participant import child_environment
from hexa_common.ros.processes import ancestors

DOMAIN_RANGE = range(1, 101)  # where a free domain is looked for
VALID_DOMAIN_IDS = frozenset((*range(0, 102), *range(215, 233)))  # what DDS accepts with the default ports
VALID_DOMAIN_TEXT = '0-101 or 215-232'
_LOCK_DIR = Path(tempfile.gettempdir()) / 'hexa_ros_domains'
_HELD: dict[int, IO[str]] = {}  # domain -> the open lock file this process holds


def requested_domain(option: int | None, source: str = '--domain-id') -> int | None:
    """The domain asked for on a command line (option, named `source`) or else in ROS_DOMAIN_ID; None when
    neither says one. A value that is no domain id DDS takes raises ValueError naming where it came from."""
    text = str(option) if option is not None else os.environ.get('ROS_DOMAIN_ID', '').strip()
    source = source if option is not None else 'ROS_DOMAIN_ID'
    if not text:
        return None
    if not text.isdigit() or int(text) not in VALID_DOMAIN_IDS:
        raise ValueError(f'{source} must be a ROS domain id in {VALID_DOMAIN_TEXT}, got {text!r}')
    return int(text)


class DomainBusyError(RuntimeError):
    """The ROS domain asked for is in use by another run: its lock held here (`private_domain`), or a world's
    topics already published on it (`hexa_bench.testing.conformance`)."""


def held_lock_fds() -> tuple[int, ...]:
    """File descriptors of the domain locks this process holds, for its children to inherit."""
    return tuple(handle.fileno() for handle in _HELD.values())


@contextlib.contextmanager
def private_domain(requested: int | None = None) -> Iterator[int]:
    """A ROS_DOMAIN_ID that no other run uses until the block ends (and its children are gone)."""
    _LOCK_DIR.mkdir(exist_ok=True)
    if requested is not None:
        if requested not in VALID_DOMAIN_IDS:
            raise ValueError(f'ROS_DOMAIN_ID must be in {VALID_DOMAIN_TEXT}, got {requested}')
        handle = _try_lock(requested)
        if handle is None:
            holder = _holder(requested)
            if holder not in ancestors():
                raise DomainBusyError(f'ROS_DOMAIN_ID {requested} is held by another run (process {holder}, '
                                      f'lock {_lock_path(requested)}); choose another, or let a free one be picked')
            yield requested  # the run that started this process holds it for both
            return
        candidates = [(requested, handle)]
    else:
        start = os.getpid() % len(DOMAIN_RANGE)
        order = (DOMAIN_RANGE[(start + offset) % len(DOMAIN_RANGE)] for offset in range(len(DOMAIN_RANGE)))
        candidates = ((domain, _try_lock(domain)) for domain in order)
    for domain, handle in candidates:
        if handle is None:
            continue
        _HELD[domain] = handle
        try:
            yield domain
        finally:
            del _HELD[domain]
            handle.close()  # no LOCK_UN: children that inherited the file keep the lock until they exit
        return
    raise RuntimeError(f'all ROS domain ids {DOMAIN_RANGE.start}-{DOMAIN_RANGE.stop - 1} are held by other runs')


def ros_environment(domain_id: int) -> dict[str, str]:
    """This process's environment, pinned to one domain and to localhost discovery (as it was
    before `receive_over_loopback_udp`, if this process called it)."""
    env = child_environment(dict(os.environ))
    env['ROS_DOMAIN_ID'] = str(domain_id)
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    env['PYTHONUNBUFFERED'] = '1'
    return env


def _lock_path(domain: int) -> Path:
    return _LOCK_DIR / f'{domain}.lock'


def _try_lock(domain: int) -> IO[str] | None:
    """The lock file of a domain, locked and naming this process; None when another run holds it."""
    handle = open(_lock_path(domain), 'a+')  # noqa: SIM115 - held while the domain is
    try:
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        handle.close()
        return None
    handle.truncate(0)
    handle.write(f'{os.getpid()}\n')
    handle.flush()
    return handle


def _holder(domain: int) -> int:
    try:
        return int(_lock_path(domain).read_text().split()[0])
    except (OSError, ValueError, IndexError):
        return -1
