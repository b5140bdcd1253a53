#!/usr/bin/env python3
"""The peak memory of the `hexa_suite` process itself, against the number of vehicles and the flight's length.

hexa_suite starts the nodes, follows the flight and then makes its summary and figures from
the bag. It reads the bag once, a message at a time (`flight_summary.StampTally`,
`FlightTrack`; flight.png thins each track), so its memory should not grow with vehicles ×
duration. Measured as the suite's own peak resident set (getrusage RUSAGE_SELF at its exit,
the nodes not included) for 1 vehicle and 16 vehicles hovering 10 s, the same run's
baselines (their difference is what each vehicle of the graph costs, whatever the flight's
length), and for 16 vehicles and 60 s; then, on that 16-vehicle bag, the summary alone against what it did
before (every odometry message deserialised and held, and a set of every stamp), each in a
fresh process. Timings and memory vary between machines: this is a benchmark, not a test.

    bash scripts/benchmark.sh memory [--vehicles 16] [--seconds 60]
"""

from __future__ import annotations

import argparse
import json
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from benchmark_scale import head_commit, update

from hexa_common.ros.domains import private_domain, ros_environment

SECTION = "## The suite's own memory (`benchmark.sh memory`)"
TARGET_RATIO = 1.1  # 16 vehicles x 60 s against 16 x 10 s: the flight's length costs no memory

_SUITE = '''import atexit, resource, sys
peak = sys.argv.pop(1)  # the file for the peak; the rest is hexa_suite's command line
atexit.register(lambda: open(peak, 'w').write(str(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)))
from hexa_bench.entry import hexa_suite
sys.exit(hexa_suite())
'''

_SUMMARY = '''import json, resource, sys
from pathlib import Path
from hexa_bench.bringup.flight_summary import summarise
from hexa_bench.bringup.graph import flown_vehicles
from hexa_bench.bringup.scenario import load
output, way = Path(sys.argv[1]), sys.argv[2]
scenario = load(Path(sys.argv[3]))
flown = flown_vehicles(scenario, int(sys.argv[4]))
world = json.loads((output / 'world_counts.json').read_text())
if way == 'streamed':
    summarise(scenario, flown, output / 'recording' / 'bag', world, lockstep=True, strict=False)
else:  # what the summary did at 39f2c2f: every odometry deserialised and held, a set of every stamp
    from rosbags.highlevel import AnyReader
    from hexa_bench.recording.recorder import TYPESTORE, recording_parts
    from hexa_common.ros.cdr.layout import serialized_stamp_ns
    counts, odometry = {}, {}
    with AnyReader(recording_parts(output / 'recording' / 'bag'), default_typestore=TYPESTORE) as reader:
        for connection, _time, data in reader.messages():
            seen = counts.setdefault(connection.topic, set())
            stamp = serialized_stamp_ns(data)
            if stamp in seen:
                continue
            seen.add(stamp)
            if connection.topic.endswith('/odom'):
                odometry.setdefault(connection.topic, []).append(reader.deserialize(data, connection.msgtype))
print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)
'''


def hover(seconds: float) -> str:
    return (f'description: hover for the memory benchmark\nduration: {seconds:g}\nmode: position\n'
            'setpoints:\n  - {t: 0.0, position: [0.0, 0.0, 1.0]}\n  - {t: 2.0, position: [0.5, 0.0, 1.5]}\n')


def fly(folder: Path, vehicles: int, seconds: float) -> dict:
    """One lockstep hover; the suite's own peak resident memory, MB, and the run's figures."""
    scenario = folder / f'hover_{vehicles}x{seconds:g}.yaml'
    scenario.write_text(hover(seconds))
    output, peak_file = folder / f'run_{vehicles}x{seconds:g}', folder / f'peak_{vehicles}x{seconds:g}'
    with private_domain() as domain:
        started = time.monotonic()
        result = subprocess.run([sys.executable, '-c', _SUITE, str(peak_file), str(scenario), '--vehicles',
                                 str(vehicles), '--quiet', '--domain-id', str(domain), '--output', str(output)],
                                env=ros_environment(domain), capture_output=True, text=True, check=False)
        wall = time.monotonic() - started
    summary = json.loads((output / 'summary.json').read_text())
    states = sum(v['recorded']['odom'] for v in summary['vehicles'].values())
    bag_mb = sum(f.stat().st_size for f in (output / 'recording' / 'bag').rglob('*') if f.is_file()) / 2**20
    # The world's counts as the suite heard them, for the summary-alone comparison below.
    (output / 'world_counts.json').write_text(json.dumps({v: {'states_published': str(r['published']['odom']),
                                                                  'command_stamps_accepted': str(
                                                                      r['published']['command/motor_speed']),
                                                                  'sim_time': str(r['sim_time_s'])}
                                                              for v, r in summary['vehicles'].items()}))
    return {'vehicles': vehicles, 'seconds': seconds, 'exit': result.returncode, 'wall': wall,
            'peak_mb': int(peak_file.read_text()) / 1024, 'states': states, 'bag_mb': bag_mb,
            'scenario': scenario, 'output': output, 'stderr': result.stderr[-1500:]}


def summary_alone(run: dict, way: str) -> float:
    """Peak resident memory, MB, of a fresh process that makes the summary of a run's bag one way."""
    result = subprocess.run([sys.executable, '-c', _SUMMARY, str(run['output']), way, str(run['scenario']),
                             str(run['vehicles'])], capture_output=True, text=True, check=True)
    return int(result.stdout.split()[-1]) / 1024


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--vehicles', type=int, default=16)
    parser.add_argument('--seconds', type=float, default=60.0)
    parser.add_argument('--update', type=Path, help="replace this benchmark's section in a Markdown file")
    args = parser.parse_args()
    commit = head_commit()
    with tempfile.TemporaryDirectory() as folder:
        runs = [fly(Path(folder), 1, 10.0), fly(Path(folder), args.vehicles, 10.0),
                fly(Path(folder), args.vehicles, args.seconds)]
        for run in runs:
            if run['exit'] != 0:
                print(f'FAIL: the {run["vehicles"]}-vehicle run exited {run["exit"]}:\n{run["stderr"]}')
                return 1
        big = runs[-1]
        streamed, held = summary_alone(big, 'streamed'), summary_alone(big, 'held')
    small, short = runs[0], runs[1]
    ratio = big['peak_mb'] / short['peak_mb']  # the same graph, six times the flight
    per_vehicle = (short['peak_mb'] - small['peak_mb']) / (short['vehicles'] - 1)
    lines = [f'Written by `bash scripts/benchmark.sh memory` on {time.strftime("%Y-%m-%d")} at {commit}, '
             f'{platform.processor() or platform.machine()}, Python {platform.python_version()}. Peak resident '
             'memory of the hexa_suite process alone (getrusage at its exit; the nodes are other processes), '
             'lockstep hovers:', '', '```',
             f'{"vehicles":>8} {"sim s":>6} {"states in bag":>13} {"bag MB":>7} {"wall s":>7} {"suite peak MB":>13}']
    lines += [f'{r["vehicles"]:8d} {r["seconds"]:6.0f} {r["states"]:13d} {r["bag_mb"]:7.1f} {r["wall"]:7.1f} '
              f'{r["peak_mb"]:13.1f}' for r in runs]
    lines += [f'the summary alone of the {big["vehicles"]}-vehicle bag, a fresh process each: read a message at a '
              f'time {streamed:.1f} MB; every odometry held, as at 39f2c2f: {held:.1f} MB ({held / streamed:.1f}x)',
              f'per vehicle of the graph (its topics\' endpoints, its setpoint publisher, its lines in flight.png): '
              f'{per_vehicle:.1f} MB, ({short["peak_mb"]:.0f} - {small["peak_mb"]:.0f}) / {short["vehicles"] - 1}',
              f'{"PASS" if ratio <= TARGET_RATIO else "FAIL"}: hexa_suite\'s peak for {big["vehicles"]} vehicles x '
              f'{big["seconds"]:g} s is {ratio:.2f}x its peak for {short["vehicles"]} x 10 s ({big["peak_mb"]:.0f} '
              f'vs {short["peak_mb"]:.0f} MB; target <= {TARGET_RATIO}x: no growth with the flight\'s length, so none '
              'with vehicles x duration)', '```']
    body = '\n'.join(lines)
    print(body)
    if args.update:
        update(args.update, SECTION, body)
        print(f'updated {args.update}')
    return 0 if ratio <= TARGET_RATIO else 1


if __name__ == '__main__':
    sys.exit(main())
