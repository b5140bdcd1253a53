#!/usr/bin/env python3
"""Many vehicles in one world: its physics for 1 to 100 vehicles, and `hexa_suite waypoints` for N = 1 to 32.

First the world's physics alone, in this process (no ROS): the cost per vehicle-step of
`World.advance` for 1 to 100 vehicles on each core (compiled and Python), and the growth
exponent of the world's cost against N fitted over them (1.0 = linear). Then, for each N,
the suite as a user runs it, in lockstep with the bench recording: the wall time of the
flight, its real-time factor (the 8- and 16-vehicle worlds have a target: at least 1x), the total
memory of every process of the run (PSS, sampled every 0.5 s, the peak; RSS beside it; the count of
processes it summed, hexa_suite and each node, is printed beside them),
the share of every vehicle's states the bag holds, the worst settled RMS position error and
the teardown time. The real-time factor is the world's while it steps: sim time over wall time
between hexa_suite's 2 Hz status lines from 1 s of sim time to the last before the end, as a
simulator's real-time factor is read. The flight phase (from the last node launched, the world,
to the bench holding the end) also pays for the world's start-up and discovery, about a second,
and the end's reports: its sim time over its wall time is printed beside it. N = 1 is the
baseline of the same run; N = 8 and N = 16, the targets', are flown three times each and judged
by their medians (#31: 16 vehicles at real time); N = 32 is flown once, for the curve. Timings
are noisy: this is a benchmark, not a test.

    bash scripts/benchmark.sh scale                     # print
    bash scripts/benchmark.sh scale --update BENCHMARKS.md   # and replace its section there
"""

from __future__ import annotations

import argparse
import json
import re
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

from hexa_bench.bringup.processes import executable_path
from hexa_common.core.vehicle import VehicleParameters
from hexa_common.ros.domains import private_domain, ros_environment
from hexa_common.ros.processes import descendants
from hexa_dynamics.physics.simulation import Simulator
from hexa_dynamics.physics.vehicle_setup import VehicleSetup
from hexa_dynamics.physics.world import World
from hexa_dynamics.physics.world_parameters import CORES, WorldParameters

COUNTS = (1, 2, 4, 8, 16, 32)
TARGET_NS = (8, 16)  # the worlds with a real-time target, flown --repeats times each: the verdict takes the median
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


STATUS_TIME = re.compile(r't = +([0-9.]+) s')
STEADY_FROM = 1.0  # s of sim time: the world has been stepping for a while


def _follow(process: subprocess.Popen) -> tuple[str, list[tuple[float, float]]]:
    """hexa_suite's output until it exits, and (wall, sim time) of each status line as it came."""
    assert process.stdout is not None
    pieces, status, carry = [], [], ''
    while chunk := process.stdout.read1(4096):
        now = time.monotonic()
        text = chunk.decode(errors='replace')
        pieces.append(text)
        found = list(STATUS_TIME.finditer(carry + text))  # a line cut between two reads is read whole
        status += [(now, float(match.group(1))) for match in found]
        carry = (carry + text)[found[-1].end():] if found else (carry + text)[-200:]
    process.wait()
    return ''.join(pieces), status


def stepping_rtf(status: list[tuple[float, float]], duration: float) -> float:
    """Sim time over wall time between the status lines from STEADY_FROM to the last before the end; NaN
    when fewer than two lie there (a flight too short for a 2 Hz line to time it)."""
    steady = [(wall, sim) for wall, sim in status if STEADY_FROM <= sim < duration - 1e-6]
    if len(steady) < 2 or steady[-1][0] <= steady[0][0]:
        return float('nan')
    return (steady[-1][1] - steady[0][1]) / (steady[-1][0] - steady[0][0])


def fly(vehicles: int, folder: Path) -> dict:
    """One run of waypoints with this many vehicles; its figures."""
    folder.mkdir(parents=True, exist_ok=True)
    output = folder / f'n{vehicles}'
    with private_domain() as domain:
        started = time.monotonic()
        process = subprocess.Popen([executable_path('hexa_bench', 'hexa_suite'), 'waypoints', '--vehicles',
                                    str(vehicles), '--no-figures', '--domain-id', str(domain), '--output',
                                    str(output)],
                                   env=ros_environment(domain), stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
        peak = [0.0, 0.0, 0]  # PSS, RSS, the processes they were summed over

        def sample() -> None:
            while process.poll() is None:
                sampled = descendants(process.pid)
                pss, rss = memory_mb(sampled)
                if pss > peak[0]:
                    peak[:] = [pss, rss, len(sampled)]
                time.sleep(0.5)  # sampling interval, not synchronisation

        sampler = threading.Thread(target=sample, daemon=True)
        sampler.start()
        log, status = _follow(process)
        sampler.join()
        wall = time.monotonic() - started
    summary = json.loads((output / 'summary.json').read_text())
    kept = [r['recorded'][name] / r['published'][name] for r in summary['vehicles'].values()
            for name in r['recorded'] if r['published'].get(name)]
    timing = summary['timing_s']
    return {'vehicles': vehicles, 'exit': process.returncode, 'wall': wall, 'flight': timing['flight'],
            'teardown': timing['teardown'], 'rtf': stepping_rtf(status, summary['duration_s']),
            'rtf_flight': summary['duration_s'] / timing['flight'],
            'pss': peak[0], 'rss': peak[1], 'processes': peak[2], 'kept_min': min(kept) if kept else 0.0,
            'rms_max': max(r['settled_rms_error_m'] for r in summary['vehicles'].values()),
            'problems': summary['problems'], 'log_tail': log[-600:]}


PHYSICS_COUNTS = (1, 2, 5, 10, 20, 50, 100)


def physics_scale(periods: int = 250) -> list[str]:
    """Cost per vehicle-step of one world's physics for 1 to 100 hovering vehicles, per core, and its growth."""
    settings = {core: WorldParameters(physics_core=core, command_timeout=0.0) for core in CORES}
    hover = VehicleParameters().hover_rotor_speed
    lines = [f'{"N":>4} ' + ' '.join(f'{core + " µs/vehicle-step":>26}' for core in CORES)]
    costs: dict[str, list[float]] = {core: [] for core in CORES}
    for n in PHYSICS_COUNTS:
        row = []
        for core in CORES:  # alternating, so a slow spell of the machine hits both
            world_settings = settings[core]
            vehicles = {f'/hexa{k + 1}': Simulator(VehicleParameters(), VehicleSetup(initial_position=(2.0 * k, 0.0,
                                                                                                  5.0)), world_settings)
                        for k in range(n)}
            for sim in vehicles.values():
                sim.submit([], [hover] * sim.vehicle.rotor_count)
            world = World(world_settings, vehicles)
            world.advance(world_settings.steps_per_publish)  # warm
            count = max(1, periods // n) if core == 'python' else periods
            started = time.perf_counter()
            for _ in range(count):
                world.advance(world_settings.steps_per_publish)
            per = (time.perf_counter() - started) / (count * world_settings.steps_per_publish * n) * 1e6
            costs[core].append(per)
            row.append(f'{per:26.3f}')
        lines.append(f'{n:4d} ' + ' '.join(row))
    for core in CORES:
        totals = [c * n for c, n in zip(costs[core], PHYSICS_COUNTS)]
        exponent = float(np.polyfit(np.log(PHYSICS_COUNTS), np.log(totals), 1)[0])
        lines.append(f'{core}: the world\'s cost grows as N^{exponent:.3f} from 1 to {PHYSICS_COUNTS[-1]} vehicles '
                     f'({costs[core][0]:.3f} µs per vehicle-step alone, {costs[core][-1]:.3f} with '
                     f'{PHYSICS_COUNTS[-1]})')
    return lines


def report(runs: list[dict]) -> tuple[list[str], list[str]]:
    lines = [f'{"N":>3} {"exit":>4} {"wall s":>7} {"flight s":>8} {"flight RTF":>10} {"RTF":>6} {"PSS MB":>7} '
             f'{"RSS MB":>7} {"states kept":>11} {"worst RMS m":>11} {"teardown s":>10} {"processes":>9}']
    for r in runs:
        lines.append(f'{r["vehicles"]:3d} {r["exit"]:4d} {r["wall"]:7.1f} {r["flight"]:8.1f} '
                     f'{r["rtf_flight"]:9.2f}x {r["rtf"]:5.2f}x '
                     f'{r["pss"]:7.0f} {r["rss"]:7.0f} {100 * r["kept_min"]:10.1f}% {r["rms_max"]:11.4f} '
                     f'{r["teardown"]:10.1f} {r["processes"]:9d}')
        lines += [f'    FAILED: {p}' for p in r['problems']]
    by_n = {r['vehicles']: r for r in runs}
    verdicts = []
    for target in TARGET_NS:
        targeted = [r['rtf'] for r in runs if r['vehicles'] == target]
        if targeted:
            median = statistics.median(targeted)
            flight = statistics.median(r['rtf_flight'] for r in runs if r['vehicles'] == target)
            verdicts.append(f'{"PASS" if median >= 1.0 else "FAIL"}: the world of {target} vehicles, lockstep with '
                            f'the bench recording: real-time factor {median:.2f}x while it steps, the median of '
                            f'{len(targeted)} runs ({min(targeted):.2f}-{max(targeted):.2f}x; target >= 1x; its '
                            f'flight phase, start-up and end included: {flight:.2f}x; same run, N = 1: '
                            f'{by_n[1]["rtf"] if 1 in by_n else float("nan"):.2f}x)')
    for n in sorted({*TARGET_NS, *(n for n in by_n if n > max(TARGET_NS))}):
        flown = [r for r in runs if r['vehicles'] == n]
        if flown:
            worst = max(flown, key=lambda r: (r['exit'] != 0, -r['kept_min'], r['rms_max']))
            ok = all(r['exit'] == 0 and r['kept_min'] == 1.0 and r['rms_max'] < 0.05 for r in flown)
            verdicts.append(f'{"PASS" if ok else "FAIL"}: waypoints N = {n}, the worst of {len(flown)} run(s): exit '
                            f'{worst["exit"]}, {100 * worst["kept_min"]:.1f}% of every vehicle\'s states recorded, '
                            f'worst settled RMS {100 * worst["rms_max"]:.2f} cm (targets: exit 0, 100 %, < 5 cm)')
    if 1 in by_n and 16 in by_n:
        per = (by_n[16]['pss'] - by_n[1]['pss']) / 15
        verdicts.append(f'{"PASS" if per <= 80.0 else "FAIL"}: memory per added vehicle (PSS at N = 16 - PSS at '
                        f'N = 1) / 15 = {per:.1f} MB (target <= 80 MB; same run, N = 1: {by_n[1]["pss"]:.0f} MB)')
        verdicts.append(f'{"PASS" if by_n[16]["teardown"] < 10.0 else "FAIL"}: teardown at N = 16 '
                        f'{by_n[16]["teardown"]:.1f} s (target < 10 s; same run, N = 1: {by_n[1]["teardown"]:.1f} s)')
    return lines, verdicts


def update(path: Path, heading: str, body: str) -> None:
    """Replace (or append) one benchmark's section, under its heading, of a Markdown file."""
    text = path.read_text() if path.exists() else '# Benchmarks\n'
    section = f'{heading}\n\n{body}\n'
    pattern = re.compile(rf'{re.escape(heading)}\n.*?(?=\n## |\Z)', re.S)
    text = pattern.sub(lambda _m: section.rstrip('\n'), text) if pattern.search(text) else \
        text.rstrip('\n') + '\n\n' + section
    path.write_text(text if text.endswith('\n') else text + '\n')


def head_commit() -> str:
    """The commit the figures come from (the work tree's HEAD), short."""
    return subprocess.run(['git', 'rev-parse', '--short', 'HEAD'], cwd=Path(__file__).resolve().parent,
                          capture_output=True, text=True, check=False).stdout.strip() or 'unknown'


def publish(lines: list[str], heading: str, path: Path | None) -> int:
    """Print a benchmark's lines as one block and, given a Markdown file, replace its section there."""
    body = '\n'.join(['```', *lines, '```'])
    print(body)
    if path is not None:
        update(path, heading, body)
    return 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--vehicles', type=int, nargs='+', default=list(COUNTS))
    parser.add_argument('--update', type=Path, help='replace this benchmark\'s section in a Markdown file')
    parser.add_argument('--repeats', type=int, default=3, help=f'runs of each N in {TARGET_NS} (default 3)')
    args = parser.parse_args()
    physics = physics_scale()
    print('\n'.join(physics), flush=True)
    with tempfile.TemporaryDirectory() as folder:
        runs = []
        for n in args.vehicles:
            for repeat in range(args.repeats if n in TARGET_NS else 1):
                runs.append(fly(n, Path(folder) / f'run{repeat}'))
                print(f'N = {n}: done in {runs[-1]["wall"]:.1f} s', file=sys.stderr, flush=True)
    lines, verdicts = report(runs)
    body = '\n'.join([f'Written by `bash scripts/benchmark.sh scale` at {head_commit()} on '
                      f'{time.strftime("%Y-%m-%d")}. The world\'s physics alone, in one process, hovering vehicles:',
                      '', '```', *physics, '```', '',
                      '`hexa_suite waypoints --vehicles N` in lockstep (22 s of sim time): one dynamics world, '
                      'one bench, and the controllers (a controller_node for N = 1, one controller_host with a '
                      'node per vehicle from N = 2). RTF is the world\'s real-time factor while it steps (sim '
                      'time over wall time between hexa_suite\'s status lines from 1 s of sim time to the last '
                      'before the end); flight RTF is the whole flight phase\'s, which also pays for the world\'s '
                      'start-up and discovery and the end\'s reports. Memory is the peak total over every process '
                      'of the run.', '',
                      '```', *lines, *verdicts, '```'])
    print(body)
    if args.update:
        update(args.update, SECTION, body)
        print(f'updated {args.update}')
    return 0 if all(v.startswith('PASS') for v in verdicts) else 1


if __name__ == '__main__':
    sys.exit(main())
