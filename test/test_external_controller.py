"""examples/hexa_geometric_controller, a controller of a different design written against the documented
topics only: it imports nothing of ours, builds with colcon, keeps the lockstep contract, and flies the
`waypoints` scenario through `--controller external` to the bounds our own controller is held to; the
flights under two busy loops, as CI shares its cores."""

import ast
import os
import pathlib
import signal
import subprocess
import sys

import pytest
from test_suite import _suite, _summary

from hexa_bench.bringup.graph import vehicle_path
from hexa_bench.testing.conformance import check_controller
from hexa_common.ros.domains import ros_environment
from hexa_common.ros.processes import stop_child

ROOT = pathlib.Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / 'examples' / 'hexa_geometric_controller'
OURS = ('hexa_common', 'hexa_dynamics', 'hexa_control', 'hexa_bench')


def test_the_example_imports_nothing_of_ours():
    sources = sorted(EXAMPLE.rglob('*.py'))
    assert len(sources) >= 3
    for path in sources:
        for node in ast.walk(ast.parse(path.read_text())):
            names = ([alias.name for alias in node.names] if isinstance(node, ast.Import)
                     else [node.module or ''] if isinstance(node, ast.ImportFrom) else [])
            for name in names:
                assert name.split('.')[0] not in OURS, f'{path.relative_to(ROOT)} imports {name}'


@pytest.fixture(scope='module')
def built_example(tmp_path_factory):
    """The example built with colcon into a throw-away install: (its executable, its site-packages, its config)."""
    base = tmp_path_factory.mktemp('example')
    colcon = pathlib.Path(sys.executable).parent / 'colcon'
    built = subprocess.run(
        [str(colcon), '--log-base', str(base / 'log'), 'build', '--base-paths', str(ROOT / 'examples'),
         '--packages-select', 'hexa_geometric_controller', '--build-base', str(base / 'build'),
         '--install-base', str(base / 'install')],
        cwd=base, capture_output=True, text=True, timeout=300, check=False)
    assert built.returncode == 0, built.stdout[-3000:] + built.stderr[-3000:]
    prefix = base / 'install' / 'hexa_geometric_controller'
    site = prefix / 'lib' / f'python{sys.version_info.major}.{sys.version_info.minor}' / 'site-packages'
    return (prefix / 'lib' / 'hexa_geometric_controller' / 'geometric_controller', site,
            prefix / 'share' / 'hexa_geometric_controller' / 'config' / 'firefly_lee.yaml')


def _start(built_example, domain_id, tmp_path):
    executable, site, gains = built_example
    env = {**ros_environment(domain_id), 'PYTHONPATH': os.pathsep.join([str(site), os.environ.get('PYTHONPATH', '')])}
    log = (tmp_path / 'geometric_controller.log').open('w')
    # setpriv --pdeathsig: Linux ends the controller with this test's process, even a SIGKILLed one.
    return subprocess.Popen(['setpriv', '--pdeathsig', 'TERM', '--', str(executable), '--ros-args', '-r',
                             '__ns:=/hexa1', '-p', 'use_sim_time:=true', '--params-file',
                             str(vehicle_path('firefly.yaml')), '--params-file', str(gains)],
                            env=env, stdout=log, stderr=subprocess.STDOUT)


def _stop(process):
    stop_child(process, signal.SIGINT, grace=10.0)


@pytest.mark.xdist_group('built_example')
def test_the_example_keeps_the_lockstep_contract(built_example, domain_id, tmp_path, busy_cores):
    process = _start(built_example, domain_id, tmp_path)
    try:
        verdict = check_controller('/hexa1', domain_id, seconds=2.0, log_folder=tmp_path)
    finally:
        _stop(process)
    print(verdict)
    assert verdict.passed, str(verdict)


@pytest.mark.xdist_group('built_example')
def test_the_example_flies_the_waypoints_to_our_controllers_bounds(built_example, domain_id, tmp_path, busy_cores):
    process = _start(built_example, domain_id, tmp_path)
    try:
        result = _suite(domain_id, 'waypoints', '--controller', 'external', '--output', str(tmp_path / 'lee'))
    finally:
        _stop(process)
    print(result.stdout)
    assert result.returncode == 0, result.stderr
    hexa1 = _summary(tmp_path / 'lee')['/hexa1']
    assert hexa1['settled_rms_error_m'] < 0.02 and hexa1['final_position_error_m'] < 0.02  # test_waypoints_scenario's
    assert hexa1['recorded'] == hexa1['published'] == dict.fromkeys(
        ('odom', 'pose', 'imu', 'motor_speed', 'command/motor_speed'), round(22.0 * 250) + 1)
