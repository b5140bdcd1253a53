"""Trajectory tracking with and without feed-forward, and a controller of your own beside ours.

Every flight is `hexa_suite` in lockstep over real topics (deterministic: the figures reproduce
exactly on a machine that rounds alike):

  feed-forward   `figure-eight` (a ±2 m figure-eight at up to 2 m/s, twice round, its velocity and
                 acceleration sent and fed forward) against `figure-eight-positions` (the same points,
                 positions only): tracking RMS over the trajectory, and the ratio; #29's target is
                 <= 5 cm with feed-forward and at least 3x better than without
  your own       `waypoints` flown by ours and by examples/hexa_geometric_controller (Lee's SE(3)
                 controller, built here with colcon and started by hand, `--controller external`):
                 settled RMS and the largest error; both flight.png side by side in
                 docs/findings/tracking/ (with --figures)

    bash scripts/benchmark.sh tracking --update BENCHMARKS.md --figures   # replace its section, write the figures

A benchmark, not a test; the bounds are asserted by test_suite and test_external_controller.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from benchmark_scale import head_commit, update

from hexa_bench.bringup.graph import vehicle_path
from hexa_bench.bringup.processes import executable_path
from hexa_common.ros.domains import private_domain, ros_environment

ROOT = Path(__file__).resolve().parents[1]
SECTION = '## Trajectories and a controller of your own (`benchmark.sh tracking`)'
FIGURES = ROOT / 'docs' / 'findings' / 'tracking'


def suite(scenario: str, output: Path, *extra: str) -> dict:
    """One hexa_suite run on a private domain; its summary.json (a failed run stops the benchmark)."""
    with private_domain() as domain_id:
        result = subprocess.run([str(executable_path('hexa_bench', 'hexa_suite')), scenario, '--output', str(output),
                                 '--domain-id', str(domain_id), '--quiet', *extra],
                                env=ros_environment(domain_id), capture_output=True, text=True, timeout=900,
                                check=False)
    if result.returncode != 0:
        raise SystemExit(f'benchmark_tracking: hexa_suite {scenario} failed:\n{result.stdout}\n{result.stderr}')
    return json.loads((output / 'summary.json').read_text())['vehicles']['/hexa1']


def build_example(base: Path) -> tuple[Path, Path, Path]:
    """The example built with colcon into base: (its executable, its site-packages, its gains file)."""
    colcon = Path(sys.executable).parent / 'colcon'
    base.mkdir(parents=True, exist_ok=True)
    subprocess.run([str(colcon), '--log-base', str(base / 'log'), 'build', '--base-paths', str(ROOT / 'examples'),
                    '--packages-select', 'hexa_geometric_controller', '--build-base', str(base / 'build'),
                    '--install-base', str(base / 'install')], cwd=base, capture_output=True, timeout=300, check=True)
    prefix = base / 'install' / 'hexa_geometric_controller'
    site = prefix / 'lib' / f'python{sys.version_info.major}.{sys.version_info.minor}' / 'site-packages'
    return (prefix / 'lib' / 'hexa_geometric_controller' / 'geometric_controller', site,
            prefix / 'share' / 'hexa_geometric_controller' / 'config' / 'firefly_lee.yaml')


def fly_example(example: tuple[Path, Path, Path], output: Path) -> dict:
    """waypoints flown by the example controller, started as its README says, through --controller external."""
    executable, site, gains = example
    with private_domain() as domain_id:
        path = os.pathsep.join([str(site), os.environ.get('PYTHONPATH', '')])
        env = {**ros_environment(domain_id), 'PYTHONPATH': path}
        controller = subprocess.Popen(
            ['setpriv', '--pdeathsig', 'TERM', '--', str(executable), '--ros-args', '-r', '__ns:=/hexa1', '-p',
             'use_sim_time:=true', '--params-file', str(vehicle_path('firefly.yaml')), '--params-file', str(gains)],
            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            result = subprocess.run([str(executable_path('hexa_bench', 'hexa_suite')), 'waypoints', '--controller',
                                     'external', '--output', str(output), '--domain-id', str(domain_id), '--quiet'],
                                    env=env, capture_output=True, text=True, timeout=900, check=False)
        finally:
            controller.send_signal(signal.SIGINT)
            controller.wait(timeout=20)
    if result.returncode != 0:
        raise SystemExit(f'benchmark_tracking: the example on waypoints failed:\n{result.stdout}\n{result.stderr}')
    return json.loads((output / 'summary.json').read_text())['vehicles']['/hexa1']


def cpu_model() -> str:
    """The CPU the figures came from, as /proc/cpuinfo gives it: 'AMD EPYC (family 26, model 2, AVX-512)'.

    A VM's model name can be as bare as 'AMD EPYC' on CPUs years apart, and the ratios against numpy-heavy
    baselines move with them: on two such VMs RotorPy's step took 932 and 789 µs in a manoeuvre, ours the
    same both times (BENCHMARKS.md at d7fdca3, without AVX-512, and at fa85637, family 26 with it).
    """
    fields: dict[str, str] = {}
    for line in Path('/proc/cpuinfo').read_text().splitlines():
        key, _, value = line.partition(':')
        fields.setdefault(key.strip(), value.strip())  # the first processor's
    if 'model name' not in fields:
        return os.uname().machine
    vector = 'AVX-512' if 'avx512f' in fields.get('flags', '').split() else 'no AVX-512'
    family, model = fields.get('cpu family', '?'), fields.get('model', '?')
    return f'{fields["model name"]} (family {family}, model {model}, {vector})'


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--update', type=Path, help='replace this benchmark\'s section in a Markdown file')
    parser.add_argument('--figures', action='store_true', help=f'copy the flights\' flight.png into {FIGURES}')
    args = parser.parse_args()
    commit = head_commit()
    with tempfile.TemporaryDirectory() as folder:
        runs = Path(folder)
        fed = suite('figure-eight', runs / 'fed')
        plain = suite('figure-eight-positions', runs / 'plain')
        ours = suite('waypoints', runs / 'ours')
        lee = fly_example(build_example(runs / 'example'), runs / 'lee')
        if args.figures:
            FIGURES.mkdir(parents=True, exist_ok=True)
            for name, run in (('figure_eight_fed', 'fed'), ('figure_eight_positions', 'plain'),
                              ('waypoints_ours', 'ours'), ('waypoints_lee', 'lee')):
                shutil.copyfile(runs / run / 'flight.png', FIGURES / f'{name}.png')
    ratio = plain['tracking_rms_m'] / fed['tracking_rms_m']
    target = fed['tracking_rms_m'] <= 0.05 and ratio >= 3.0
    body = '\n'.join([
        '```',
        f'Written by `bash scripts/benchmark.sh tracking` at {commit} on {time.strftime("%Y-%m-%d")}, '
        f'{cpu_model()}, {os.cpu_count()} CPUs. hexa_suite in lockstep, one vehicle each.',
        '| scenario | reference | tracking RMS, cm |',
        '|---|---|---|',
        f'| figure-eight | velocity and acceleration fed forward | {fed["tracking_rms_m"] * 100:.2f} |',
        f'| figure-eight-positions | positions only | {plain["tracking_rms_m"] * 100:.2f} |',
        f'{"PASS" if target else "FAIL"}: feed-forward tracks to {fed["tracking_rms_m"] * 100:.2f} cm RMS, '
        f'{ratio:.1f}x closer than positions alone (target <= 5 cm and >= 3x)',
        '| waypoints, flown by | settled RMS, cm | final error, cm | largest tilt, deg |',
        '|---|---|---|---|',
        *(f'| {who} | {r["settled_rms_error_m"] * 100:.2f} | {r["final_position_error_m"] * 100:.2f} | '
          f'{r["peak_tilt_deg"]:.1f} |' for who, r in (('ours (hexa_control, PID cascade)', ours),
                                                       ('examples/hexa_geometric_controller (Lee SE(3))', lee))),
        '```', '',
        'The flights are deterministic (lockstep, still air): the figures reproduce exactly on any machine that '
        'rounds alike. `waypoints`, flown by ours (left) and by the example (right), and the figure-eight with '
        'and without feed-forward (`flight.png` of each run, written with `--figures`). Without feed-forward '
        'the vehicle lies near the path but behind the reference in time: the error it measures is that lag, '
        'which the reference\'s velocity and acceleration remove.', '',
        '![waypoints, ours](docs/findings/tracking/waypoints_ours.png) '
        '![waypoints, the example](docs/findings/tracking/waypoints_lee.png)', '',
        '![figure-eight, fed forward](docs/findings/tracking/figure_eight_fed.png) '
        '![figure-eight, positions only](docs/findings/tracking/figure_eight_positions.png)'])
    print(body)
    if args.update:
        update(args.update, SECTION, body)
        print(f'updated {args.update}')
    return 0 if target else 1


if __name__ == '__main__':
    sys.exit(main())
