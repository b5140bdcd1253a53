"""The workspace as a ROS user meets it: the install layout `ros2 run` needs, and the bootstrap."""

import os
import pathlib
import subprocess
import sys
from xml.etree import ElementTree

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
INSTALL = ROOT / 'install'
PACKAGES = ('hexa_common', 'hexa_dynamics', 'hexa_control', 'hexa_bench')


@pytest.mark.parametrize('package', PACKAGES)
def test_package_is_in_the_ament_index_with_a_format_3_manifest(package):
    share = INSTALL / package / 'share'
    assert (share / 'ament_index' / 'resource_index' / 'packages' / package).is_file()
    manifest = ElementTree.parse(share / package / 'package.xml').getroot()
    assert manifest.get('format') == '3'
    assert manifest.findtext('name') == package
    assert manifest.find('export/build_type').text == 'ament_python'


def test_executables_are_where_ros2_run_looks():
    executable = INSTALL / 'hexa_dynamics' / 'lib' / 'hexa_dynamics' / 'open_loop_flight'
    assert os.access(executable, os.X_OK)
    result = subprocess.run([str(executable), '--duration', '0.5'], capture_output=True, text=True, timeout=60,
                            check=False)
    assert result.returncode == 0, result.stderr
    assert 'Final altitude' in result.stdout


def test_default_vehicle_file_is_installed_and_loads():
    from hexa_common.core.vehicle import VehicleParameters, load_vehicle_file

    installed = INSTALL / 'hexa_common' / 'share' / 'hexa_common' / 'config' / 'firefly.yaml'
    assert load_vehicle_file(str(installed)) == VehicleParameters()


def test_the_suites_loopback_profile_discovers_with_the_workspace_timing():
    """The suite's own participant (loopback UDP only) announces itself as often as the nodes do."""
    from hexa_common.ros.loopback_participant import loopback_profile

    namespace = {'dds': 'http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles'}

    def discovery(path):
        found = ElementTree.parse(path).getroot().find('dds:participant/dds:rtps/dds:builtin/dds:discovery_config',
                                                       namespace)
        return ElementTree.tostring(found, encoding='unicode').split('>', 1)[1].split()  # children, spacing aside

    workspace = discovery(ROOT / 'config' / 'fastdds_discovery.xml')
    assert workspace and discovery(loopback_profile()) == workspace
    profile = ElementTree.parse(loopback_profile()).getroot()
    transport = profile.find('dds:transport_descriptors/dds:transport_descriptor', namespace)
    assert transport.findtext('dds:type', namespaces=namespace) == 'UDPv4'
    assert [a.text for a in transport.findall('dds:interfaceWhiteList/dds:address', namespace)] == ['127.0.0.1']


def test_bootstrap_again_does_nothing():
    result = subprocess.run(['bash', str(ROOT / 'scripts' / 'bootstrap.sh')], capture_output=True, text=True,
                            timeout=300, check=False)
    assert result.returncode == 0, result.stderr
    assert result.stdout == '' and result.stderr == ''


def test_bootstrap_names_what_failed(tmp_path):
    # A copy of the scripts with a requirement that cannot exist, in a throw-away root.
    (tmp_path / 'scripts').mkdir()
    (tmp_path / 'scripts' / 'bootstrap.sh').write_text((ROOT / 'scripts' / 'bootstrap.sh').read_text())
    (tmp_path / 'requirements.txt').write_text('hexa-no-such-package-anywhere==0.0.1\n')
    (tmp_path / 'constraints.txt').write_text('')
    (tmp_path / 'colcon.meta').write_text('{}')
    (tmp_path / 'src').mkdir()
    os.symlink(sys.prefix, tmp_path / '.venv')  # reuse this venv instead of building one
    result = subprocess.run(['bash', str(tmp_path / 'scripts' / 'bootstrap.sh')], capture_output=True, text=True,
                            timeout=300, check=False)
    assert result.returncode != 0
    assert 'bootstrap: FAILED: pip could not install requirements.txt' in result.stderr
    assert 'hexa-no-such-package-anywhere' in result.stderr


def test_ruff_finds_nothing_in_tests_and_scripts():
    result = subprocess.run([sys.executable, '-m', 'ruff', 'check', '--no-cache', str(ROOT / 'test'),
                             str(ROOT / 'scripts')], capture_output=True, text=True, check=False)
    assert result.returncode == 0, result.stdout + result.stderr


def test_the_controller_installs_and_passes_its_tests_without_the_simulator(tmp_path):
    """A user who flies hexa_control on a real vehicle builds it and hexa_common only: no hexa_dynamics
    installed, and the controller's own tests pass from that install."""
    colcon = pathlib.Path(sys.executable).parent / 'colcon'
    isolated = {k: v for k, v in os.environ.items()
                if k not in ('PYTHONPATH', 'AMENT_PREFIX_PATH', 'COLCON_PREFIX_PATH', 'CMAKE_PREFIX_PATH')}
    built = subprocess.run(
        [str(colcon), '--log-base', str(tmp_path / 'log'), 'build', '--base-paths', str(ROOT / 'src'),
         '--packages-select', 'hexa_common', 'hexa_control', '--build-base', str(tmp_path / 'build'),
         '--install-base', str(tmp_path / 'install')],
        cwd=tmp_path, env=isolated, capture_output=True, text=True, timeout=300, check=False)
    assert built.returncode == 0, built.stdout[-3000:] + built.stderr[-3000:]
    assert sorted(p.name for p in (tmp_path / 'install').iterdir() if p.is_dir()) == ['hexa_common', 'hexa_control']
    site = [str(tmp_path / 'install' / p / 'lib' / f'python{sys.version_info.major}.{sys.version_info.minor}'
                / 'site-packages') for p in ('hexa_control', 'hexa_common')]
    alone = {**isolated, 'PYTHONPATH': os.pathsep.join(site)}
    where = subprocess.run(
        [sys.executable, '-c', 'import importlib.util as u, hexa_control.node.controller_node as n; '
         'print(n.__file__); print(u.find_spec("hexa_dynamics"))'],
        cwd=tmp_path, env=alone, capture_output=True, text=True, timeout=120, check=False)
    assert where.returncode == 0, where.stderr
    node_file, simulator = where.stdout.split()
    assert node_file.startswith(str(tmp_path / 'install')) and simulator == 'None'
    tested = subprocess.run(
        [sys.executable, '-m', 'pytest', str(ROOT / 'src' / 'hexa_control' / 'test'), '-q', '-p', 'no:cacheprovider'],
        cwd=tmp_path, env=alone, capture_output=True, text=True, timeout=600, check=False)
    print(tested.stdout[-400:])
    assert tested.returncode == 0, tested.stdout[-3000:] + tested.stderr[-3000:]
    assert ' passed' in tested.stdout and 'skipped' not in tested.stdout
