"""The busy loops the tests under load share (shared_load): one per core however many hold them, running
while anyone holds them, and ending with the last holder, a holder killed with -9 included."""

import contextlib
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from shared_load import CORES, STALE_AFTER, SharedLoad, sweep

HOLDER = '''
import sys, time
sys.path.insert(0, sys.argv[1])
from pathlib import Path
from shared_load import SharedLoad
with SharedLoad(Path(sys.argv[2])).held():
    print('held', flush=True)
    time.sleep(60)
'''


def _until(condition, within=5.0):
    deadline = time.monotonic() + within
    while not condition():
        assert time.monotonic() < deadline, 'not within the bound'
        time.sleep(0.02)  # polling /proc


def _throughout(condition, seconds):
    """condition() holds at every look for this long (several of the loops' looks for a holder)."""
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        assert condition()
        time.sleep(0.02)  # polling /proc


def _cpu_seconds(pids):
    """User and system time of these processes, s (from /proc)."""
    ticks = 0
    for pid in pids:
        fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
        ticks += int(fields[11]) + int(fields[12])
    return ticks / 100.0  # USER_HZ


def test_holders_at_once_share_one_loop_per_core_that_spins_and_ends_with_the_last(tmp_path):
    load = SharedLoad(tmp_path / 'load')
    with load.held():
        first = sorted(load.running())
        assert len(first) == CORES
        with load.held():
            assert sorted(load.running()) == first  # the second holder starts none
        assert sorted(load.running()) == first  # the first still holds them
        before, started = _cpu_seconds(first), time.monotonic()
        _throughout(lambda: sorted(load.running()) == first, 0.5)
        assert _cpu_seconds(first) - before > 0.2 * (time.monotonic() - started)  # they spin, even on a busy machine
    _until(lambda: not load.running(), within=2.0)
    with load.held():  # held again: loops again
        assert len(load.running()) == CORES
    _until(lambda: not load.running(), within=2.0)


@contextlib.contextmanager
def _holder_elsewhere(load):
    """Another process holding load (as the other xdist worker would), until it is killed."""
    other = subprocess.Popen([sys.executable, '-c', HOLDER, str(Path(__file__).parent), str(load.folder)],
                             stdout=subprocess.PIPE, text=True)
    try:
        assert other.stdout.readline().strip() == 'held'
        yield other
    finally:
        other.kill()
        other.wait()


def _kill(process):
    process.send_signal(signal.SIGKILL)
    process.wait(timeout=10)


def test_a_holder_in_another_process_shares_them_and_its_kill_ends_them(tmp_path):
    load = SharedLoad(tmp_path / 'load')
    with _holder_elsewhere(load) as other:
        theirs = sorted(load.running())
        assert len(theirs) == CORES
        with load.held():
            assert sorted(load.running()) == theirs  # one pair for both processes, not two
            _kill(other)
            _throughout(lambda: sorted(load.running()) == theirs, 0.5)  # this process still holds: they spin on
        _until(lambda: not load.running(), within=2.0)  # the killed holder let go with its files


def test_a_lone_holder_killed_with_sigkill_leaves_no_loop(tmp_path):
    load = SharedLoad(tmp_path / 'load')
    with _holder_elsewhere(load) as other:
        assert len(load.running()) == CORES
        _kill(other)
        _until(lambda: not load.running(), within=2.0)


def test_the_folder_goes_once_its_loops_end_and_stays_while_anyone_holds(tmp_path):
    load = SharedLoad(tmp_path / 'load')
    with _holder_elsewhere(load):
        assert not load.remove(within=0.3)  # held elsewhere: its loops spin on, and the folder stays
        assert load.folder.is_dir() and len(load.running()) == CORES
    assert load.remove()  # the holder gone, its loops end within a look, and so does the folder
    assert not load.folder.exists()
    _until(lambda: not load.running(), within=2.0)  # a loop that let go of its lock exits right after


def test_a_sweep_takes_only_the_stale_folders_nobody_holds(tmp_path):
    stale, fresh, kept, held = (SharedLoad(tmp_path / name) for name in ('stale', 'fresh', 'kept', 'held'))
    for load in (stale, fresh, kept):  # as a run killed with -9 leaves its folder: the files, nothing holding them
        load.folder.mkdir()
        for name in ('lock', 'loop-0', 'loop-1', 'holder-1-0'):
            (load.folder / name).touch()
    now = time.time()
    with _holder_elsewhere(held):
        for load in (stale, kept, held):  # untouched for more than STALE_AFTER
            os.utime(load.folder, (now - STALE_AFTER - 60.0, now - STALE_AFTER - 60.0))
        assert sweep(keep={kept.folder}, folders=tmp_path, now=now) == [stale.folder]
        assert not stale.folder.exists() and fresh.folder.is_dir() and kept.folder.is_dir() and held.folder.is_dir()
        assert len(held.running()) == CORES  # its loops untouched
    _until(lambda: not held.running(), within=2.0)
