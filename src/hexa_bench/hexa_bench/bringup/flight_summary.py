"""What a suite run flew and recorded, from its bag, and what went wrong, by name.

The figures and the counts come from the bag the bench wrote, not from anything heard on
the way: a state the recorder lost is a state the summary does not count. Each count is
set against what the dynamics world says it published (its own counters), and every
shortfall, dropped step, failsafe, model halt or unclean stop is named. In lockstep any of
them fails the run; free-running they are warnings unless the run is strict.
"""

from __future__ import annotations

import json
import math
import signal
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
from rosbags.highlevel import AnyReader

from hexa_bench.bringup.faults import fault_figures
from hexa_bench.bringup.scenario import Scenario
from hexa_bench.recording.recorder import TYPESTORE, recording_parts
from hexa_bench.recording.topics import COMMAND_TOPIC, STATE_TOPICS, topic_in
from hexa_dynamics.physics.rotations import tilt
from hexa_dynamics.ros.conversions import ns_from_time, quaternion_from_msg, serialized_stamp_ns


@dataclass(frozen=True)
class FlownVehicle:
    """One vehicle of the run as the suite set it up."""

    namespace: str
    start: tuple[float, float, float]  # m, ENU
    own_commands: bool = True  # False for a shadow flying another vehicle's commands
    shadow: bool = False
    vehicle_file: str = 'firefly.yaml'  # in hexa_dynamics' share/config


@dataclass
class VehicleResult:
    """One vehicle's flight, as recorded, and the world's own counts beside it."""

    states: int = 0
    first_state_s: float = math.nan
    sim_time_s: float = 0.0
    final_position_error_m: float = math.nan
    settled_rms_error_m: float = math.nan
    max_error_m: float = math.nan
    peak_tilt_deg: float = math.nan  # the largest angle from level: 180 in a full flip
    final_tilt_deg: float = math.nan
    recorded: dict[str, int] = field(default_factory=dict)  # distinct stamps in the bag, by topic name
    published: dict[str, int | None] = field(default_factory=dict)  # the world's count; None = not its topic
    dropped_steps: int = 0
    failsafe_events: int = 0
    halted_reason: str = ''
    faults: dict[str, float] = field(default_factory=dict)  # around the scenario's first fault (`faults`)


@dataclass
class RunSummary:
    """A whole run: per-vehicle results, and the problems and warnings that name what went wrong."""

    vehicles: dict[str, VehicleResult]
    problems: list[str] = field(default_factory=list)  # fail the run
    warnings: list[str] = field(default_factory=list)  # reported; fail it only when strict
    notes: list[str] = field(default_factory=list)  # expected events, e.g. a declared Euler halt

    @property
    def failed(self) -> bool:
        return bool(self.problems)


def read_bag(path: Path) -> tuple[dict[str, int], dict[str, list]]:
    """Distinct stamps per topic, and every odometry message by topic, from a recording."""
    counts: dict[str, set[int]] = {}
    odometry: dict[str, list] = {}
    parts = recording_parts(path)
    if not parts:
        return {}, {}
    with AnyReader(parts, default_typestore=TYPESTORE) as reader:
        for connection, _time, data in reader.messages():
            topic = connection.topic
            stamp = serialized_stamp_ns(data)
            seen = counts.setdefault(topic, set())
            if stamp in seen:
                continue
            seen.add(stamp)
            if topic.endswith('/odom'):
                odometry.setdefault(topic, []).append(reader.deserialize(data, connection.msgtype))
    return {topic: len(stamps) for topic, stamps in counts.items()}, odometry


def target_at(scenario: Scenario, start: Sequence[float], t: float) -> tuple[float, float, float]:
    """The setpoint position in force at sim time t, ENU, for a vehicle starting at `start`."""
    if not scenario.setpoints:
        return tuple(start)  # type: ignore[return-value]
    current = scenario.setpoints[0]
    for setpoint in scenario.setpoints:
        if setpoint.t <= t:
            current = setpoint
    return tuple(s + o for s, o in zip(start, current.position))  # type: ignore[return-value]


def setpoint_error(scenario: Scenario, position: Sequence[float], target: Sequence[float]) -> float:
    """How far a vehicle is from its setpoint, m: attitude mode holds only the altitude, so
    there it is the vertical distance; position mode's is the 3-D one. The summary, flight.png
    and the live status line all measure it so."""
    if scenario.mode == 'attitude':
        return abs(position[2] - target[2])
    return math.dist(position, target)


def flight_figures(scenario: Scenario, vehicle: FlownVehicle, messages: list, result: VehicleResult,
                   detected_at: float | None = None) -> None:
    """Errors, tilt and pitch (and the figures around a fault) from a vehicle's recorded odometry, into result."""
    if not messages:
        return
    stamps = np.array([ns_from_time(m.header.stamp) for m in messages])
    order = np.argsort(stamps)
    t = stamps[order] * 1e-9
    ordered = [messages[i] for i in order]
    p = np.array([[m.pose.pose.position.x, m.pose.pose.position.y, m.pose.pose.position.z] for m in ordered])
    attitudes = [quaternion_from_msg(m.pose.pose.orientation) for m in ordered]
    targets = np.array([target_at(scenario, vehicle.start, ti) for ti in t])
    errors = np.array([setpoint_error(scenario, position, target) for position, target in zip(p, targets)])
    last_change = max((s.t for s in scenario.setpoints), default=0.0)
    settled = t >= min(last_change + 3.0, t[-1] - 1.0)
    result.states = len(t)
    result.first_state_s = float(t[0])  # 0 when the run is recorded from its start
    result.sim_time_s = float(t[-1])
    result.final_position_error_m = float(errors[-1])
    result.settled_rms_error_m = float(np.sqrt(np.mean(errors[settled] ** 2)))
    result.max_error_m = float(errors.max())
    result.peak_tilt_deg = math.degrees(max(tilt(q) for q in attitudes))  # Euler pitch stops at 90
    result.final_tilt_deg = math.degrees(tilt(attitudes[-1]))  # from level, whatever the heading
    result.faults = fault_figures(scenario.faults, t.tolist(), p[:, 2].tolist(),
                                  [m.twist.twist.angular.z for m in ordered], detected_at)


def summarise(scenario: Scenario, vehicles: Sequence[FlownVehicle], bag: Path,
              world_counts: Mapping[str, Mapping[str, str]], *, lockstep: bool, strict: bool,
              stop_codes: Sequence[tuple[str, int]] = (), detections: Mapping[str, float] | None = None) -> RunSummary:
    """Results and verdicts of a run from its bag and the world's last per-vehicle counters."""
    counts, odometry = read_bag(bag)
    summary = RunSummary({})
    losses = summary.problems if lockstep or strict else summary.warnings
    for vehicle in vehicles:
        result = VehicleResult()
        summary.vehicles[vehicle.namespace] = result
        flight_figures(scenario, vehicle, odometry.get(topic_in(vehicle.namespace, 'odom'), []), result,
                       (detections or {}).get(vehicle.namespace))
        world = world_counts.get(vehicle.namespace)
        if world is None:
            summary.problems.append(f'{vehicle.namespace}: the dynamics world never reported its counts')
            world = {}
        states = int(world.get('states_published', 0))
        for name in (*STATE_TOPICS, COMMAND_TOPIC):
            topic = topic_in(vehicle.namespace, name)
            result.recorded[name] = counts.get(topic, 0)
            if name == COMMAND_TOPIC:
                result.published[name] = int(world.get('command_stamps_accepted', 0)) if vehicle.own_commands else None
            else:
                result.published[name] = states
            expected = result.published[name]
            if expected is not None and result.recorded[name] < expected:
                losses.append(f'{topic}: the bag holds {result.recorded[name]} of the {expected} published '
                              f'({expected - result.recorded[name]} lost)')
        result.dropped_steps = int(world.get('dropped_steps', 0))
        result.failsafe_events = int(world.get('failsafe_events', 0))
        result.halted_reason = world.get('halted_reason', '')
        if result.dropped_steps:
            losses.append(f'{vehicle.namespace}: {result.dropped_steps} physics steps dropped (could not keep pace)')
        if result.failsafe_events:
            losses.append(f'{vehicle.namespace}: {result.failsafe_events} command-timeout failsafe(s)')
        if result.halted_reason:
            line = f'{vehicle.namespace}: model halted: {result.halted_reason}'
            if vehicle.shadow and scenario.expect_euler_halt:
                summary.notes.append(line + ' (expected by the scenario)')
            else:
                summary.problems.append(line)
        reached = float(world.get('sim_time', scenario.duration))  # no counts: said above, once
        if reached + 1e-9 < scenario.duration:
            summary.problems.append(f'{vehicle.namespace}: the world stopped at {reached:.3f} s of the '
                                    f'{scenario.duration:g} s flight')
    for name, code in stop_codes:
        if code == -signal.SIGABRT:
            summary.problems.append(f'{name} did not stop cleanly: it hung and was aborted (its threads\' stacks '
                                    f'are at the end of logs/{name}.log)')
        elif code != 0:
            summary.problems.append(f'{name} did not stop cleanly (status {code})')
    return summary


def summary_table(summary: RunSummary) -> str:
    header = (f'{"vehicle":<13} {"sim s":>7} {"final err m":>12} {"settled RMS m":>14} {"max err m":>10} '
              f'{"peak tilt °":>13} {"final tilt °":>13} {"odom in bag":>13}')
    rows = [header, '-' * len(header)]
    for name, r in summary.vehicles.items():
        recorded = f'{r.recorded.get("odom", 0)}/{r.published.get("odom")}'
        rows.append(f'{name:<13} {r.sim_time_s:7.2f} {r.final_position_error_m:12.4f} '
                    f'{r.settled_rms_error_m:14.4f} {r.max_error_m:10.3f} {r.peak_tilt_deg:13.1f} '
                    f'{r.final_tilt_deg:13.2f} {recorded:>13}')
    for name, r in summary.vehicles.items():
        if r.faults:
            f = r.faults
            rows.append(f'{name}: fault at {f["fault_at_s"]:g} s, found by the controller after '
                        f'{f["detection_latency_s"]:.3f} s, peak altitude loss {f["peak_altitude_loss_m"]:.3f} m, '
                        f'mean yaw rate after it {f["mean_yaw_rate_after_rad_s"]:+.3f} rad/s')
    for label, lines in (('FAILED', summary.problems), ('WARN', summary.warnings), ('note', summary.notes)):
        rows += [f'{label}: {line}' for line in lines]
    return '\n'.join(rows)


def write_results(output: Path, scenario: Scenario, summary: RunSummary, wall: float, *, mode: str,
                  timing: Mapping[str, float]) -> None:
    """summary.json and report.md in the results folder; timing: wall s of start-up, flight and teardown."""
    document = {'scenario': scenario.name, 'description': scenario.description, 'duration_s': scenario.duration,
                'mode': mode, 'wall_time_s': wall, 'timing_s': dict(timing), 'status': 'failed' if summary.failed else (
                    'warn' if summary.warnings else 'ok'),
                'problems': summary.problems, 'warnings': summary.warnings, 'notes': summary.notes,
                'vehicles': {name: asdict(result) for name, result in summary.vehicles.items()}}
    (output / 'summary.json').write_text(json.dumps(document, indent=2) + '\n')
    lines = [f'# Scenario `{scenario.name}`', '', scenario.description, '',
             f'Flown {mode} for {scenario.duration:g} s of sim time in {wall:.1f} s of wall time (start-up '
             f'{timing.get("startup", 0.0):.1f} s, flight {timing.get("flight", 0.0):.1f} s, teardown '
             f'{timing.get("teardown", 0.0):.1f} s). Figures and '
             'counts from the recorded bag (`summary.json`), against what the dynamics world published; the bag, '
             'poses and divergence are in `recording/`.', '', conditions_line(scenario, summary, timing), '',
             '```', summary_table(summary), '```', '']
    (output / 'report.md').write_text('\n'.join(lines))


def conditions_line(scenario: Scenario, summary: RunSummary, timing: Mapping[str, float]) -> str:
    """The run's conditions, every vehicle together: pace, dropped steps, lost messages, failsafes."""
    results = summary.vehicles.values()
    lost = sum(max(0, (published or 0) - r.recorded.get(name, 0)) for r in results
               for name, published in r.published.items() if published is not None)
    flight = timing.get('flight', 0.0)
    pace = f'{scenario.duration / flight:.2f}' if flight > 0.0 else 'n/a'
    return (f'Conditions: real-time factor {pace} (sim s per wall s of flight), '
            f'{sum(r.dropped_steps for r in results)} dropped physics steps, {lost} messages lost from the bag, '
            f'{sum(r.failsafe_events for r in results)} failsafes.')
