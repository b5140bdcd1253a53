"""A Fast DDS segment a killed process left is removed; a living one's, a young one and an older one are kept."""

import fcntl
import os
import re
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

from hexa_common.ros.domains import private_domain, ros_environment
from hexa_common.ros.shared_memory import SHARED_MEMORY, held, remove_dead_segments

# The participant stops on SIGINT by KeyboardInterrupt, so it sets Python's handler itself: a shell that
# starts the test command in the background (`bash scripts/test.sh &`, nohup) passes SIGINT on ignored, and
# Python installs no handler for a signal it finds ignored. The suite's own processes see to this in
# stop_signals; this bare participant must too, or its SIGINT does nothing and the test waits out 20 s.
_PARTICIPANT = textwrap.dedent('''
    import signal
    signal.signal(signal.SIGINT, signal.default_int_handler)
    import rclpy, time
    rclpy.init()
    node = rclpy.create_node('segment_owner')
    print('up', flush=True)
    try:
        while True:
            time.sleep(0.1)
    except KeyboardInterrupt:
        node.destroy_node()
        rclpy.try_shutdown()
''')


def _segments_of(pid: int) -> set[str]:
    return set(re.findall(r'/dev/shm/(fastrtps_[0-9a-z]{16})\b', Path(f'/proc/{pid}/maps').read_text()))


def _participant(domain_id: int, others: set[str] = frozenset()) -> tuple[subprocess.Popen, set[str]]:
    """A child with one participant on the domain, and the segments it maps that are not others' (its own)."""
    child = subprocess.Popen([sys.executable, '-c', _PARTICIPANT], env=ros_environment(domain_id),
                             stdout=subprocess.PIPE, text=True)
    assert child.stdout.readline() == 'up\n'
    deadline = time.monotonic() + 20.0
    while not (segments := _segments_of(child.pid) - others):  # Fast DDS maps its own as the participant starts
        assert time.monotonic() < deadline, 'the participant mapped no segment in /dev/shm'
        time.sleep(0.05)
    return child, segments


def _backdate(names: set[str], when: float) -> None:
    for name in names:
        os.utime(SHARED_MEMORY / f'{name}_el', (when, when))


def test_the_segment_of_a_killed_participant_is_removed_and_a_living_ones_kept():
    with private_domain() as domain_id:
        killed, left = _participant(domain_id)  # first, alone: every segment it maps is its own
        living = None
        try:
            living, kept = _participant(domain_id, others=left)
            killed.kill()
            killed.wait()
            assert all((SHARED_MEMORY / name).exists() and not held(SHARED_MEMORY / f'{name}_el') for name in left)
            assert all(held(SHARED_MEMORY / f'{name}_el') for name in kept)
            when = time.time() - 30.0  # both as if made 30 s ago, whatever MIN_AGE is
            _backdate(left | kept, when)
            removed = set(remove_dead_segments(since=when))
            assert left <= removed and not kept & removed
            assert not any((SHARED_MEMORY / name).exists() or (SHARED_MEMORY / f'{name}_el').exists() for name in left)
            assert all((SHARED_MEMORY / name).exists() for name in kept)
            living.send_signal(signal.SIGINT)
            assert living.wait(timeout=20.0) == 0
            assert not any((SHARED_MEMORY / name).exists() for name in kept)  # a clean end removes its own
        finally:
            for child in (killed, living):
                if child is not None and child.poll() is None:
                    child.kill()
                    child.wait()


def _dead_segment(directory: Path, name: str, age: float) -> Path:
    lock = directory / f'fastrtps_{name}_el'
    (directory / f'fastrtps_{name}').write_bytes(b'\0' * 64)
    lock.touch()
    os.utime(lock, (time.time() - age,) * 2)
    return lock


def test_only_free_old_enough_segments_since_the_given_time_are_removed(tmp_path):
    _dead_segment(tmp_path, '0123456789abcdef', age=60.0)
    young = _dead_segment(tmp_path, 'fedcba9876543210', age=1.0)
    before = _dead_segment(tmp_path, '00000000aaaaaaaa', age=3600.0)
    locked = _dead_segment(tmp_path, '11111111bbbbbbbb', age=60.0)
    (tmp_path / 'fastrtps_port7411').touch()  # ports are Fast DDS's to reuse
    (tmp_path / 'something_else_el').touch()
    holder = os.open(locked, os.O_RDWR)
    try:
        fcntl.flock(holder, fcntl.LOCK_EX)  # as a living owner holds it
        removed = remove_dead_segments(since=time.time() - 600.0, directory=tmp_path)
    finally:
        os.close(holder)
    assert removed == ['fastrtps_0123456789abcdef']
    assert sorted(path.name for path in tmp_path.iterdir()) == sorted([
        young.name, young.name[:-3], before.name, before.name[:-3], locked.name, locked.name[:-3],
        'fastrtps_port7411', 'something_else_el'])
    assert remove_dead_segments(directory=tmp_path / 'missing') == []


def test_a_lock_this_process_cannot_open_is_kept_without_an_error(tmp_path):
    (tmp_path / 'fastrtps_2222222222cccccc_el').mkdir()  # stands in for one it may not open, as another user's
    os.utime(tmp_path / 'fastrtps_2222222222cccccc_el', (time.time() - 60.0,) * 2)
    assert held(tmp_path / 'fastrtps_2222222222cccccc_el')
    assert remove_dead_segments(directory=tmp_path) == []
