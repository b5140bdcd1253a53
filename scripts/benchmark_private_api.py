#!/usr/bin/env python3
"""What rclpy's private API buys the suite: `hexa_suite waypoints --vehicles N` with and without each use.

Three configurations, flown in turn (interleaved, so a drift of the machine hits each alike),
in lockstep with the bench recording every state:
- private: as shipped: the lean executor (rclpy's wait set and guard conditions) and the
  controller host driving its controllers' clocks from one /clock subscription (`Node._time_source`);
- no shared clock: `HEXA_EXECUTOR=lean HEXA_RCLPY=stock`: the lean executor, but a /clock
  subscription per hosted controller (and no check of undeclared parameters);
- stock: `HEXA_RCLPY=stock`: rclpy's public API only, its SingleThreadedExecutor too.
The third private use, `Node._parameter_overrides` (a typo in a params file refused), costs and
buys no time: it runs once, before a node declares anything. Reported: the median real-time
factor of each over `--repeats` runs and the ratios between them, with the commit and machine;
each figure holds on the machine it was made on. Timings are noisy: a benchmark, not a test.

    bash scripts/benchmark.sh private [--vehicles 8] [--repeats 3]
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import tempfile
import time
from pathlib import Path

from benchmark_scale import fly, head_commit

ROOT = Path(__file__).resolve().parents[1]
CONFIGURATIONS = {
    'private': {},
    'no shared clock': {'HEXA_EXECUTOR': 'lean', 'HEXA_RCLPY': 'stock'},
    'stock': {'HEXA_RCLPY': 'stock'},
}


def _with_environment(extra: dict[str, str], run):
    saved = {name: os.environ.get(name) for name in ('HEXA_EXECUTOR', 'HEXA_RCLPY')}
    for name in saved:
        os.environ.pop(name, None)
    os.environ.update(extra)
    try:
        return run()
    finally:
        for name, value in saved.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--vehicles', type=int, default=8)
    parser.add_argument('--repeats', type=int, default=3)
    args = parser.parse_args()
    commit = head_commit()
    factors: dict[str, list[float]] = {name: [] for name in CONFIGURATIONS}
    failures = []
    with tempfile.TemporaryDirectory() as folder:
        for repeat in range(args.repeats):
            for name, extra in CONFIGURATIONS.items():
                run = _with_environment(extra, lambda n=name, r=repeat: fly(
                    args.vehicles, Path(folder) / f'{n.replace(" ", "_")}{r}'))
                if run['exit'] != 0 or run['kept_min'] < 1.0:
                    failures.append(f'{name}, run {repeat + 1}: exit {run["exit"]}, {run["kept_min"]:.3f} of the '
                                    f'states kept, {run["problems"]}')
                factors[name].append(run['rtf'])
                print(f'{name}, run {repeat + 1}: {run["rtf"]:.2f}x real time', file=sys.stderr, flush=True)
    median = {name: statistics.median(values) for name, values in factors.items()}
    print(f'Written by `bash scripts/benchmark.sh private` at {commit} on {time.strftime("%Y-%m-%d")}, '
          f'{platform.machine()} with {os.cpu_count()} CPUs: hexa_suite waypoints --vehicles {args.vehicles}, '
          f'lockstep, bench recording, median of {args.repeats} runs each, interleaved.')
    for name, values in factors.items():
        spread = ', '.join(f'{v:.2f}' for v in values)
        print(f'  {name:16s} {median[name]:.2f}x real time ({spread})')
    print(f'  the shared clock (Node._time_source) buys {median["private"] / median["no shared clock"]:.2f}x; '
          f'the lean executor (rclpy WaitSet, guard conditions) {median["no shared clock"] / median["stock"]:.2f}x; '
          f'both {median["private"] / median["stock"]:.2f}x over stock rclpy')
    for failure in failures:
        print(f'FAILED: {failure}')
    return 1 if failures else 0


if __name__ == '__main__':
    sys.exit(main())
