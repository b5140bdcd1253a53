"""Two busy loops, one per core, shared by every test of one pytest run that wants the machine loaded.

CI shares its two cores with everything, so a test whose counts must be exact runs with busy loops
competing for the CPUs. When both pytest-xdist workers are in such tests at once, they share one pair
of loops, not two pairs: the machine is loaded as a busy CI host is (two loops, one per core, against
every process of the test), and the loops' own CPU, which was the largest part of test/'s, is spent once.

How the pair is shared, with file locks only (so nothing depends on who started what):
- a holder (a test, or a shared run's fixture) holds an exclusive flock on its own file in the run's
  folder while it wants the load; a process killed with -9 lets go of it with its last file;
- loop k holds the flock of its `loop-k` file while it runs; a holder that finds it free starts loop k;
- every 0.1 s a loop looks, under the folder's lock, whether any holder still holds; when none does it
  lets go of its own lock and exits. So no loop outlives the last holder by more than about 0.1 s,
  whoever started it, and nothing is left after a kill -9 of every process of the run;
- the run's folder goes at the run's end (`SharedLoad.remove`, from the pytest process that started the
  run: conftest gives the xdist workers the run id, so it knows their folder), and a folder a killed run
  left is swept by the next run once it is STALE_AFTER old with none of its files held (`sweep`).
A loop stays in the session of the process that starts it, as the loops always have: with the kernel's
autogroup scheduling (on on this VM) a loop in a session of its own would weigh as much as the whole
test's processes together, a far heavier load than two loops among them.
"""

from __future__ import annotations

import contextlib
import fcntl
import itertools
import os
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

from hexa_common.ros import processes

CORES = 2  # the machine the test command is kept under 10 minutes on: one loop per core
# One folder per pytest run: its xdist workers share it; a run without xdist has one of its own.
RUN = os.environ.get('PYTEST_XDIST_TESTRUNUID') or f'solo-{os.getpid()}'
FOLDERS = Path(tempfile.gettempdir()) / 'hexa_busy_loops'
FOLDER = FOLDERS / RUN
LOOK_EVERY = 0.1  # s of spinning between a loop's looks for a holder
STALE_AFTER = 3600.0  # s since a folder last changed before another run may sweep it: no run lasts an hour
PROGRAM = str(Path(__file__).resolve())  # the loops run this file
FILE_NAMES = ('lock', 'loop-*', 'holder-*')  # all a folder holds

def _spin(folder: Path, index: int) -> None:
    """Loop k: spin, and every LOOK_EVERY s exit if nobody holds. Spinning is the point; its looks cost nothing."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # a Ctrl-C at the terminal is pytest's: the loop ends after it
    mine = (folder / f'loop-{index}').open('a')
    fcntl.flock(mine, fcntl.LOCK_EX)
    while True:
        until = time.monotonic() + LOOK_EVERY
        while time.monotonic() < until:
            pass
        with (folder / 'lock').open('a') as lock:
            try:
                fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                continue  # a holder is coming or going: look again after the next spin
            if not any(_held(path) for path in folder.glob('holder-*')):
                fcntl.flock(mine, fcntl.LOCK_UN)
                return


def _held(path: Path) -> bool:
    """Whether another open file holds path's flock."""
    try:
        with path.open() as other:
            fcntl.flock(other, fcntl.LOCK_SH | fcntl.LOCK_NB)
            return False
    except BlockingIOError:
        return True
    except FileNotFoundError:
        return False


class SharedLoad:
    """One pair of busy loops for every holder of one folder (every process of one pytest run)."""

    def __init__(self, folder: Path, cores: int = CORES) -> None:
        self.folder, self.cores = folder, cores
        self._holders = itertools.count()
        self._started: list[subprocess.Popen] = []  # the loops this process started, reaped once they end

    @contextlib.contextmanager
    def held(self) -> Iterator[None]:
        """The machine loaded by one busy loop per core while this is held, shared with every other holder."""
        self.folder.mkdir(parents=True, exist_ok=True)
        self._started[:] = [loop for loop in self._started if loop.poll() is None]
        holder_path = self.folder / f'holder-{os.getpid()}-{next(self._holders)}'
        holder = holder_path.open('a')
        try:
            with (self.folder / 'lock').open('a') as lock:
                fcntl.flock(lock, fcntl.LOCK_EX)
                fcntl.flock(holder, fcntl.LOCK_EX)
                for index in range(self.cores):
                    if not _held(self.folder / f'loop-{index}'):
                        self._start_loop(index)
            yield
        finally:
            fcntl.flock(holder, fcntl.LOCK_UN)  # explicitly: a child forked without exec shares the open file
            holder.close()
            holder_path.unlink(missing_ok=True)

    def _start_loop(self, index: int) -> None:
        loop = subprocess.Popen([sys.executable, PROGRAM, str(self.folder), str(index)],
                                stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        self._started.append(loop)
        deadline = time.monotonic() + 30.0
        while not _held(self.folder / f'loop-{index}'):  # held before the folder's lock is let go: one per core
            if loop.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError(f'busy loop {index} did not start (exit {loop.poll()})')
            time.sleep(0.002)  # polling the loop's lock

    def running(self) -> list[int]:
        """PIDs of this folder's loops that run now, from /proc."""
        return [pid for pid in processes.pids()
                if processes.arguments(pid)[1:3] == [PROGRAM, str(self.folder)] and processes.running(pid)]

    def remove(self, within: float = 5.0) -> bool:
        """Remove the folder once its loops have ended (about LOOK_EVERY after the last holder lets go),
        waiting up to `within` s for them; whether it is gone. Left in place while anything in it is held."""
        deadline = time.monotonic() + within
        while _any_held(self.folder):
            if time.monotonic() > deadline:
                return False
            time.sleep(LOOK_EVERY / 4)  # polling the loops' locks
        return _remove_folder(self.folder)


def _files(folder: Path) -> list[Path]:
    return [path for pattern in FILE_NAMES for path in folder.glob(pattern)]


def _any_held(folder: Path) -> bool:
    return any(_held(path) for path in _files(folder))


def _remove_folder(folder: Path) -> bool:
    """Remove a folder's files and then the folder; whether it is gone (a file of another kind keeps it)."""
    for path in _files(folder):
        path.unlink(missing_ok=True)
    try:
        folder.rmdir()
    except FileNotFoundError:
        pass
    except OSError:
        return False
    return True


def sweep(keep: set[Path], folders: Path = FOLDERS, now: float | None = None) -> list[Path]:
    """Remove the folders in `folders` of earlier runs killed before their end (nothing in them held,
    unchanged for STALE_AFTER s), all but those in `keep`; the folders removed."""
    now = time.time() if now is None else now
    removed = []
    for folder in folders.glob('*') if folders.is_dir() else ():
        try:
            stale = folder not in keep and now - folder.stat().st_mtime > STALE_AFTER and not _any_held(folder)
        except FileNotFoundError:
            continue  # another run's sweep took it
        if stale and _remove_folder(folder):
            removed.append(folder)
    return removed


RUN_LOAD = SharedLoad(FOLDER)
busy_loops = RUN_LOAD.held


if __name__ == '__main__':
    _spin(Path(sys.argv[1]), int(sys.argv[2]))
