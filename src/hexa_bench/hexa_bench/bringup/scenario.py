"""Scenario files: a timed list of setpoints plus options, checked before anything starts.

A scenario is YAML a user can copy and edit::

    description: Take off to 1 m and hold it.
    duration: 10.0            # s of sim time
    mode: position            # controller mode: position or attitude
    controller: hexa          # who flies: hexa (hexa_control's controller) or external (yours)
    euler_shadow: false       # also fly an Euler-model copy of vehicle 1, recorded by the bench
    expect_euler_halt: false  # the shadow's gimbal-lock halt is expected (a flip), not a failure
    study: false              # afterwards run the Euler-vs-quaternion study (true, or {max_n: ..})
    vehicle: firefly.yaml     # the vehicle file, from hexa_common's share/config; a list
                              # gives one per vehicle and flies that many
    faults: []                # timed rotor faults, {t, rotor, kind: stop | efficiency, value} (`faults`)
    start: {position: [0.0, 0.0, 0.0], yaw_deg: 0.0}  # vehicle 1's start, ENU (the others in a row
                              # along x from it); above the ground it starts in a trimmed hover
    setpoints:                # each holds until the next; positions relative to the start, ENU
      - {t: 0.0, position: [0.0, 0.0, 1.0], yaw_deg: 0.0}

Attitude mode takes `{t, attitude_deg: [roll, pitch, yaw], altitude}`, and
`{t, flip_duration, altitude}` flies a full pitch flip as a smooth trajectory. Errors name
the file and the line.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from hexa_bench.bringup.faults import FaultEvent, parse_faults
from hexa_bench.bringup.sensors import parse_sensors
from hexa_bench.bringup.trajectory import ScenarioTrajectory, parse_trajectory
from hexa_bench.bringup.values import number, vector
from hexa_bench.bringup.wind import parse_wind

MAX_OFFSET = 1e4  # m: setpoint positions and altitudes, relative to the start
# Vehicles in one run at most: BENCHMARKS.md flies 32 in one world (its scale curve), and 64 flew
# waypoints once here (22 s of sim time in 126 s, every state recorded). The limit refuses an absurd
# count (each vehicle costs ~8 MB and a share of the cores) with a clear error, not a graph that
# cannot start.
MAX_VEHICLES = 64
# The study's settings: (smallest, largest, type)
STUDY_RANGES = {'max_n': (100.0, 1e7, float), 'repeats': (1, 50, int), 'count': (2, 50, int)}
KEYS = {'description', 'duration', 'mode', 'euler_shadow', 'expect_euler_halt', 'study', 'setpoints', 'vehicle',
        'faults', 'wind', 'controller', 'trajectory', 'sensors', 'start'}
CONTROLLERS = ('hexa', 'external')  # who flies the vehicles: hexa_control's controller, or the user's own
CONTROLLER_ALIASES = {'ours': 'hexa'}  # the name stop 34 shipped, still taken
VEHICLE_FILE = re.compile(r'[A-Za-z0-9_-]+\.yaml')  # a file name in hexa_common's share/config
SETPOINT_KEYS = {'t', 'position', 'yaw_deg', 'attitude_deg', 'altitude', 'flip_duration'}
START_KEYS = {'position', 'yaw_deg'}


class ScenarioError(ValueError):
    """A scenario that cannot be flown; the message names the file and, where known, the line."""


@dataclass(frozen=True)
class TimedSetpoint:
    """One setpoint, in ENU relative to the vehicle's start, taking effect at t."""

    t: float  # s of sim time
    position: tuple[float, float, float]  # m, offset from the start (position mode)
    yaw: float = 0.0  # rad, ENU heading
    attitude: tuple[float, float, float] | None = None  # rad, roll, pitch, yaw (attitude mode)


@dataclass(frozen=True)
class Scenario:
    name: str
    description: str
    duration: float  # s
    mode: str
    setpoints: tuple[TimedSetpoint, ...]
    euler_shadow: bool = False
    study: dict[str, Any] = field(default_factory=dict)  # empty: no study
    expect_euler_halt: bool = False  # the Euler shadow's gimbal-lock halt does not fail the run
    vehicles: tuple[str, ...] = ('firefly.yaml',)  # vehicle files in hexa_common's share/config: one, or one each
    faults: tuple[FaultEvent, ...] = ()
    wind: dict[str, Any] = field(default_factory=dict)  # the world's wind_* parameters (`wind`); {}: still air
    controller: str = 'hexa'  # one of CONTROLLERS
    trajectory: ScenarioTrajectory | None = None  # a smooth reference from its t (`trajectory`); None: setpoints only
    sensors: dict[str, Any] = field(default_factory=dict)  # the world's sensor parameters (`sensors`); {}: the truth
    start: tuple[float, float, float] = (0.0, 0.0, 0.0)  # m, ENU: where vehicle 1 starts (`start`)
    start_yaw: float = 0.0  # rad, ENU heading of every vehicle at the start
    source: Path | None = None  # the file it was loaded from; None for one built in code
    key_lines: dict[str, int] = field(default_factory=dict, compare=False)  # 1-based line of each key ('faults.0')

    def error(self, key: str, message: str) -> ScenarioError:
        """An error about one key of this scenario, naming its file and line as `load`'s errors do."""
        if self.source is None:
            return ScenarioError(f'scenario {self.name!r}: {message}')
        line = self.key_lines.get(key, self.key_lines.get(key.partition('.')[0], 1))  # 'faults.1', else 'faults'
        return ScenarioError(f'{self.source}: line {line}: {message}')

    def vehicle_file(self, index: int) -> str:
        """The vehicle file of vehicle `index` (from 0): the one file, or that vehicle's own."""
        return self.vehicles[index if len(self.vehicles) > 1 else 0]

    def vehicle_count(self, asked: int | None) -> int:
        """How many vehicles to fly: `asked` (--vehicles), which a list of files must agree with."""
        if asked is not None and not 1 <= asked <= MAX_VEHICLES:
            raise ScenarioError(f'--vehicles must be between 1 and {MAX_VEHICLES}, got {asked}')
        if len(self.vehicles) > 1 and asked not in (None, len(self.vehicles)):
            raise ScenarioError(f'{self.name}: vehicle lists {len(self.vehicles)} vehicle files, one per vehicle, '
                                f'so it flies {len(self.vehicles)} vehicles, not --vehicles {asked}')
        return len(self.vehicles) if asked is None else asked


def load(path: Path) -> Scenario:
    """Parse and check one scenario file."""
    try:
        text = path.read_text()
    except OSError as error:
        raise ScenarioError(f'{path}: cannot read: {error}') from None
    try:
        document = yaml.compose(text)
        data = yaml.safe_load(text)
    except yaml.YAMLError as error:
        mark = getattr(error, 'problem_mark', None)
        where = f' line {mark.line + 1}' if mark is not None else ''
        raise ScenarioError(f'{path}:{where}: not valid YAML: {getattr(error, "problem", error)}') from None
    if not isinstance(data, dict):
        raise ScenarioError(f'{path}: line 1: expected a mapping with duration, mode and setpoints')
    lines = _line_numbers(document)

    def fail(key: str, message: str) -> ScenarioError:
        return ScenarioError(f'{path}: line {lines.get(key, 1)}: {message}')

    unknown = set(data) - KEYS
    if unknown:
        key = sorted(unknown)[0]
        raise fail(key, f'unknown key {key!r}; known: {sorted(KEYS)}')
    duration = data.get('duration')
    if not isinstance(duration, (int, float)) or isinstance(duration, bool) or not 0 < duration <= 3600:
        raise fail('duration', f'duration must be a number of seconds in (0, 3600], got {duration!r}')
    mode = data.get('mode', 'position')
    if mode not in ('position', 'attitude'):
        raise fail('mode', f"mode must be 'position' or 'attitude', got {mode!r}")
    entries = data.get('setpoints')
    if not isinstance(entries, list) or not entries:
        raise fail('setpoints', 'setpoints must be a non-empty list')
    setpoints: list[TimedSetpoint] = []
    for index, entry in enumerate(entries):
        setpoints.extend(_setpoint(path, lines.get(f'setpoints.{index}', lines.get('setpoints', 1)), entry, mode,
                                   previous_t=setpoints[-1].t if setpoints else -1.0, duration=float(duration)))
    flags = {}
    for key in ('euler_shadow', 'expect_euler_halt'):
        flags[key] = data.get(key, False)
        if not isinstance(flags[key], bool):
            raise fail(key, f'{key} must be true or false, got {flags[key]!r}')
    study = data.get('study', False)
    if study is True:
        study = {}
    elif study is False:
        study = None
    elif not isinstance(study, dict) or set(study) - set(STUDY_RANGES):
        raise fail('study', f'study must be true, false or a mapping of {", ".join(STUDY_RANGES)}')
    for key, (low, high, kind) in STUDY_RANGES.items():
        value = (study or {}).get(key)
        if value is not None and (isinstance(value, bool) or not isinstance(value, (int, float))
                                  or (kind is int and value != int(value)) or not low <= value <= high):
            raise fail('study', f'study: {key} must be {"a whole number" if kind is int else "a number"} in '
                                f'[{low:g}, {high:g}], got {value!r}')
    vehicle = data.get('vehicle', 'firefly.yaml')
    vehicles = vehicle if isinstance(vehicle, list) and vehicle else [vehicle]
    if not all(isinstance(name, str) and VEHICLE_FILE.fullmatch(name) for name in vehicles):
        raise fail('vehicle', f"vehicle must be a file name of hexa_common's config, such as 'firefly.yaml', "
                              f'or a list of them, one per vehicle; got {vehicle!r}')
    if len(vehicles) > MAX_VEHICLES:
        raise fail('vehicle', f'vehicle lists {len(vehicles)} vehicle files; a run flies {MAX_VEHICLES} at most')

    def fault_error(index: int, message: str) -> ScenarioError:
        return fail(f'faults.{index}' if index >= 0 else 'faults', message)

    faults = parse_faults(data.get('faults'), float(duration), fault_error)
    wind = parse_wind(data.get('wind'), float(duration), lambda message: fail('wind', message))
    controller = data.get('controller', 'hexa')
    controller = CONTROLLER_ALIASES.get(controller, controller) if isinstance(controller, str) else controller
    if controller not in CONTROLLERS:
        raise fail('controller', f'controller must be one of {list(CONTROLLERS)}, got {controller!r}')
    if 'trajectory' in data and mode != 'position':
        raise fail('trajectory', 'a trajectory is flown in position mode')

    def held_at(t: float) -> tuple[tuple[float, float, float], float]:
        held = [s for s in setpoints if s.t <= t] or setpoints[:1]
        return held[-1].position, held[-1].yaw

    trajectory = parse_trajectory(data.get('trajectory'), float(duration), held_at,
                                  lambda message: fail('trajectory', message))
    sensors = parse_sensors(data.get('sensors'), lambda message: fail('sensors', message))
    start, start_yaw = _start(data.get('start', {}), lambda message: fail('start', message))
    return Scenario(path.stem, str(data.get('description', '')), float(duration), mode, tuple(setpoints),
                    flags['euler_shadow'], {'enabled': study is not None, **(study or {})},
                    flags['expect_euler_halt'], tuple(vehicles), faults, wind, controller, trajectory, sensors,
                    start, start_yaw, path, lines)


def _start(entry: Any, fail: Callable[[str], ScenarioError]) -> tuple[tuple[float, float, float], float]:
    """(position m ENU, yaw rad ENU) of a `start:` mapping; on the ground, facing east, when it is left out."""
    if not isinstance(entry, dict) or set(entry) - START_KEYS:
        raise fail(f'start must be a mapping of {sorted(START_KEYS)}, got {entry!r}')
    position = vector(entry.get('position', [0.0, 0.0, 0.0]), 'start: position', fail, MAX_OFFSET, ' m')
    if position[2] < 0.0:
        raise fail(f'start: position z must be 0 (on the ground) or above it, got {position[2]!r}')
    return position, math.radians(number(entry.get('yaw_deg', 0.0), 'start: yaw_deg', fail, 360.0, ' deg'))


def _setpoint(path: Path, line: int, entry: Any, mode: str, *, previous_t: float,
              duration: float) -> list[TimedSetpoint]:
    def fail(message: str) -> ScenarioError:
        return ScenarioError(f'{path}: line {line}: {message}')

    if not isinstance(entry, dict) or 't' not in entry:
        raise fail(f'each setpoint needs a time t, got {entry!r}')
    unknown = set(entry) - SETPOINT_KEYS
    if unknown:
        raise fail(f'unknown setpoint key {sorted(unknown)[0]!r}; known: {sorted(SETPOINT_KEYS)}')
    t = number(entry['t'], 't', fail)
    if not 0.0 <= t <= duration:
        raise fail(f't must be in [0, duration = {duration:g}] s (a later setpoint would never be flown), got {t}')
    if t <= previous_t:
        raise fail(f'setpoint times must increase; t = {t} comes after t = {previous_t}')
    flight = duration
    if mode == 'position':
        if 'position' not in entry or 'attitude_deg' in entry or 'flip_duration' in entry:
            raise fail('position mode setpoints take position: [x, y, z] and optionally yaw_deg')
        return [TimedSetpoint(t, vector(entry['position'], 'position', fail, MAX_OFFSET),
                              math.radians(number(entry.get('yaw_deg', 0.0), 'yaw_deg', fail, 720.0)))]
    altitude = number(entry.get('altitude', 0.0), 'altitude', fail, MAX_OFFSET)
    if 'flip_duration' in entry:
        duration = number(entry['flip_duration'], 'flip_duration', fail)
        if not 0.5 <= duration <= 10.0:
            raise fail(f'flip_duration must be in [0.5, 10] s, got {duration}')
        if t + duration > flight:
            raise fail(f'flip_duration: the flip would end at {t + duration:g} s, after duration = {flight:g} s')
        return flip_trajectory(t, duration, altitude)
    if 'attitude_deg' not in entry:
        raise fail('attitude mode setpoints take attitude_deg: [roll, pitch, yaw] and altitude, or flip_duration')
    roll, pitch, yaw = (math.radians(v) for v in vector(entry['attitude_deg'], 'attitude_deg', fail, 720.0))
    return [TimedSetpoint(t, (0.0, 0.0, altitude), yaw, (roll, pitch, yaw))]


def flip_trajectory(start: float, duration: float, altitude: float, rate: float = 250.0) -> list[TimedSetpoint]:
    """A full turn about the pitch axis along a minimum-jerk profile, then level."""
    points = []
    steps = round(duration * rate)
    for k in range(steps + 1):
        x = k / steps
        angle = 2.0 * math.pi * (10 * x**3 - 15 * x**4 + 6 * x**5)
        # Nose up is negative pitch about y in FLU; the attitude is given as ENU roll, pitch, yaw.
        points.append(TimedSetpoint(start + k / rate, (0.0, 0.0, altitude), 0.0, (0.0, -angle, 0.0)))
    return points


def _line_numbers(node: Any) -> dict[str, int]:
    """1-based line of each top-level key, and of each setpoint entry ('setpoints.<i>')."""
    lines: dict[str, int] = {}
    if not isinstance(node, yaml.MappingNode):
        return lines
    for key, value in node.value:
        lines[str(key.value)] = key.start_mark.line + 1
        if key.value in ('setpoints', 'faults') and isinstance(value, yaml.SequenceNode):
            for index, item in enumerate(value.value):
                lines[f'{key.value}.{index}'] = item.start_mark.line + 1
    return lines


def vehicle_namespace(index: int) -> str:
    """The namespace of vehicle `index` (from 0) of a run: /hexa1, /hexa2, ..."""
    return f'/hexa{index + 1}'


@dataclass(frozen=True)
class FlownVehicle:
    """One vehicle of the run as the suite set it up."""

    namespace: str
    start: tuple[float, float, float]  # m, ENU
    own_commands: bool = True  # False for a shadow flying another vehicle's commands
    shadow: bool = False
    vehicle_file: str = 'firefly.yaml'  # in hexa_common's share/config
    yaw: float = 0.0  # rad, ENU heading at the start
