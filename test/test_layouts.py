"""The viewer layouts in share/ are the generator's for the demo, and the check that guards them can fail.

test_world's demo run checks that they (and the run's own) name only recorded topics,
fields and frames.
"""

import json

import yaml

from hexa_bench.bringup.graph import flown_vehicles, share
from hexa_bench.bringup.layouts import FOXGLOVE_FILE, RVIZ_FILE, foxglove_layout, rviz_config, shown
from hexa_bench.bringup.scenario import load
from hexa_bench.testing.layout_check import foxglove_names, missing, rviz_names


def _demo_vehicles():
    scenario = load(share('hexa_bench', 'scenarios', 'demo.yaml'))
    return shown(flown_vehicles(scenario, scenario.vehicle_count(None)))


def test_shipped_layouts_are_the_demos_as_generated():
    vehicles = _demo_vehicles()
    assert [v.namespace for v in vehicles] == ['/hexa1', '/hexa1_euler']
    folder = share('hexa_bench', 'layouts')
    hint = 'regenerate: python -m hexa_bench.bringup.layouts src/hexa_bench/layouts'
    assert (folder / RVIZ_FILE).read_text() == rviz_config(vehicles), hint
    assert (folder / FOXGLOVE_FILE).read_text() == foxglove_layout(vehicles), hint


def test_layouts_name_the_3d_view_and_the_plots_of_every_vehicle():
    vehicles = _demo_vehicles()
    topics, frames = rviz_names(rviz_config(vehicles))
    assert topics == {'/hexa1/odom', '/hexa1/robot_description', '/hexa1_euler/odom', '/hexa1_euler/robot_description'}
    assert frames == {'world'}
    topics, paths, frames = foxglove_names(foxglove_layout(vehicles))
    assert {'/hexa1/motor_speed.velocity[5]', '/hexa1_euler/odom.pose.pose.orientation',
            '/hexa1/odom.pose.pose.position.z'} <= paths
    assert frames == {'world', 'hexa1/base_link'}
    assert json.loads(foxglove_layout(vehicles))['layout']['first'] == '3D!view'
    assert yaml.safe_load(rviz_config(vehicles))['Visualization Manager']['Global Options']['Fixed Frame'] == 'world'


def test_the_check_names_a_missing_topic_field_and_frame(tmp_path):
    from nav_msgs.msg import Odometry
    from rclpy.serialization import serialize_message

    from hexa_bench.bringup.layouts import ShownVehicle
    from hexa_bench.recording.recorder import BagRecorder

    bag = tmp_path / 'bag'
    recorder = BagRecorder(bag)
    recorder.write('/hexa1/odom', 'nav_msgs/msg/Odometry', serialize_message(Odometry()), 1)
    recorder.close()
    vehicles = [ShownVehicle('/hexa1', 6)]
    layout = foxglove_layout(vehicles).replace('pose.pose.position.z', 'pose.pose.position.altitude')
    problems = missing(rviz_config(vehicles), layout, bag)
    assert 'topic /hexa1/robot_description is not in the bag' in problems
    assert 'topic /hexa1/motor_speed is not in the bag' in problems
    assert '/hexa1/odom.pose.pose.position.altitude: no such field in /hexa1/odom' in problems
    assert 'frame world is on neither /tf nor /tf_static' in problems
    assert not any(p.startswith('topic /hexa1/odom ') for p in problems)
