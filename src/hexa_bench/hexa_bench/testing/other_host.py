"""A second host on this machine, for tests and benchmarks of a run split across hosts.

`other_host()` makes a Linux network namespace joined to this one by a veth pair (a veth pair
never leaves the machine): 10.213.k.1 here, 10.213.k.2 there, k held by a lock file so that
two processes never pick one subnet, and removes both when the block ends. It needs root and
the `ip` tool; `OtherHostError` says why it cannot be made, before anything is left behind.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import shutil
import subprocess
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

SUBNET_LOCKS = Path('/tmp/hexa_test_subnets')  # one lock file per k of 10.213.k.0/30
SUBNETS = range(1, 251)


class OtherHostError(RuntimeError):
    """No second host can be made here; the message says why."""


@dataclass(frozen=True)
class OtherHost:
    namespace: str  # run a command there with `ip netns exec <namespace> ...`
    here: str  # this host's address on the link
    there: str  # the other host's
    link: str  # the veth end in this namespace (its counters: /sys/class/net/<link>/statistics)

    def link_bytes(self) -> int:
        """Bytes sent and received so far through this host's end of the link."""
        return sum(int((Path('/sys/class/net') / self.link / 'statistics' / f'{way}_bytes').read_text())
                   for way in ('tx', 'rx'))


@contextlib.contextmanager
def _subnet() -> Iterator[int]:
    SUBNET_LOCKS.mkdir(parents=True, exist_ok=True)
    for k in SUBNETS:
        with open(SUBNET_LOCKS / f'{k}.lock', 'w') as held:
            try:
                fcntl.flock(held, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                continue
            yield k
            return
    raise OtherHostError(f'every subnet 10.213.{SUBNETS[0]}-{SUBNETS[-1]} is held by another process')


@contextlib.contextmanager
def other_host(*tools: str) -> Iterator[OtherHost]:
    """The second host, for the block; `tools` are further programs the caller needs (checked first)."""
    if os.geteuid() != 0:
        raise OtherHostError('network namespaces need root (ip netns); not root here')
    missing = [tool for tool in ('ip', *tools) if shutil.which(tool) is None]
    if missing:
        raise OtherHostError(f'{" and ".join(missing)} not on this machine: no second host can be made')
    tag = os.getpid() % 100000
    namespace, here, there = f'hexa_host_{os.getpid()}', f'hxh{tag}a', f'hxh{tag}b'
    with _subnet() as k:
        steps = [['ip', 'netns', 'add', namespace],
                 ['ip', 'link', 'add', here, 'type', 'veth', 'peer', 'name', there],
                 ['ip', 'link', 'set', there, 'netns', namespace],
                 ['ip', 'addr', 'add', f'10.213.{k}.1/30', 'dev', here], ['ip', 'link', 'set', here, 'up'],
                 ['ip', 'netns', 'exec', namespace, 'ip', 'addr', 'add', f'10.213.{k}.2/30', 'dev', there],
                 ['ip', 'netns', 'exec', namespace, 'ip', 'link', 'set', there, 'up'],
                 ['ip', 'netns', 'exec', namespace, 'ip', 'link', 'set', 'lo', 'up']]
        try:
            for step in steps:
                made = subprocess.run(step, capture_output=True, text=True, timeout=30, check=False)
                if made.returncode != 0:
                    raise OtherHostError(f'cannot make a network namespace here: {" ".join(step)}: '
                                      f'{made.stderr.strip()}')
            yield OtherHost(namespace, f'10.213.{k}.1', f'10.213.{k}.2', here)
        finally:
            subprocess.run(['ip', 'netns', 'del', namespace], capture_output=True, timeout=30, check=False)
            subprocess.run(['ip', 'link', 'del', here], capture_output=True, timeout=30, check=False)
