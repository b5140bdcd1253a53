#!/usr/bin/env python3
"""Many vehicles in one world: `hexa_suite waypoints` in lockstep for N = 1, 2, 4, 8, 16.

For each N it runs the suite as a user does and reports the wall time of the flight, its
real-time factor, the total memory of every process of the run (PSS, sampled every 0.5 s,
the peak; RSS beside it), the share of every vehicle's states the bag holds, the worst
settled RMS position error and the teardown time. N = 1 is the baseline of the same run.
Timings are noisy: this is a benchmark, not a test.

    bash scripts/benchmark.sh scale                     # print
    bash scripts/benchmark.sh scale --update BENCHMARKS.md   # and replace its section there
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

from hexa_bench.bringup.processes import executable_path
from hexa_dynamics.ros.domains import private_domain, ros_environment
from hexa_dynamics.ros.process_table import descendants

COUNTS = (1, 2, 4, 8, 16)
SECTION = '## Many vehicles in one world (`benchmark.sh scale`)'


def memory_mb(pids: list[int]) -> tuple[float, float]:
    """Total PSS and RSS of the processes, MB."""
    pss = rss = 0
    for pid in pids:
        try:
            text = Path(f'/proc/{pid}/smaps_rollup').read_text()
        except OSError:
            continue
        pss += int(re.search(r'^Pss:\s+(\d+)', text, re.M).group(1))
        rss += int(re.search(r'^Rss:\s+(\d+)', text, re.M).group(1))
    return pss / 1024, rss / 1024


def fly(vehicles: int, folder: Path) -> dict:
    """One run of waypoints with this many vehicles; its figures."""
    output = folder / f'n{vehicles}'
    with private_domain() as domain:
        started = time.monotonic()
        process = subprocess.Popen([executable_path('hexa_bench', 'hexa_suite'), 'waypoints', '--vehicles',
                                    str(vehicles), '--quiet', '--domain-id', str(domain), '--output', str(output)],
                                   env=ros_environment(domain), stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                   text=True)
        peak = [0.0, 0.0]

        def sample() -> None:
            while process.poll() is None:
                pss, rss = memory_mb(descendants(process.pid))
                if pss > peak[0]:
                    peak[:] = [pss, rss]
                time.sleep(0.5)  # sampling interval, not synchronisation

        sampler = threading.Thread(target=sample, daemon=True)
        sampler.start()
        log, _ = process.communicate()
        sampler.join()
        wall = time.monotonic() - started
    summary = json.loads((output / 'summary.json').read_text())
    kept = [r['recorded'][name] / r['published'][name] for r in summary['vehicles'].values()
            for name in r['recorded'] if r['published'].get(name)]
    timing = summary['timing_s']
    return {'vehicles': vehicles, 'exit': process.returncode, 'wall': wall, 'flight': timing['flight'],
            'teardown': timing['teardown'], 'rtf': summary['duration_s'] / timing['flight'],
            'pss': peak[0], 'rss': peak[1], 'kept_min': min(kept) if kept else 0.0,
            'rms_max': max(r['settled_rms_error_m'] for r in summary['vehicles'].values()),
            'problems': summary['problems'], 'log_tail': log[-600:]}


def report(runs: list[dict]) -> tuple[list[str], list[str]]:
    lines = [f'{"N":>3} {"exit":>4} {"wall s":>7} {"flight s":>8} {"RTF":>6} {"PSS MB":>7} {"RSS MB":>7} '
             f'{"states kept":>11} {"worst RMS m":>11} {"teardown s":>10}']
    for r in runs:
        lines.append(f'{r["vehicles"]:3d} {r["exit"]:4d} {r["wall"]:7.1f} {r["flight"]:8.1f} {r["rtf"]:5.2f}x '
                     f'{r["pss"]:7.0f} {r["rss"]:7.0f} {100 * r["kept_min"]:10.1f}% {r["rms_max"]:11.4f} '
                     f'{r["teardown"]:10.1f}')
        lines += [f'    FAILED: {p}' for p in r['problems']]
    by_n = {r['vehicles']: r for r in runs}
    verdicts = []
    for n in (8, 16):
        if n in by_n:
            r = by_n[n]
            ok = r['exit'] == 0 and r['kept_min'] == 1.0 and r['rms_max'] < 0.05
            verdicts.append(f'{"PASS" if ok else "FAIL"}: waypoints N = {n}: exit {r["exit"]}, '
                            f'{100 * r["kept_min"]:.1f}% of every vehicle\'s states recorded, worst settled RMS '
                            f'{100 * r["rms_max"]:.2f} cm (targets: exit 0, 100 %, < 5 cm)')
    if 1 in by_n and 16 in by_n:
        per = (by_n[16]['pss'] - by_n[1]['pss']) / 15
        verdicts.append(f'{"PASS" if per <= 80.0 else "FAIL"}: memory per added vehicle (PSS at N = 16 - PSS at '
                        f'N = 1) / 15 = {per:.1f} MB (target <= 80 MB; same run, N = 1: {by_n[1]["pss"]:.0f} MB)')
        verdicts.append(f'{"PASS" if by_n[16]["teardown"] < 10.0 else "FAIL"}: teardown at N = 16 '
                        f'{by_n[16]["teardown"]:.1f} s (target < 10 s; same run, N = 1: {by_n[1]["teardown"]:.1f} s)')
    return lines, verdicts


def update(path: Path, body: str) -> None:
    """Replace (or append) this benchmark's section of a Markdown file."""
    text = path.read_text() if path.exists() else '# Benchmarks\n'
    section = f'{SECTION}\n\n{body}\n'
    pattern = re.compile(rf'{re.escape(SECTION)}\n.*?(?=\n## |\Z)', re.S)
    text = pattern.sub(lambda _m: section.rstrip('\n'), text) if pattern.search(text) else \
        text.rstrip('\n') + '\n\n' + section
    path.write_text(text if text.endswith('\n') else text + '\n')


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--vehicles', type=int, nargs='+', default=list(COUNTS))
    parser.add_argument('--update', type=Path, help='replace this benchmark\'s section in a Markdown file')
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        runs = []
        for n in args.vehicles:
            runs.append(fly(n, Path(folder)))
            print(f'N = {n}: done in {runs[-1]["wall"]:.1f} s', file=sys.stderr, flush=True)
    lines, verdicts = report(runs)
    body = '\n'.join([f'Written by `bash scripts/benchmark.sh scale` on {time.strftime("%Y-%m-%d")}: '
                      '`hexa_suite waypoints --vehicles N` in lockstep (22 s of sim time), each vehicle with its '
                      'own controller process, one dynamics world and one bench. Memory is the peak total over '
                      'every process of the run.', '', '```', *lines, *verdicts, '```'])
    print(body)
    if args.update:
        update(args.update, body)
        print(f'updated {args.update}')
    return 0 if all(v.startswith('PASS') for v in verdicts) else 1


if __name__ == '__main__':
    sys.exit(main())
