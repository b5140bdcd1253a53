#!/usr/bin/env python3
"""Where a lockstep flight's time goes: CPU per process and thread, per sim second, per period, per vehicle.

For each N, `hexa_suite waypoints --vehicles N` flies as a user runs it (lockstep, the bench
recording every state). Over a window in mid-flight every thread of every process of the run
is read from /proc twice (utime + stime), and the sim time from hexa_suite's own status line
(2 Hz), so each figure is CPU milliseconds per second of sim time: split into each process's
main thread (the Python node: callbacks, physics, control, recording), Fast DDS's threads
(`dds.*`: shared-memory and UDP receive, events) and any other thread. On a machine of C cores
a flight whose processes together need M ms of CPU per sim second can fly at most
C * 1000 / M times real time; the last column says how near to that bound the run flew.

    bash scripts/benchmark.sh where [--vehicles 1 8 16] [--update BENCHMARKS.md]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import threading
import time
from collections import defaultdict
from pathlib import Path

from benchmark_scale import STATUS_TIME, head_commit, publish
from benchmark_tracking import cpu_model

from hexa_bench.bringup.processes import executable_path
from hexa_common.ros.domains import private_domain, ros_environment
from hexa_common.ros.processes import descendants

SECTION = '## Where the time goes (`benchmark.sh where`)'
TICK = os.sysconf('SC_CLK_TCK')  # /proc's CPU time unit, per second
PERIODS_PER_SIM_SECOND = 250  # the default control and publish rate
WINDOW_START, WINDOW_END = 2.0, 16.0  # s of waypoints' 22 s of sim time: past take-off, before the end
ROLES = (('dynamics_node', 'world'), ('controller_host', 'controllers'), ('controller_node', 'controllers'),
         ('bench_node', 'bench'), ('hexa_suite', 'hexa_suite'))


def _role(pid: int) -> str:
    try:
        command = Path(f'/proc/{pid}/cmdline').read_bytes().replace(b'\0', b' ').decode()
    except OSError:
        return 'gone'
    return next((role for program, role in ROLES if program in command), 'other')


def snapshot(root: int) -> dict[tuple[int, str], tuple[str, str, float]]:
    """Every thread below root: (pid, thread id) -> (process role, thread kind, CPU seconds so far)."""
    threads = {}
    for pid in descendants(root):
        role = _role(pid)
        for task in Path(f'/proc/{pid}/task').glob('*'):
            try:
                name = (task / 'comm').read_text().strip()
                fields = (task / 'stat').read_text().rsplit(')', 1)[1].split()
            except OSError:
                continue
            kind = 'main' if task.name == str(pid) else ('dds' if name.startswith('dds.') else 'other')
            threads[(pid, task.name)] = (role, kind, (int(fields[11]) + int(fields[12])) / TICK)  # utime, stime
    return threads


def used_between(before: dict, after: dict) -> dict[tuple[str, str], float]:
    """CPU seconds per (role, kind) between two snapshots: each thread alive at the second, from its first
    reading (0 for a thread started in between); a thread gone by then is not counted."""
    used: dict[tuple[str, str], float] = defaultdict(float)
    for key, (role, kind, seconds) in after.items():
        used[(role, kind)] += seconds - (before[key][2] if key in before else 0.0)
    return used


def where(vehicles: int, folder: Path, window: float) -> dict:
    """One flight's CPU per sim second by (role, thread kind), its real-time factor over the window."""
    with private_domain() as domain:
        process = subprocess.Popen([executable_path('hexa_bench', 'hexa_suite'), 'waypoints', '--vehicles',
                                    str(vehicles), '--no-figures', '--domain-id', str(domain), '--output',
                                    str(folder / f'n{vehicles}')],
                                   env=ros_environment(domain), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        sim = [0.0]

        def follow() -> None:  # the status line is rewritten with '\r': read it in pieces, keep the newest time
            assert process.stderr is not None
            tail = ''
            while chunk := process.stderr.read1(4096).decode(errors='replace'):
                tail = (tail + chunk)[-400:]
                times = STATUS_TIME.findall(tail)
                if times:
                    sim[0] = float(times[-1])

        reader = threading.Thread(target=follow, daemon=True)
        reader.start()
        deadline = time.monotonic() + 300.0
        while sim[0] < WINDOW_START:  # past start-up and take-off: the loop at its pace
            if process.poll() is not None or time.monotonic() > deadline:
                raise SystemExit(f'benchmark_where: the flight of {vehicles} ended before it was under way')
            time.sleep(0.05)  # polling the status line, not synchronising
        wall0, sim0, before = time.monotonic(), sim[0], snapshot(process.pid)
        # Until sim time 16 s of the 22 (the flight still at its pace, every node up) or the wall window.
        while time.monotonic() - wall0 < window and sim[0] < WINDOW_END and process.poll() is None:
            time.sleep(0.05)
        wall1, sim1, after = time.monotonic(), sim[0], snapshot(process.pid)
        process.wait(timeout=600)
        reader.join(timeout=5.0)
    if process.returncode != 0:
        raise SystemExit(f'benchmark_where: the flight of {vehicles} failed (exit {process.returncode})')
    flown = sim1 - sim0
    if flown <= 0.0:
        raise SystemExit(f'benchmark_where: no sim time passed in the window of the flight of {vehicles}')
    per_sim_second = {key: 1000.0 * seconds / flown for key, seconds in used_between(before, after).items()}
    return {'vehicles': vehicles, 'rtf': flown / (wall1 - wall0), 'ms': per_sim_second}


def report(runs: list[dict]) -> list[str]:
    cores = os.cpu_count() or 1
    lines = [f'Written by `bash scripts/benchmark.sh where` at {head_commit()} on {time.strftime("%Y-%m-%d")}, '
             f'{cpu_model()}, {cores} CPUs: hexa_suite waypoints, lockstep, bench recording; CPU ms per second of '
             'sim time over a mid-flight window, each process as main thread + Fast DDS threads (+ others).']
    roles = [role for _, role in ROLES if role != 'other']
    for run in runs:
        n, ms = run['vehicles'], run['ms']
        total = sum(ms.values())
        lines.append(f'N = {n}: real-time factor {run["rtf"]:.2f}x; all processes {total:.0f} ms per sim s, so at '
                     f'most {cores * 1000.0 / total:.2f}x on {cores} cores (flew at '
                     f'{run["rtf"] / (cores * 1000.0 / total):.0%} of that)')
        for role in dict.fromkeys(roles):
            main, dds, other = (ms.get((role, kind), 0.0) for kind in ('main', 'dds', 'other'))
            if main + dds + other == 0.0:
                continue
            lines.append(f'  {role:12s} {main + dds + other:7.0f} ms = main {main:6.0f} + DDS {dds:5.0f} + other '
                         f'{other:4.0f}; per period {1000.0 * (main + dds + other) / PERIODS_PER_SIM_SECOND:6.0f} µs, '
                         f'per vehicle and period {1000.0 * (main + dds + other) / PERIODS_PER_SIM_SECOND / n:5.0f} µs')
    return lines


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--vehicles', type=int, nargs='+', default=[1, 8, 16])
    parser.add_argument('--window', type=float, default=30.0, help='most wall s measured in each flight')
    parser.add_argument('--update', type=Path, help="replace this benchmark's section in a Markdown file")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        runs = []
        for n in args.vehicles:
            runs.append(where(n, Path(folder), args.window))
            print(f'N = {n}: {runs[-1]["rtf"]:.2f}x real time', file=sys.stderr, flush=True)
    return publish(report(runs), SECTION, args.update)


if __name__ == '__main__':
    sys.exit(main())
