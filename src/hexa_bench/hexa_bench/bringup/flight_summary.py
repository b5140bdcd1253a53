"""What a suite run flew and recorded, from its bag, and what went wrong, by name.

The figures and the counts come from the bag the bench wrote, not from anything heard on
the way: a state the recorder lost is a state the summary does not count. The bag is read
once, a message at a time, into running figures: the suite's memory does not grow with
the number of vehicles or the length of the flight (BENCHMARKS.md measures it). Each count is
set against what the dynamics world says it published (its own counters), and every
shortfall, dropped step, failsafe, model halt or unclean stop is named. In lockstep any of
them fails the run; free-running they are warnings unless the run is strict.
"""

from __future__ import annotations

import math
import signal
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from hexa_bench.bringup.faults import FaultWindow
from hexa_bench.bringup.scenario import FlownVehicle, Scenario
from hexa_bench.recording.recorded_topics import COMMAND_TOPIC, STATE_TOPIC_NAMES, TRUTH_TOPIC_NAMES, flown_odometry
from hexa_bench.recording.recorder import read_raw, recording_parts
from hexa_common.core.rotations import tilt
from hexa_common.ros.cdr.layout import serialized_stamp_ns
from hexa_common.ros.cdr.stamped import OdometryFields, serialized_odometry
from hexa_common.ros.cdr.tf_message import serialized_tf_stamp_ns
from hexa_common.ros.interface import CLOCK, COMMAND_TRAJECTORY, TF, topic_in

if TYPE_CHECKING:
    from hexa_bench.bringup.processes import StopReport


@dataclass
class VehicleResult:
    """One vehicle's flight, as recorded, and the world's own counts beside it."""

    states: int = 0
    first_state_s: float = math.nan
    sim_time_s: float = 0.0
    final_position_error_m: float = math.nan
    settled_rms_error_m: float = math.nan
    max_error_m: float = math.nan
    tracking_rms_m: float = math.nan  # RMS error over the scenario's trajectory, from its start to its end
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


class StampTally:
    """Distinct stamps per topic of a recording read once, in constant memory.

    The bench writes each topic's states with increasing stamps (its ledger keeps the first copy
    of each), so a stamp equal to the last one of its topic is a republished copy and one below
    it cannot come from the bench: such stamps are counted as out of order, and the summary names
    them, instead of any memory of every stamp ever seen.
    """

    def __init__(self) -> None:
        self.counts: dict[str, int] = {}
        self.out_of_order: dict[str, int] = {}
        self._last: dict[str, int] = {}

    def add(self, topic: str, stamp: int | None) -> bool:
        """Whether this message is a state not counted yet."""
        last = self._last.get(topic)
        if stamp is None or (last is not None and stamp <= last):
            if stamp is None or stamp < last:
                self.out_of_order[topic] = self.out_of_order.get(topic, 0) + 1
            return False
        self._last[topic] = stamp
        self.counts[topic] = self.counts.get(topic, 0) + 1
        return True


def target_at(scenario: Scenario, start: Sequence[float], t: float) -> tuple[float, float, float]:
    """The setpoint position in force at sim time t, ENU, for a vehicle starting at `start`: the scenario's
    trajectory sampled at t from its start until a later setpoint takes over, as the controller flies it."""
    if not scenario.setpoints:
        return tuple(start)  # type: ignore[return-value]
    current = scenario.setpoints[0]
    for setpoint in scenario.setpoints:
        if setpoint.t <= t:
            current = setpoint
    offset = current.position
    reference = scenario.trajectory
    if reference is not None and current.t < reference.t <= t:
        offset = reference.trajectory.sample(t - reference.t).position
    return tuple(s + o for s, o in zip(start, offset))  # type: ignore[return-value]


def setpoint_error(scenario: Scenario, position: Sequence[float], target: Sequence[float]) -> float:
    """How far a vehicle is from its setpoint, m: attitude mode holds only the altitude, so
    there it is the vertical distance; position mode's is the 3-D one. The summary, flight.png
    and the live status line all measure it so."""
    if scenario.mode == 'attitude':
        return abs(position[2] - target[2])
    return math.dist(position, target)


class FlightTrack:
    """One vehicle's errors, tilt and the figures around a fault, from its recorded odometry one state at a
    time (in stamp order), into a VehicleResult: a flight of any length costs the same memory."""

    def __init__(self, scenario: Scenario, vehicle: FlownVehicle, end_s: float, detected_at: float | None) -> None:
        """end_s: where the flight ended, s of sim time; the errors are settled from 3 s after the last
        setpoint change, or over the last second when the flight is shorter."""
        self._scenario, self._vehicle = scenario, vehicle
        last_change = max((s.t for s in scenario.setpoints), default=0.0)
        reference = scenario.trajectory  # tracked from its start to its end; settled after it
        self._tracking = (reference.t, reference.end) if reference is not None else (math.inf, -math.inf)
        self._settled_from = min(max(last_change, self._tracking[1]) + 3.0, end_s - 1.0)
        self._tracking_squares, self._tracked = 0.0, 0
        self._fault = FaultWindow(scenario.faults, detected_at)
        self._states = self._settled = 0
        self._first = self._last = math.nan
        self._squares = self._largest = self._peak_tilt = 0.0
        self._final_error = self._final_tilt = math.nan

    def add(self, odometry: OdometryFields) -> None:
        t = odometry.stamp_ns * 1e-9
        position = odometry.position
        error = setpoint_error(self._scenario, position, target_at(self._scenario, self._vehicle.start, t))
        attitude_tilt = tilt(odometry.orientation)
        if not self._states:
            self._first = t
        self._states += 1
        self._last, self._final_error, self._final_tilt = t, error, attitude_tilt
        self._largest = max(self._largest, error)
        self._peak_tilt = max(self._peak_tilt, attitude_tilt)  # Euler pitch stops at 90
        if t >= self._settled_from:
            self._squares += error * error
            self._settled += 1
        if self._tracking[0] <= t <= self._tracking[1]:
            self._tracking_squares += error * error
            self._tracked += 1
        self._fault.add(t, position[2], odometry.angular[2])

    def finish(self, result: VehicleResult) -> None:
        result.faults = self._fault.figures(bool(self._states))
        if not self._states:
            return
        result.states = self._states
        result.first_state_s = self._first  # 0 when the run is recorded from its start
        result.sim_time_s = self._last
        result.final_position_error_m = self._final_error
        result.settled_rms_error_m = math.sqrt(self._squares / self._settled) if self._settled else math.nan
        result.max_error_m = self._largest
        if self._tracked:
            result.tracking_rms_m = math.sqrt(self._tracking_squares / self._tracked)
        result.peak_tilt_deg = math.degrees(self._peak_tilt)
        result.final_tilt_deg = math.degrees(self._final_tilt)  # from level, whatever the heading


def _read_flight(bag: Path, vehicles: Sequence[FlownVehicle], tracks: Mapping[str, FlightTrack]) -> StampTally:
    """The vehicles' stamped messages once: the states counted per topic, each odometry given to its track."""
    tally = StampTally()
    if not recording_parts(bag):
        return tally
    topics = {topic_in(v.namespace, name) for v in vehicles
              for name in (*STATE_TOPIC_NAMES, *TRUTH_TOPIC_NAMES, COMMAND_TOPIC, COMMAND_TRAJECTORY.name)}
    for topic, _time, data in read_raw(bag, topics | {CLOCK.name, TF.name}):
        stamp = serialized_tf_stamp_ns(data) if topic == TF.name else serialized_stamp_ns(data)
        if tally.add(topic, stamp) and topic in tracks:
            tracks[topic].add(serialized_odometry(data))
    return tally


def every_state_answered(counts: Mapping[str, str]) -> bool:
    """Whether a lockstep vehicle's /diagnostics values count an answer to each state the world published (true
    before it has said anything)."""
    return int(counts.get('command_stamps_accepted', 0)) >= int(counts.get('states_published', 0))


def summarise(scenario: Scenario, vehicles: Sequence[FlownVehicle], bag: Path,
              world_counts: Mapping[str, Mapping[str, str]], *, lockstep: bool, strict: bool,
              stops: Sequence[StopReport] = (), detections: Mapping[str, float] | None = None) -> RunSummary:
    """Results and verdicts of a run from its bag and the world's last per-vehicle counters.

    `stops` say how each node ended: a status other than 0 fails the run, but a node that only cut its
    middleware teardown short, its own work done, is a warning, which fails a strict run.
    """
    judged = flown_odometry(bool(scenario.sensors))  # the truth
    tracks = {judged.under(v.namespace): FlightTrack(
        scenario, v, float(world_counts.get(v.namespace, {}).get('sim_time', scenario.duration)),
        (detections or {}).get(v.namespace)) for v in vehicles}
    tally = _read_flight(bag, vehicles, tracks)
    counts = tally.counts
    summary = RunSummary({})
    losses = summary.problems if lockstep or strict else summary.warnings
    for topic, count in sorted(tally.out_of_order.items()):
        summary.problems.append(f'{topic}: {count} messages in the bag are stamped before one written ahead of them')
    for vehicle in vehicles:
        result = VehicleResult()
        summary.vehicles[vehicle.namespace] = result
        tracks[judged.under(vehicle.namespace)].finish(result)
        world = world_counts.get(vehicle.namespace)
        if world is None:
            summary.problems.append(f'{vehicle.namespace}: the dynamics world never reported its counts')
            world = {}
        states = int(world.get('states_published', 0))
        sent = (COMMAND_TRAJECTORY.name,) if scenario.trajectory is not None and vehicle.own_commands else ()
        truth = TRUTH_TOPIC_NAMES if scenario.sensors else ()
        for name in (*STATE_TOPIC_NAMES, *truth, COMMAND_TOPIC, *sent):
            topic = topic_in(vehicle.namespace, name)
            result.recorded[name] = counts.get(topic, 0)
            if name == COMMAND_TRAJECTORY.name:
                result.published[name] = 1  # the suite sends each controlled vehicle its reference once
            elif name == COMMAND_TOPIC:
                result.published[name] = int(world.get('command_stamps_accepted', 0)) if vehicle.own_commands else None
            else:
                result.published[name] = states
            expected = result.published[name]
            if expected is not None and result.recorded[name] < expected:
                losses.append(f'{topic}: the bag holds {result.recorded[name]} of the {expected} published '
                              f'({expected - result.recorded[name]} lost)')
        if lockstep and vehicle.own_commands and not every_state_answered(world):  # StartupWaits.last_answers
            answered = result.published[COMMAND_TOPIC]
            summary.warnings.append(f'{vehicle.namespace}: the world counted answers to {answered} of its {states} '
                                    'states: its controller did not answer the last in time')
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
    # The world sends one /clock and one /tf a period for all its vehicles: the bench must hold each as well.
    periods = max((int(world.get('states_published', 0)) for world in world_counts.values()), default=0)
    for topic, held in ((topic, counts.get(topic, 0)) for topic in (CLOCK.name, TF.name)):
        if held < periods:
            losses.append(f'{topic}: the bag holds {held} of the {periods} published ({periods - held} lost)')
    for namespace, found in (detections or {}).items():  # a rotor declared failed that never was: a false alarm
        if namespace in summary.vehicles and (not scenario.faults or found < scenario.faults[0].t):
            summary.problems.append(f'{namespace}: its controller declared a rotor failed at {found:.3f} s, before '
                                    'any rotor of the scenario stopped')
    for name, code, site, teardown_ran_over in stops:
        if code == -signal.SIGABRT:
            summary.problems.append(f'{name} did not stop cleanly: it hung{f" in {site}" if site else ""} and was '
                                    f'aborted (its threads\' stacks are at the end of logs/{name}.log)')
        elif teardown_ran_over:
            (summary.problems if strict else summary.warnings).append(
                f'{name}: its middleware teardown ran past its limit{f" in {site}" if site else ""}, so it left '
                f'without it, its own work done (its threads\' stacks are at the end of logs/{name}.log)')
        elif code != 0:
            summary.problems.append(f'{name} did not stop cleanly (status {code})')
    return summary
