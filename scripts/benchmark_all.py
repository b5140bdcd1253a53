#!/usr/bin/env python3
"""Every speed and memory figure of the suite, with PASS/FAIL per target, into BENCHMARKS.md.

Runs every benchmark script, in one go: first those that replace their own section (scale,
memory, tracking, sensors, campaign, floor, two-hosts, where: `UPDATING`), then those whose output
becomes a section here (core, node, flood, private, wind, recovery: `CAPTURED`), then its
own: the closed loop in lockstep with the real controller (speed and the period broken
down), each node's memory after 60 s of sim time, a long free-running run for memory
growth, the wall time of the `demo` scenario and of the N = 1e6 study. The header names the
commit and the machine, and Targets holds every PASS/FAIL line of the run. Timings are
medians with their spread; ratios come from this run. Run it through
`bash scripts/benchmark.sh all`; it takes about an hour here (57 and 52 minutes in the last two runs) and
is not a test. Refresh BENCHMARKS.md with it whenever the physics step, the controller, the node loop or
message conversion changes (`benchmark.sh check` says when).
"""

from __future__ import annotations

import argparse
import json
import platform
import re
import statistics
import subprocess
import sys
import tempfile
import time
from importlib.metadata import version
from pathlib import Path

import numpy as np
import scipy
from benchmark_node import (
    LOOP_VARIANTS,
    VARIANT_LABELS,
    _watch_sim_time,
    anonymous_mb,
    latest_dynamics,
    measure_round_trip,
    resident_mb,
)
from benchmark_scale import head_commit
from benchmark_tracking import cpu_model
from check_benchmarks import fingerprint
from diagnostic_msgs.msg import DiagnosticArray

from hexa_bench.bringup.probe import RosProbe
from hexa_bench.bringup.processes import NodeProcess, executable_path
from hexa_common.ros.domains import private_domain

ROOT = Path(__file__).resolve().parents[1]
SCRIPTS = ROOT / 'scripts'


# Every benchmark script: those that replace their own section of BENCHMARKS.md, and those whose output this
# script writes as a section.
UPDATING = ('benchmark_scale.py', 'benchmark_suite_memory.py', 'benchmark_tracking.py', 'benchmark_sensors.py',
            'benchmark_campaign.py', 'benchmark_floor.py', 'benchmark_two_hosts.py', 'benchmark_where.py')
CAPTURED = (('benchmark_core.py', 'Core step and controller update (`benchmark.sh core`)'),
            ('benchmark_node.py', 'Dynamics node (`benchmark.sh node`)'),
            ('benchmark_flood.py', 'A flood of stale commands (`benchmark.sh flood`)'),
            ('benchmark_private_api.py', "What rclpy's private API buys (`benchmark.sh private`)"),
            ('benchmark_wind.py', 'In moving air (`benchmark.sh wind`)'),
            ('benchmark_bag_recovery.py', 'Bag recovery (`benchmark.sh recovery`)'))


def run_script(name: str, *args: str) -> tuple[str, list[str]]:
    result = subprocess.run([sys.executable, str(SCRIPTS / name), *args], capture_output=True, text=True,
                            check=False)
    verdicts = [line for line in result.stdout.splitlines() if line.startswith(('PASS', 'FAIL'))]
    if result.returncode != 0 and (not verdicts or 'Traceback' in result.stderr):
        # It stopped short (a FAIL alone exits 1 too, with its verdicts): what it would have written is not in
        # BENCHMARKS.md, and an UPDATING script's section there is still the last run's. Say so, in Targets.
        last = (result.stderr.strip().splitlines() or ['no output'])[-1][:200]
        print(f'benchmark_all: {name} did not finish (exit {result.returncode}):\n{result.stderr[-4000:]}',
              file=sys.stderr, flush=True)
        verdicts.append(f'FAIL: {name} did not finish (exit {result.returncode}: {last}); its section is not from '
                        'this run')
    return result.stdout.strip(), verdicts


def _loop_nodes(domain: int, folder: str, bench: bool, variant: str = 'lean_busy_wait') -> list[NodeProcess]:
    """Controller, bench if asked, then dynamics; `variant` is a key of LOOP_VARIANTS."""
    vehicle = str(ROOT / 'install/hexa_common/share/hexa_common/config/firefly.yaml')
    gains = str(ROOT / 'install/hexa_control/share/hexa_control/config/controller.yaml')
    executor, busy_wait = LOOP_VARIANTS[variant]
    environment = {'HEXA_EXECUTOR': executor}
    nodes = [NodeProcess('hexa_control', 'controller_node', domain,
                         ros_args=['--params-file', vehicle, '--params-file', gains],
                         parameters={'use_sim_time': True, 'busy_wait': busy_wait}, environment=environment)]
    if bench:
        nodes.append(NodeProcess('hexa_bench', 'bench_node', domain, parameters={
            'output_dir': f'{folder}/bench', 'vehicles': ['/'], 'use_sim_time': True}))
    nodes.append(NodeProcess('hexa_dynamics', 'dynamics_node', domain, ros_args=['--params-file', vehicle],
                             parameters={'lockstep': True, 'initial_position': [0.0, 0.0, 2.0],
                                         'busy_wait': busy_wait}, environment=environment))
    return nodes


def closed_loop(seconds: float, runs: int, variant: str = 'lean_busy_wait') -> list[dict]:
    """Lockstep dynamics with the real controller hovering at 2 m: speed and the period breakdown."""
    results = []
    for _ in range(runs):
        with private_domain() as domain, tempfile.TemporaryDirectory() as folder:
            probe = RosProbe(domain)
            nodes = _loop_nodes(domain, folder, bench=False, variant=variant)
            try:
                results.append(_watch_sim_time(probe, nodes[-1], seconds))
            finally:
                for node in reversed(nodes):
                    node.stop()
                probe.close()
    return results


def lockstep_against_ping_pong(blocks: int = 3, seconds: float = 6.0) -> tuple[list[str], list[str]]:
    """The wall time of one 4 ms control period of the closed loop against a bare rclpy ping-pong between two
    processes, timed in alternating blocks: as hexa_suite runs it (its busy-wait policy) and with every node
    parameter at its default."""
    # Not hexa_suite's loop: no bench, and hexa_suite gives no busy wait to 3 nodes on 2 cores (`benchmark.sh
    # floor` times the loop hexa_suite runs, against a ping-pong on this executor).
    policies = {'lean_busy_wait': 'controller and world alone, busy_wait 0.002',
                'lean': 'controller and world alone, every parameter at its default'}
    targets = {'lean_busy_wait': 1.0, 'lean': 1.3}
    pings: list[float] = []
    found: dict[str, list[dict]] = {name: [] for name in policies}
    for _ in range(blocks):
        pings.append(statistics.median(measure_round_trip(300)))
        for name, runs in found.items():
            runs.extend(closed_loop(seconds, 1, name))
    ping = statistics.median(pings)
    lines = [f'Lockstep closed loop against the machine\'s floor: a bare rclpy ping-pong between two processes, '
             f'median {ping:.0f} µs (block medians {", ".join(f"{p:.0f}" for p in pings)}), {blocks} alternating '
             f'blocks of {seconds:g} s each:']
    verdicts = []
    for name, label in policies.items():
        runs = sorted(found[name], key=lambda r: r['rtf'])
        middle = runs[len(runs) // 2]
        period = 4000.0 / middle['rtf']
        ratio = period / ping
        costs = middle['diagnostics']
        lines += [f'  {label}: {period:.0f} µs per period, {ratio:.2f}x the ping-pong, real-time factor '
                  f'{middle["rtf"]:.2f}x (range {runs[0]["rtf"]:.2f}-{runs[-1]["rtf"]:.2f})',
                  f'    per period, medians: physics {costs["lockstep_physics_median_us"]} µs, building and '
                  f'publishing {costs["lockstep_publish_median_us"]} µs, waiting for the controller '
                  f'{costs["lockstep_wait_median_us"]} µs']
        verdicts.append(f'{"PASS" if ratio <= targets[name] else "FAIL"}: lockstep period {label}: {ratio:.2f}x a '
                        f'bare rclpy ping-pong ({period:.0f} vs {ping:.0f} µs; real-time factor {middle["rtf"]:.2f}x; '
                        f'target <= {targets[name]:g}x)')
    return lines, verdicts


def memory_after_sixty_seconds() -> dict[str, tuple[float, float]]:
    """(Resident, anonymous) memory of dynamics, controller and a recording bench after 60 s of sim time, MB."""
    with private_domain() as domain, tempfile.TemporaryDirectory() as folder:
        probe = RosProbe(domain)
        nodes = _loop_nodes(domain, folder, bench=True)
        try:
            diagnostics = probe.subscribe('/diagnostics', DiagnosticArray, qos=10)
            probe.spin_until(lambda: float(latest_dynamics(diagnostics).get('sim_time', 0.0)) >= 60.0, 600.0,
                             '60 s of sim time', watch=nodes)
            return {node.name: (resident_mb(node.process.pid), anonymous_mb(node.process.pid)) for node in nodes}
        finally:
            for node in reversed(nodes):
                node.stop()
            probe.close()


def growth(minutes: float) -> tuple[float, float]:
    """RSS of a free-running dynamics node with its controller, after 1 minute and at the end."""
    with private_domain() as domain:
        probe = RosProbe(domain)
        vehicle = str(ROOT / 'install/hexa_common/share/hexa_common/config/firefly.yaml')
        nodes = [NodeProcess('hexa_control', 'controller_node', domain, ros_args=['--params-file', vehicle]),
                 NodeProcess('hexa_dynamics', 'dynamics_node', domain, ros_args=['--params-file', vehicle],
                             parameters={'initial_position': [0.0, 0.0, 2.0]})]
        try:
            start = time.monotonic()
            probe.spin_until(lambda: time.monotonic() - start > 60.0, 70.0, 'a minute', watch=nodes)
            early = resident_mb(nodes[1].process.pid)
            probe.spin_until(lambda: time.monotonic() - start > minutes * 60.0, minutes * 60.0 + 10.0,
                             f'{minutes} minutes', watch=nodes)
            return early, resident_mb(nodes[1].process.pid)
        finally:
            for node in nodes:
                node.stop()
            probe.close()


def timed(command: list[str]) -> float:
    started = time.monotonic()
    subprocess.run(command, check=True, capture_output=True)
    return time.monotonic() - started


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--output', type=Path, default=ROOT / 'BENCHMARKS.md')
    parser.add_argument('--growth-minutes', type=float, default=10.0)
    args = parser.parse_args()
    measured = fingerprint()  # the code as the run starts: what it measures (check_benchmarks compares it)
    sections, verdicts = [], []

    # The benchmarks that write their own section (--update) go first, into the file; the sections of this
    # script are written last, around them, with every verdict of the run in Targets.
    for script in UPDATING:
        print(f'benchmark_all: {script}', file=sys.stderr, flush=True)
        _, found = run_script(script, '--update', str(args.output))
        verdicts += found
    for script, title in CAPTURED:
        print(f'benchmark_all: {script}', file=sys.stderr, flush=True)
        text, found = run_script(script)
        sections.append((title, text))
        verdicts += found

    # Before (rclpy's SingleThreadedExecutor) and after (LeanExecutor, then with a busy wait),
    # interleaved in one run so that every variant sees the same machine.
    by_variant: dict[str, list[dict]] = {name: [] for name in LOOP_VARIANTS}
    for _ in range(3):
        for name, found_runs in by_variant.items():
            found_runs.extend(closed_loop(8.0, 1, name))
    floor_lines, floor_verdicts = lockstep_against_ping_pong()
    verdicts += floor_verdicts
    memory = memory_after_sixty_seconds()
    loop = []
    medians = {}
    for name, label in VARIANT_LABELS.items():
        found_runs = sorted(by_variant[name], key=lambda r: r['rtf'])
        middle = found_runs[len(found_runs) // 2]
        medians[name] = statistics.median(r['rtf'] for r in found_runs)
        loop += [f'Lockstep closed loop ({label}), dynamics and controller as processes, 1 kHz physics, 250 Hz '
                 f'control: real-time factor median {medians[name]:.2f}x over {len(found_runs)} runs '
                 f'(range {found_runs[0]["rtf"]:.2f}-{found_runs[-1]["rtf"]:.2f}), dynamics CPU {middle["cpu"]:.0%}',
                 f'  per period, medians of the middle run: physics '
                 f'{middle["diagnostics"]["lockstep_physics_median_us"]} µs, building and publishing '
                 f'{middle["diagnostics"]["lockstep_publish_median_us"]} µs, waiting for the controller '
                 f'{middle["diagnostics"]["lockstep_wait_median_us"]} µs']
    rtf = [r['rtf'] for r in by_variant['lean_busy_wait']]
    base = medians['single_threaded']
    loop += [f'  same run, against SingleThreadedExecutor: LeanExecutor {medians["lean"] / base:.2f}x, with the '
             f'busy wait {medians["lean_busy_wait"] / base:.2f}x',
             'Resident memory after 60 s of sim time (with the bench recording; in brackets the anonymous part, '
             'without mapped files such as shared libraries\' code): '
             + ', '.join(f'{n} {rss:.0f} MB ({anonymous:.0f} MB)' for n, (rss, anonymous) in memory.items())]
    verdicts.append(f'{"PASS" if statistics.median(rtf) >= 5.0 else "FAIL"}: closed-loop lockstep real-time factor '
                    f'{statistics.median(rtf):.2f}x >= 5x')
    largest = max(memory.values())
    verdicts.append(f'{"PASS" if largest[0] < 150.0 else "FAIL"}: largest node memory after 60 s of sim '
                    f'time {largest[0]:.0f} MB < 150 MB (resident; {largest[1]:.0f} MB of it anonymous)')
    early, late = growth(args.growth_minutes)
    loop.append(f'Free-running {args.growth_minutes:g} min: dynamics node {early:.1f} MB after 1 min, {late:.1f} MB '
                f'at the end (+{late - early:.1f} MB)')
    verdicts.append(f'{"PASS" if late - early < 5.0 else "FAIL"}: memory growth over {args.growth_minutes:g} min '
                    f'{late - early:.1f} MB < 5 MB')
    sections.append(('Closed loop and memory', '\n'.join(floor_lines + loop)))

    with tempfile.TemporaryDirectory() as folder:
        demo = timed([executable_path('hexa_bench', 'hexa_suite'), 'demo', '--quiet', '--output', f'{folder}/demo'])
        sweep = timed([executable_path('hexa_bench', 'bench_study'), '--output', f'{folder}/study'])
        study = json.loads(Path(folder, 'study', 'summary.json').read_text())
    compiled = study['compiled_wall_time_s']
    ratios = {name: statistics.median(study[key]) for name, key in (
        ('CPython', 'euler_over_quaternion_rk4_time'), ('compiled', 'compiled_euler_over_quaternion_rk4_time'))}
    sections.append(('The bench study', f'`hexa_suite demo` end to end: {demo:.1f} s of wall time\n'
                                         f'`bench_study` (N from 1e2 to 1e6 in CPython, to 1e7 compiled, 3 repeats): '
                                         f'{sweep:.1f} s of wall time, of which the compiled sweep {compiled:.1f} s\n'
                                         'Euler/quaternion time per step, median over N: '
                                         + ', '.join(f'{k} {v:.3f}' for k, v in ratios.items())))
    verdicts.append(f'{"PASS" if compiled < 60.0 else "FAIL"}: the study\'s compiled sweep to N = '
                    f'{study["compiled_points"][-1]:.0e} in {compiled:.1f} s (target < 60 s)')

    machine = (f'{platform.machine()}, {platform.processor() or "cpu"}, Python {platform.python_version()}, '
               f'numpy {np.__version__}, scipy {scipy.__version__}, rclpy {version("ros-jazzy-rclpy")}')
    lines = ['# Benchmarks', '', f'Written by `bash scripts/benchmark.sh all` at {head_commit()} '
             f'(measured code {measured}) on '
             f'{time.strftime("%Y-%m-%d")}: {cpu_model()}, {machine}. Each figure is a median over repeats, with '
             'its spread; each ratio comes from the same run. Rerun it after any change to the physics step, the '
             'controller, the node loop or message conversion: `bash scripts/benchmark.sh check` fails until then.', '',
             '## Targets', '', '```', *verdicts, '```', '']
    for title, body in sections:
        lines += [f'## {title}', '', '```', body, '```', '']
    # The UPDATING benchmarks wrote their own sections above: every section this script does not write is kept.
    earlier = args.output.read_text() if args.output.exists() else ''
    written = {'Targets', *(title for title, _ in sections)}
    kept = [found.group(0).rstrip() for found in re.finditer(r'^## (.*?)\n.*?(?=\n## |\Z)', earlier, re.S | re.M)
            if found.group(1) not in written]
    args.output.write_text('\n'.join(lines) + ''.join(f'\n{section}\n' for section in kept))
    print('\n'.join(verdicts))
    print(f'wrote {args.output}')
    return 0 if all(v.startswith('PASS') for v in verdicts) else 1


if __name__ == '__main__':
    sys.exit(main())
