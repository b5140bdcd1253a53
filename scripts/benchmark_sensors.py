"""Flying on measured data: the installed scenarios with the world's sensors on, against the truth.

Every flight is `hexa_suite` in lockstep over real topics, seeded, so each figure reproduces exactly on
a machine that rounds alike:

  tracking      `hover` and `waypoints`, each layout, on ground-truth sensors (the baseline, same run)
                and on the default sensors (RotorS's ADIS16448 IMU, odometry of 1 cm, 1 mrad, 1 mm/s and
                0.1 mrad/s per axis, every period, no delay), and on that odometry 4 periods (16 ms) late:
                settled RMS position error, measured against the truth
  rotor fault   `rotor-failure` (rotor 1 of each layout stops at 8 s) on the truth and on the default
                sensors: the controller's detection latency and the peak altitude loss
  no false stop a 60 s hover of each layout on the default sensors: the controller must find no failed
                rotor from noise alone

    bash scripts/benchmark.sh sensors --update BENCHMARKS.md   # and replace its section there

A benchmark, not a test; test_suite and test_vehicle_sensors assert the sensors' behaviour.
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

import yaml
from benchmark_scale import head_commit, update
from benchmark_tracking import cpu_model

from hexa_bench.bringup.graph import share
from hexa_bench.bringup.processes import executable_path
from hexa_common.ros.domains import private_domain, ros_environment

ROOT = Path(__file__).resolve().parents[1]
SECTION = '## Flying on measured data (`benchmark.sh sensors`)'
LAYOUTS = ('firefly.yaml', 'firefly_ppnnpn.yaml')
SENSORS = {'truth': None, 'default sensors': {'seed': 1},
           'odometry 16 ms late': {'seed': 1, 'odometry': {'delay_steps': 16}}}


def fly(scenario: dict, folder: Path, name: str, may_fail: bool = False) -> dict:
    """One hexa_suite run of a scenario written into folder; its summary.json (a failed run stops the
    benchmark unless it may fail, as a false alarm fails one)."""
    path = folder / f'{name}.yaml'
    path.write_text(yaml.safe_dump(scenario, sort_keys=False))
    with private_domain() as domain_id:
        result = subprocess.run([str(executable_path('hexa_bench', 'hexa_suite')), str(path), '--output',
                                 str(folder / name), '--domain-id', str(domain_id), '--quiet', '--no-figures'],
                                env=ros_environment(domain_id), capture_output=True, text=True, timeout=900,
                                check=False)
    if result.returncode != 0 and not may_fail:
        raise SystemExit(f'benchmark_sensors: {name} failed:\n{result.stdout}\n{result.stderr}')
    return json.loads((folder / name / 'summary.json').read_text())


def installed(name: str, **changes: object) -> dict:
    scenario = yaml.safe_load((share('hexa_bench', 'scenarios') / f'{name}.yaml').read_text())
    scenario.update(changes)
    return {k: v for k, v in scenario.items() if v is not None}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--update', type=Path, help='replace this benchmark\'s section in a Markdown file')
    args = parser.parse_args()
    commit = head_commit()
    lines = [f'Written by `bash scripts/benchmark.sh sensors` at {commit} on {time.strftime("%Y-%m-%d")}, '
             f'{cpu_model()}, {os.cpu_count()} CPUs. hexa_suite in lockstep; errors against the truth.',
             '| layout | sensors | hover settled RMS, cm | waypoints settled RMS, cm |', '|---|---|---|---|']
    verdicts = []
    with tempfile.TemporaryDirectory() as scratch:
        folder = Path(scratch)
        for layout in LAYOUTS:
            for label, sensors in SENSORS.items():
                figures = []
                for scenario in ('hover', 'waypoints'):
                    run = fly(installed(scenario, vehicle=layout, sensors=sensors), folder,
                              f'{scenario}-{layout[:-5]}-{len(figures)}-{label.split()[0]}')
                    figures.append(run['vehicles']['/hexa1']['settled_rms_error_m'] * 100)
                lines.append(f'| {layout} | {label} | {figures[0]:.2f} | {figures[1]:.2f} |')
                print(lines[-1], file=sys.stderr, flush=True)
        lines += ['Rotor 1 stops at 8 s (`rotor-failure`, both layouts in one world):',
                  '| layout | sensors | found after, s | peak altitude loss, m |', '|---|---|---|---|']
        for label in ('truth', 'default sensors'):
            run = fly(installed('rotor-failure', sensors=SENSORS[label]), folder, f'failure-{label.split()[0]}')
            for namespace, layout in zip(('/hexa1', '/hexa2'), LAYOUTS):
                faults = run['vehicles'][namespace]['faults']
                lines.append(f'| {layout} | {label} | {faults["detection_latency_s"]:.3f} | '
                             f'{faults["peak_altitude_loss_m"]:.3f} |')
        for layout in LAYOUTS:
            hover = installed('hover', vehicle=layout, sensors=SENSORS['default sensors'], duration=60.0)
            run = fly(hover, folder, f'long-{layout[:-5]}', may_fail=True)
            false_alarms = [n for n in run['problems'] if 'declared a rotor failed' in n]
            verdicts.append(f'{"PASS" if not false_alarms else "FAIL"}: {layout}, 60 s hover on the default sensors: '
                            f'{"no rotor declared failed" if not false_alarms else "; ".join(false_alarms)}')
    body = '\n'.join(['```', *lines, *verdicts, '```'])
    print(body)
    if args.update:
        update(args.update, SECTION, body)
        print(f'updated {args.update}')
    return 0 if all(v.startswith('PASS') for v in verdicts) else 1


if __name__ == '__main__':
    sys.exit(main())
