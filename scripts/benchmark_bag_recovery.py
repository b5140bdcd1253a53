"""What a SIGKILLed recorder loses: the bench's bag writer against rosbags' own, killed at random moments.

Each writer runs in a process of its own, storing odometry-sized messages (700 bytes) at a
steady wall rate and noting each one as written; it is killed with SIGKILL at a random moment
2-4 s in, and what the file then holds is read record by record with the `mcap` library (the
recovery `hexa_bench.recording.bag_recovery` does). Writers:

  bench    hexa_bench.recording.recorder.BagRecorder: the `mcap` writer, one record a message,
           flushed every CHECKPOINT_PERIOD
  rosbags  rosbags.rosbag2.Writer (MCAP), as shipped: records reach the file a 1 MiB chunk at a time

Reported: the median over the kills of the seconds of messages lost (written before the kill,
not in the file), and of the share lost, per writer and rate, with the commit and machine.
A benchmark, not a test: the figures depend on the machine's speed and load.
"""

from __future__ import annotations

import argparse
import os
import platform
import random
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from benchmark_scale import head_commit

ROOT = Path(__file__).resolve().parents[1]
WRITER = '''
import sys, time
from pathlib import Path
kind, out, rate = sys.argv[1], Path(sys.argv[2]), float(sys.argv[3])
payload = bytes(700)
if kind == 'bench':
    from hexa_bench.recording.recorder import BagRecorder
    recorder = BagRecorder(out)
    recorder.open()
    write = lambda k: recorder.write('/hexa1/odom', 'nav_msgs/msg/Odometry', payload, k * 1000000)
else:
    from rosbags.rosbag2 import StoragePlugin, Writer
    from hexa_bench.recording.recorder import TYPESTORE
    writer = Writer(out, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    connection = writer.add_connection('/hexa1/odom', 'nav_msgs/msg/Odometry', typestore=TYPESTORE)
    write = lambda k: writer.write(connection, k * 1000000, payload)
print('ready', flush=True)
start, k = time.monotonic(), 0
while True:
    write(k)
    k += 1
    print(k, flush=True)  # k messages written by now
    time.sleep(max(0.0, start + k / rate - time.monotonic()))
'''


def kill_once(kind: str, rate: float, folder: Path, moment: float) -> tuple[int, int]:
    """(messages written before the kill, messages the killed file holds)."""
    from hexa_bench.recording.bag_recovery import cut_bag_messages

    writer = subprocess.Popen([sys.executable, '-c', WRITER, kind, str(folder), str(rate)], stdout=subprocess.PIPE,
                              text=True)
    assert writer.stdout.readline().strip() == 'ready', 'the writer did not start'
    deadline = time.monotonic() + moment
    written = 0
    while time.monotonic() < deadline:  # reading its count as it goes, so that it never waits on the pipe
        line = writer.stdout.readline()
        written = int(line) if line.strip().isdigit() else written
    os.kill(writer.pid, signal.SIGKILL)
    rest = writer.stdout.read()
    writer.wait()
    written = max([written, *(int(n) for n in rest.split() if n.isdigit())])
    kept = sum(1 for _ in cut_bag_messages(folder)) if any(folder.glob('*.mcap')) else 0
    return written, kept


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--kills', type=int, default=5, help='kills per writer and rate')
    parser.add_argument('--seed', type=int, default=7)
    args = parser.parse_args()
    commit = head_commit()
    moments = random.Random(args.seed)
    print(f'Written by `bash scripts/benchmark.sh recovery` at {commit} on {time.strftime("%Y-%m-%d")}, '
          f'{platform.machine()} with {os.cpu_count()} CPUs: a writer of 700-byte messages SIGKILLed at a random '
          f'moment 2-4 s in, {args.kills} kills per writer and rate (seed {args.seed}), the file read record by '
          'record with the mcap library.')
    print('| writer | messages/s | lost, s (median) | lost, share (median) | kills |')
    print('|---|---|---|---|---|')
    with tempfile.TemporaryDirectory() as folder:
        for rate in (250.0, 4000.0):
            for kind in ('bench', 'rosbags'):
                lost_seconds, lost_share = [], []
                for kill in range(args.kills):
                    written, kept = kill_once(kind, rate, Path(folder) / f'{kind}-{rate:g}-{kill}',
                                              moments.uniform(2.0, 4.0))
                    lost_seconds.append((written - kept) / rate)
                    lost_share.append((written - kept) / written)
                print(f'| {kind} | {rate:g} | {statistics.median(lost_seconds):.3f} | '
                      f'{statistics.median(lost_share):.1%} | {args.kills} |', flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
