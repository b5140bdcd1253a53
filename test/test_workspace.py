"""The workspace as a ROS user meets it: the install layout `ros2 run` needs, and the bootstrap."""

import os
import pathlib
import subprocess
import sys
from xml.etree import ElementTree

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
INSTALL = ROOT / 'install'
PACKAGES = ('hexa_dynamics', 'hexa_control', 'hexa_bench')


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
    from hexa_dynamics.physics.params import VehicleParameters, load_vehicle_file

    installed = INSTALL / 'hexa_dynamics' / 'share' / 'hexa_dynamics' / 'config' / 'firefly.yaml'
    assert load_vehicle_file(str(installed)) == VehicleParameters()


def test_the_suites_loopback_profile_discovers_with_the_workspace_timing():
    """The suite's own participant (loopback UDP only) announces itself as often as the nodes do."""
    from hexa_dynamics.ros.loopback_participant import loopback_profile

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
