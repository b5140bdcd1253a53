"""What the suite starts, as data: each node process's program, shared files and own parameters.

No processes and no ROS here; `Suite.start` starts these in order: the bench, one
controller per vehicle that flies its own commands, and the dynamics world, which holds a
parameter section per vehicle. Every vehicle flies its scenario's vehicle file
(`Scenario.vehicle_file`): the world and the first vehicle's controller load the first
vehicle's file, and the world's section of a vehicle whose file differs carries that file's
figures, which override the shared ones for that vehicle alone.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import yaml
from ament_index_python.packages import get_package_share_directory

from hexa_bench.bringup.faults import check_rotors
from hexa_bench.bringup.scenario import FlownVehicle, Scenario, vehicle_namespace
from hexa_common.core.vehicle import VehicleParameters
from hexa_dynamics.physics.simulation import Simulator
from hexa_dynamics.physics.world_parameters import WorldParameters

LOCKSTEP_BUSY_WAIT = 0.002  # s a lockstep node polls for its next message before it sleeps
WORLD = '/hexa_dynamics'  # the world node of the dynamics process
BENCH = '/hexa_bench'
# Publish periods the bench may trail the lockstep world: it records alongside the loop, not in it
# (BENCHMARKS.md's 8-vehicle line), and the world still waits for every state at the end.
BENCH_LAG = 4
CONTROLLER_HOST = '/hexa_controller_host'  # the node of the process that hosts a run's controllers
CONTROLLERS = 'controllers'  # that process's label: logs/controllers.log
SPACING = 2.0  # m between the start positions of neighbouring vehicles (ENU x)


@dataclass(frozen=True)
class NodeLaunch:
    """One node process: its program, the files it shares with others, and its own parameters."""

    package: str
    executable: str
    label: str  # names its files: logs/<label>.log and logs/<label>.params.yaml
    ros_args: tuple[str, ...]  # shared --params-file options and remappings, before its own file
    sections: dict[str, dict[str, Any]]  # its own params file: node name (or '/**') -> parameters


def share(package: str, *parts: str) -> Path:
    return Path(get_package_share_directory(package)).joinpath(*parts)


def vehicle_path(name: str) -> Path:
    """A vehicle file of hexa_common's share/config ('firefly.yaml')."""
    return share('hexa_common', 'config', name)


class VehicleFileError(ValueError):
    """A vehicle file that cannot be flown; the message names the file and what is wrong with it."""


def vehicle_figures(name: str) -> dict[str, Any]:
    """The vehicle parameters a vehicle file gives every node (its '/**' section), each a vehicle figure."""
    path = vehicle_path(name)
    if not path.is_file():
        installed = ', '.join(sorted(p.name for p in path.parent.glob('*.yaml') if p.is_file()))
        raise VehicleFileError(f'{path}: no such vehicle file (installed: {installed})')
    try:
        document = yaml.safe_load(path.read_text())
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as error:
        raise VehicleFileError(f'{path}: cannot be read as YAML: {error}'.replace('\n', ' ')) from None
    section = document.get('/**') if isinstance(document, dict) else None
    figures = section.get('ros__parameters') if isinstance(section, dict) else None
    if not isinstance(figures, dict):
        raise VehicleFileError(f"{path}: expected a ROS 2 parameter file with a '/**: ros__parameters:' section")
    known = {f.name for f in fields(VehicleParameters)}
    unknown = sorted(str(key) for key in figures if key not in known)
    if unknown:
        raise VehicleFileError(f'{path}: {unknown[0]!r} is not a vehicle figure; known: {", ".join(sorted(known))}')
    return dict(figures)


def vehicle_parameters(name: str) -> VehicleParameters:
    """A vehicle file's figures, checked as the world will check them: valid, and integrable at its rate."""
    figures = vehicle_figures(name)
    try:
        vehicle = VehicleParameters.from_mapping(figures)
        Simulator.check(vehicle, WorldParameters())  # the suite's world keeps the default rates
    except (TypeError, ValueError) as error:
        raise VehicleFileError(f'{vehicle_path(name)}: {error}') from None
    return vehicle


def check_flight(scenario: Scenario, vehicles: int) -> dict[str, VehicleParameters]:
    """Every vehicle file the run flies and every fault against it, before anything starts; by file name.

    Raises ScenarioError naming the scenario file, the key's line and what is wrong."""
    checked: dict[str, VehicleParameters] = {}
    for index in range(vehicles):
        name = scenario.vehicle_file(index)
        if name in checked:
            continue
        try:
            checked[name] = vehicle = vehicle_parameters(name)
        except VehicleFileError as error:
            raise scenario.error('vehicle', f'vehicle {name!r}: {error}') from None
        check_rotors(scenario.faults, vehicle.rotor_count,
                     lambda entry, message, name=name: scenario.error(f'faults.{entry}', f'{message} ({name})'))
    return checked


def lockstep_busy_wait(lockstep: bool, nodes: int) -> float:
    """The busy wait each node of a run gets, s: only in lockstep, and only with a core per node.

    With more nodes than cores a poller takes the CPU its peer needs to answer, and the loop
    flies slower for it.
    """
    return LOCKSTEP_BUSY_WAIT if lockstep and nodes <= (os.cpu_count() or 1) else 0.0


def flown_vehicles(scenario: Scenario, vehicles: int) -> list[FlownVehicle]:
    """/hexa1 ... /hexaN in a row along ENU x from the scenario's start, each on its vehicle file, and the first
    one's Euler shadow if asked."""
    x, y, z = scenario.start
    flown = [FlownVehicle(vehicle_namespace(k), (x + SPACING * k, y, z), vehicle_file=scenario.vehicle_file(k),
                          yaw=scenario.start_yaw) for k in range(vehicles)]
    if scenario.euler_shadow:
        first = flown[0]
        flown.append(FlownVehicle(f'{first.namespace}_euler', first.start, own_commands=False, shadow=True,
                                  vehicle_file=first.vehicle_file, yaw=first.yaw))
    return flown


def bench_launch(recording: Path, flown: Sequence[FlownVehicle], lockstep: bool, *,
                 measured: bool = False) -> NodeLaunch:
    """The bench; `measured` (the world measures): it records the truth beside the measurements."""
    # The suite draws divergence.png itself, with its report: matplotlib is loaded there anyway, and the
    # bench's own drawing was most of every run's teardown.
    return NodeLaunch('hexa_bench', 'bench_node', 'bench', (), {'/**': {
        'output_dir': str(recording), 'vehicles': [v.namespace for v in flown], 'use_sim_time': lockstep,
        'draw_divergence': False, **({'record_ground_truth': True} if measured else {})}})


def _rate_source(measured: bool) -> dict[str, str]:
    """The controllers' parameter when the world measures: the rate loop flies the gyroscope."""
    return {'rate_source': 'imu'} if measured else {}


def controller_launch(vehicle: FlownVehicle, mode: str, lockstep: bool, busy_wait: float, *,
                      measured: bool = False) -> NodeLaunch:
    """One vehicle's controller_node; `measured` (the world measures): its rate loop flies the gyroscope."""
    name = vehicle.namespace.strip('/')
    return NodeLaunch('hexa_control', 'controller_node', f'{name}_controller', (
        '-r', f'__ns:={vehicle.namespace}', '--params-file', str(vehicle_path(vehicle.vehicle_file)),
        '--params-file', str(share('hexa_control', 'config', 'controller.yaml')),
    ), {'/**': {'mode': mode, 'use_sim_time': lockstep, 'frame_prefix': f'{name}/', 'busy_wait': busy_wait,
                **_rate_source(measured)}})


def controllers_launch(controlled: Sequence[FlownVehicle], mode: str, lockstep: bool,
                       busy_wait: float, *, measured: bool = False) -> NodeLaunch:
    """The controllers of a run: `controller_node` for one vehicle; for more, one `controller_host`
    process with a /<ns>/hexa_controller per vehicle (a process each would pay a wake-up per vehicle
    and period in lockstep), each vehicle's figures in its own section unless they are the first's."""
    if len(controlled) == 1:
        return controller_launch(controlled[0], mode, lockstep, busy_wait, measured=measured)
    shared = controlled[0].vehicle_file
    sections: dict[str, dict[str, Any]] = {
        '/**': {'mode': mode, 'use_sim_time': lockstep, 'busy_wait': busy_wait,
                **_rate_source(measured)},
        CONTROLLER_HOST: {'vehicles': [v.namespace for v in controlled]}}
    for vehicle in controlled:
        own = {'frame_prefix': f'{vehicle.namespace.strip("/")}/'}
        sections[f'{vehicle.namespace}/hexa_controller'] = (
            own if vehicle.vehicle_file == shared else vehicle_figures(vehicle.vehicle_file) | own)
    return NodeLaunch('hexa_control', 'controller_host', CONTROLLERS, (
        '--params-file', str(vehicle_path(shared)),
        '--params-file', str(share('hexa_control', 'config', 'controller.yaml'))), sections)


def world_launch(flown: Sequence[FlownVehicle], lockstep: bool, busy_wait: float, end_time: float, *,
                 wind: Mapping[str, Any] | None = None, sensors: Mapping[str, Any] | None = None) -> NodeLaunch:
    """The world process; `wind`, its wind_* parameters (a scenario's `wind:`), none in still air; `sensors`
    its sensor parameters (a scenario's `sensors:`), none while its outputs are the truth."""
    world = {'vehicles': [v.namespace for v in flown], 'lockstep': lockstep, 'paused': not lockstep,
             'end_time': end_time, 'busy_wait': busy_wait, **(wind or {}), **(sensors or {})}
    if lockstep:
        world |= {'lockstep_recorders': [BENCH], 'lockstep_recorder_lag': BENCH_LAG}
    sections: dict[str, dict[str, Any]] = {WORLD: world}
    shared = flown[0].vehicle_file
    for vehicle in flown:
        setup = {'initial_position': list(vehicle.start), 'frame_prefix': f'{vehicle.namespace.strip("/")}/'}
        if vehicle.yaw:
            setup['initial_yaw'] = vehicle.yaw
        if vehicle.vehicle_file != shared:
            setup = vehicle_figures(vehicle.vehicle_file) | setup
        if vehicle.shadow:
            setup |= {'attitude_representation': 'euler', 'command_source': flown[0].namespace}
        sections[f'{vehicle.namespace}/hexa_dynamics'] = setup
    return NodeLaunch('hexa_dynamics', 'dynamics_node', 'dynamics', ('--params-file', str(vehicle_path(shared))),
                      sections)
