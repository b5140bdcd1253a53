"""Viewer layouts for a run's vehicles: an RViz config and a Foxglove layout, ready for the bag or a live run.

Both show the 3D view (every vehicle's robot model on TF in the `world` frame, with an
odometry trail); the Foxglove layout adds plots against sim time (header stamps): position,
attitude (roll, pitch, yaw in degrees, with Foxglove's `@rpy`), and rotor speeds. RViz has no
time plots. Every run writes both for its own vehicles into its output folder; share/ carries
the demo's (`python -m hexa_bench.bringup.layouts <folder>` writes them). Frame ids follow
the suite's: prefix '<name>/' per vehicle, ENU (odom, base_link).
"""

from __future__ import annotations

import json
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import yaml

from hexa_bench.bringup.graph import flown_vehicles, share, vehicle_parameters
from hexa_bench.bringup.scenario import FlownVehicle, load
from hexa_common.ros.interface import ODOM, ROBOT_DESCRIPTION

WORLD_FRAME = 'world'  # the dynamics world's default world_frame
RVIZ_FILE = 'hexa.rviz'
FOXGLOVE_FILE = 'hexa.foxglove.json'
_RELIABLE = {'Depth': 10, 'Durability Policy': 'Volatile', 'History Policy': 'Keep Last',
             'Reliability Policy': 'Reliable'}
_LATCHED = _RELIABLE | {'Depth': 1, 'Durability Policy': 'Transient Local'}


@dataclass(frozen=True)
class ShownVehicle:
    namespace: str  # '/hexa1'
    rotors: int

    @property
    def prefix(self) -> str:
        return f'{self.namespace.strip("/")}/'

    def topic(self, name: str) -> str:
        return f'{self.namespace}/{name}'


def rviz_config(vehicles: Sequence[ShownVehicle]) -> str:
    """An rviz2 config (YAML): a grid, TF, and per vehicle its robot model and odometry trail."""
    displays: list[dict] = [
        {'Class': 'rviz_default_plugins/Grid', 'Name': 'Grid', 'Enabled': True, 'Reference Frame': WORLD_FRAME,
         'Cell Size': 1, 'Plane Cell Count': 20},
        {'Class': 'rviz_default_plugins/TF', 'Name': 'TF', 'Enabled': True, 'Show Names': False,
         'Show Arrows': False, 'Marker Scale': 0.3},
    ]
    for vehicle in vehicles:
        displays.append({'Class': 'rviz_default_plugins/RobotModel', 'Name': f'{vehicle.namespace} model',
                         'Enabled': True, 'Description Source': 'Topic', 'TF Prefix': '',
                         'Description Topic': {'Value': vehicle.topic(ROBOT_DESCRIPTION.name), **_LATCHED},
                         'Visual Enabled': True, 'Collision Enabled': False, 'Alpha': 1})
        displays.append({'Class': 'rviz_default_plugins/Odometry', 'Name': f'{vehicle.namespace} odometry',
                         'Enabled': True, 'Topic': {'Value': vehicle.topic(ODOM.name), **_RELIABLE}, 'Keep': 400,
                         'Position Tolerance': 0.05, 'Angle Tolerance': 0.2,
                         'Shape': {'Value': 'Axes', 'Axes Length': 0.15, 'Axes Radius': 0.01}})
    config = {
        'Panels': [{'Class': 'rviz_common/Displays', 'Name': 'Displays'},
                   {'Class': 'rviz_common/Time', 'Name': 'Time'}],
        'Visualization Manager': {
            'Class': '', 'Enabled': True, 'Displays': displays,
            'Global Options': {'Fixed Frame': WORLD_FRAME, 'Background Color': '48; 48; 48', 'Frame Rate': 30},
            'Tools': [{'Class': 'rviz_default_plugins/Interact'}, {'Class': 'rviz_default_plugins/MoveCamera'}],
            'Views': {'Current': {'Class': 'rviz_default_plugins/Orbit', 'Name': 'Current View', 'Distance': 6.0,
                                  'Focal Point': {'X': 0.75, 'Y': 0.0, 'Z': 1.0}, 'Pitch': 0.5, 'Yaw': 3.9,
                                  'Target Frame': '<Fixed Frame>'}, 'Saved': None},
        },
    }
    return yaml.safe_dump(config, sort_keys=False)


def _path(value: str, label: str) -> dict:
    return {'value': value, 'enabled': True, 'timestampMethod': 'headerStamp', 'label': label}


def _plot(title: str, paths: list[dict], unit: str) -> dict:
    return {'title': title, 'paths': paths, 'showLegend': True, 'legendDisplay': 'floating', 'xAxisVal': 'timestamp',
            'showXAxisLabels': True, 'showYAxisLabels': True, 'isSynced': True, 'sidebarDimension': 200,
            'yAxisLabel': unit}


def foxglove_layout(vehicles: Sequence[ShownVehicle]) -> str:
    """A Foxglove layout (JSON): the 3D view beside position, attitude and rotor-speed plots."""
    topics = {v.topic(ODOM.name): {'visible': True} for v in vehicles}
    layers = {f'urdf {v.namespace}': {'layerId': 'foxglove.Urdf', 'sourceType': 'topic', 'label': v.namespace,
                                      'topic': v.topic(ROBOT_DESCRIPTION.name), 'framePrefix': '', 'visible': True,
                                      'order': k + 1}
              for k, v in enumerate(vehicles)}
    layers['grid'] = {'layerId': 'foxglove.Grid', 'visible': True, 'frameId': WORLD_FRAME, 'size': 20,
                      'divisions': 20, 'order': 0}
    first = vehicles[0]
    configs: dict[str, dict] = {'3D!view': {
        'followTf': f'{first.prefix}base_link', 'followMode': 'follow-position', 'scene': {}, 'transforms': {},
        'topics': topics, 'layers': layers,
        'cameraState': {'distance': 6, 'perspective': True, 'phi': 55, 'thetaOffset': 45, 'target': [0, 0, 0],
                        'targetOffset': [0, 0, 0], 'targetOrientation': [0, 0, 0, 1], 'fovy': 45, 'near': 0.01,
                        'far': 5000}}}
    position, attitude = [], []
    for v in vehicles:
        pose = f'{v.topic("odom")}.pose.pose'
        position += [_path(f'{pose}.position.{axis}', f'{v.namespace} {axis}') for axis in 'xyz']
        attitude += [_path(f'{pose}.orientation.@rpy.{angle}.@degrees', f'{v.namespace} {angle}')
                     for angle in ('roll', 'pitch', 'yaw')]
    configs['Plot!position'] = _plot('Position in world, m', position, 'm')
    configs['Plot!attitude'] = _plot('Attitude (ENU/FLU roll, pitch, yaw), deg', attitude, 'deg')
    configs['Plot!rotors'] = _plot(f'Rotor speeds of {first.namespace}, rad/s', [
        _path(f'{first.topic("motor_speed")}.velocity[{k}]', f'rotor {k + 1}') for k in range(first.rotors)], 'rad/s')
    layout = {
        'configById': configs, 'globalVariables': {}, 'userNodes': {},
        'playbackConfig': {'speed': 1},
        'layout': {'first': '3D!view', 'second': {'first': 'Plot!position', 'second': {
            'first': 'Plot!attitude', 'second': 'Plot!rotors', 'direction': 'column'}, 'direction': 'column',
            'splitPercentage': 33}, 'direction': 'row', 'splitPercentage': 55},
    }
    return json.dumps(layout, indent=2) + '\n'


def write_layouts(folder: Path, vehicles: Sequence[ShownVehicle]) -> list[Path]:
    """Both layouts into folder; their paths."""
    written = [(folder / RVIZ_FILE, rviz_config(vehicles)), (folder / FOXGLOVE_FILE, foxglove_layout(vehicles))]
    for path, text in written:
        path.write_text(text)
    return [path for path, _ in written]


def shown(flown: Sequence[FlownVehicle]) -> list[ShownVehicle]:
    """The vehicles of a run, each with its vehicle file's rotor count."""
    return [ShownVehicle(v.namespace, vehicle_parameters(v.vehicle_file).rotor_count) for v in flown]


def main(argv: Sequence[str] | None = None) -> int:
    """Write the layouts of an installed scenario's vehicles (default: the demo, as share/ ships) into a folder."""
    args = list(sys.argv[1:] if argv is None else argv)
    if len(args) not in (1, 2):
        print('usage: python -m hexa_bench.bringup.layouts <folder> [scenario]', file=sys.stderr)
        return 2
    scenario = load(share('hexa_bench', 'scenarios', f'{args[1] if len(args) > 1 else "demo"}.yaml'))
    for path in write_layouts(Path(args[0]), shown(flown_vehicles(scenario, scenario.vehicle_count(None)))):
        print(path)
    return 0


if __name__ == '__main__':
    sys.exit(main())
