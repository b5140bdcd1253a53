"""What a campaign costs: flights and simulated seconds per wall second on 1 and 2 workers, same run.

`hexa_campaign` with its embedded cluster, on a campaign of 20 s flights like the headline's (both
layouts, each rotor stopped at a drawn 6-10 s, still air and light turbulence in turn): first on one
worker, then on two, so the ratio is the scaling efficiency on this machine; then #30's target, 1,000
such flights on two workers in under 3 minutes, flown whole (not extrapolated).

    bash scripts/benchmark.sh campaign --update BENCHMARKS.md   # and replace its section there
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from benchmark_scale import head_commit, update
from benchmark_tracking import cpu_model

from hexa_bench.bringup.processes import executable_path

ROOT = Path(__file__).resolve().parents[1]
SECTION = '## Campaigns (`benchmark.sh campaign`)'
TARGET_FLIGHTS, TARGET_S = 1000, 180.0


def campaign_file(folder: Path, flights: int) -> Path:
    """A campaign of `flights` 20 s flights: 2 layouts x 6 rotors x 2 winds, repeats to the count asked."""
    repeats = max(1, round(flights / 24))
    path = folder / f'throughput-{flights}.yaml'
    path.write_text('description: throughput\nseed: 5\nduration: 20.0\naxes:\n'
                    '  vehicle: [firefly.yaml, firefly_ppnnpn.yaml]\n  rotor: [1, 2, 3, 4, 5, 6]\n'
                    '  turbulence: [none, light]\n  failure_time: {uniform: [6.0, 10.0]}\n'
                    f'  offset: {{uniform: [-0.2, 0.2]}}\n  repeats: {repeats}\n')
    return path


def fly(path: Path, output: Path, workers: int) -> tuple[int, float]:
    """(flights, wall s of the flying, from the campaign's own clock) of one hexa_campaign run."""
    result = subprocess.run([str(executable_path('hexa_bench', 'hexa_campaign')), str(path), '--output', str(output),
                             '--workers', str(workers), '--quiet', '--no-figures'], capture_output=True, text=True,
                            timeout=3600, check=False)
    if result.returncode != 0:
        raise SystemExit(f'benchmark_campaign: {path.name} on {workers} worker(s) failed:\n{result.stderr}')
    summary = json.loads((output / 'summary.json').read_text())
    return summary['flights'], summary['timing']['wall_s']


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--update', type=Path, help='replace this benchmark\'s section in a Markdown file')
    parser.add_argument('--flights', type=int, default=120, help='flights of the 1- and 2-worker runs (default 120)')
    args = parser.parse_args()
    commit = head_commit()
    lines = [f'Written by `bash scripts/benchmark.sh campaign` at {commit} on {time.strftime("%Y-%m-%d")}, '
             f'{cpu_model()}, {os.cpu_count()} CPUs. 20 s flights, half in still air, half in light turbulence.',
             '| workers | flights | wall s (start-up included) | flights/s | sim s per wall s |',
             '|---|---|---|---|---|']
    rates = {}
    with tempfile.TemporaryDirectory() as scratch:
        folder = Path(scratch)
        path = campaign_file(folder, args.flights)
        for workers in (1, 2):
            flights, wall = fly(path, folder / f'w{workers}', workers)
            rates[workers] = flights / wall
            rate = rates[workers]
            lines.append(f'| {workers} | {flights} | {wall:.1f} | {rate:.2f} | {rate * 20.0:.1f} |')
            print(lines[-1], file=sys.stderr, flush=True)
        lines.append(f'scaling efficiency, 2 workers: {rates[2] / (2 * rates[1]):.0%} of twice one worker\'s rate')
        flights, wall = fly(campaign_file(folder, TARGET_FLIGHTS), folder / 'target', 2)
    verdict = (f'{"PASS" if wall < TARGET_S else "FAIL"}: {flights} flights of 20 s on 2 workers in {wall:.0f} s '
               f'(target < {TARGET_S:.0f} s; same run, 1 worker: {rates[1]:.2f} flights/s)')
    body = '\n'.join(['```', *lines, verdict, '```'])
    print(body)
    if args.update:
        update(args.update, SECTION, body)
        print(f'updated {args.update}')
    return 0 if verdict.startswith('PASS') else 1


if __name__ == '__main__':
    sys.exit(main())
