#!/usr/bin/env python3
"""One world across two hosts against the same flight on one: `hexa_suite waypoints --vehicles 2` both ways.

The second host is a network namespace joined to this one by a veth pair
(`hexa_bench.testing.other_host`; root only): the world runs there through `--world-prefix`,
the controllers, the bench and hexa_suite here, each host on a UDP-only profile that reaches
the other over the link (`hexa_common.ros.two_hosts`). The one-host run is hexa_suite as it
ships. Alternating blocks, so both see the same machine; real-time factors (sim time over the
flight's wall time, from summary.json) and their ratio, medians.

    bash scripts/benchmark.sh two-hosts                          # print
    bash scripts/benchmark.sh two-hosts --update BENCHMARKS.md   # and replace its section there
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from benchmark_scale import head_commit, publish
from benchmark_tracking import cpu_model

from hexa_bench.bringup.processes import executable_path
from hexa_bench.testing.other_host import OtherHostError, other_host
from hexa_common.ros.domains import private_domain, ros_environment
from hexa_common.ros.two_hosts import DISCOVERY_RANGE, two_hosts_profile

SECTION = '## One world across two hosts (`benchmark.sh two-hosts`)'
VEHICLES = 2


def fly(output: Path, environment: dict[str, str], *extra: str) -> float:
    """The real-time factor of one waypoints flight."""
    with private_domain() as domain:
        suite = executable_path('hexa_bench', 'hexa_suite')
        result = subprocess.run([suite, 'waypoints', '--vehicles', str(VEHICLES), '--quiet', '--no-figures',
                                 '--domain-id', str(domain), '--output', str(output), *extra],
                                env=ros_environment(domain) | environment, capture_output=True, text=True,
                                timeout=600, check=False)
    if result.returncode != 0:
        raise SystemExit(f'benchmark_two_hosts: the flight failed (exit {result.returncode}):\n{result.stderr[-2000:]}')
    summary = json.loads((output / 'summary.json').read_text())
    return summary['duration_s'] / summary['timing_s']['flight']


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--update', type=Path, help="replace this benchmark's section in a Markdown file")
    parser.add_argument('--blocks', type=int, default=3, help='alternating blocks (default 3)')
    args = parser.parse_args()
    one, two, crossed = [], [], []
    try:
        with other_host() as host, tempfile.TemporaryDirectory() as folder:
            here, there = Path(folder) / 'here.xml', Path(folder) / 'there.xml'
            here.write_text(two_hosts_profile(host.here, host.there))
            there.write_text(two_hosts_profile(host.there, host.here))
            split = {'FASTRTPS_DEFAULT_PROFILES_FILE': str(here), 'ROS_AUTOMATIC_DISCOVERY_RANGE': DISCOVERY_RANGE}
            prefix = f'ip netns exec {host.namespace} env FASTRTPS_DEFAULT_PROFILES_FILE={there}'
            for block in range(args.blocks):
                one.append(fly(Path(folder) / f'one{block}', {}))
                before = host.link_bytes()
                two.append(fly(Path(folder) / f'two{block}', split, '--world-prefix', prefix))
                crossed.append((host.link_bytes() - before) / 1e6)
                print(f'block {block + 1}: one host {one[-1]:.2f}x, two hosts {two[-1]:.2f}x real time',
                      file=sys.stderr, flush=True)
    except OtherHostError as reason:
        print(f'benchmark_two_hosts: {reason}', file=sys.stderr)
        return 1
    commit = head_commit()
    one_rtf, two_rtf = statistics.median(one), statistics.median(two)
    lines = [
        f'Written by `bash scripts/benchmark.sh two-hosts` at {commit} on {time.strftime("%Y-%m-%d")}, '
        f'{cpu_model()}, {os.cpu_count()} CPUs; {args.blocks} alternating blocks of hexa_suite waypoints '
        f'--vehicles {VEHICLES}, lockstep, the bench recording every state.',
        f'  one host (as shipped): real-time factor {one_rtf:.2f}x (blocks {", ".join(f"{r:.2f}" for r in one)})',
        f'  the world on the other host (a network namespace over a veth pair, UDP only): {two_rtf:.2f}x '
        f'(blocks {", ".join(f"{r:.2f}" for r in two)}), {statistics.median(crossed):.0f} MB over the link a flight',
        f'  two hosts fly at {two_rtf / one_rtf:.2f}x the speed of one (both hosts share these {os.cpu_count()} '
        'cores; test_two_hosts finds the two bags bit-identical)',
    ]
    return publish(lines, SECTION, args.update)


if __name__ == '__main__':
    sys.exit(main())
