"""What the suite hears of a run on /diagnostics and /clock, and what it concludes from it.

The world's per-vehicle counters, its own status, each controller's queue and the bench's
recorded counts, as each last said them; when the world is done; how many messages the bench
must hold; and the one-line status a person watches. No rclpy here.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from hexa_bench.bringup.flight_summary import every_state_answered, setpoint_error, target_at
from hexa_bench.bringup.scenario import FlownVehicle, Scenario
from hexa_bench.recording.recorded_topics import (
    COMMAND_TOPIC,
    STATE_TOPIC_NAMES,
    TRUTH_TOPIC_NAMES,
    matched_publishers,
    recorded_counts,
)
from hexa_common.ros.conversions import ns_from_time
from hexa_common.ros.diagnostics import status_values
from hexa_common.ros.interface import WIND, topic_in

WORLD_STATUS = 'hexa_dynamics: world'
VEHICLE_STATUS = 'hexa_dynamics: simulation'


class RunWatch:
    """The newest word of the world, its vehicles, the controllers and the bench."""

    def __init__(self, flown: Sequence[FlownVehicle], duration: float, wind: bool = False,
                 measured: bool = False) -> None:
        """wind: the world models the air, so each vehicle's `wind` is expected in the bag, one per state;
        measured: the world measures, so each vehicle's `ground_truth/*` are too."""
        self.flown, self.duration, self.wind, self.measured = list(flown), duration, wind, measured
        self.world_counts: dict[str, dict[str, str]] = {}  # per vehicle, its newest /diagnostics values
        self.world_status: dict[str, str] = {}
        self.bench_counts: dict[str, int] = {}  # messages the bench holds, by topic, as it last said
        self.bench_publishers: dict[str, int] = {}  # command publishers matched to the bench, by topic
        self.queued_setpoints: dict[str, int] = {}  # per controller, as it last said
        self.trajectories_accepted: dict[str, int] = {}  # per controller, as it last said
        self.failures_detected: dict[str, float] = {}  # per controller, when it first found a stopped rotor, s
        self.clock_ns = -1

    def on_clock(self, msg: Any) -> None:
        self.clock_ns = max(self.clock_ns, ns_from_time(msg.clock))

    def on_diagnostics(self, msg: Any) -> None:
        for status in msg.status:
            values = status_values(status)
            if status.name == VEHICLE_STATUS:
                self.world_counts[status.hardware_id] = values
            elif status.name == WORLD_STATUS:
                self.world_status = values
                # The world's status says its sim time twice a second: a world holding still (at a fault's
                # time, or finished) sends its last /clock once, and a run that missed that one over the
                # suite's loopback UDP waited for ever (seen about one run in eight with wind and a fault).
                if 'sim_time' in values:
                    self.clock_ns = max(self.clock_ns, round(float(values['sim_time']) * 1e9))
            elif 'hexa_controller' in status.name:
                self.queued_setpoints[status.hardware_id] = int(values.get('queued_setpoints', 0))
                self.trajectories_accepted[status.hardware_id] = int(values.get('trajectories_accepted', 0))
                if values.get('first_failure_detected_s'):
                    self.failures_detected[status.hardware_id] = float(values['first_failure_detected_s'])
            elif 'hexa_bench' in status.name:
                self.bench_counts = recorded_counts(values)
                self.bench_publishers = matched_publishers(values)

    @property
    def sim_time(self) -> float:
        """The world's newest sim time, s (from /clock, and from its status)."""
        return max(self.clock_ns, 0) * 1e-9

    def world_done(self) -> bool:
        """The world has stopped at the duration and has said so, with every vehicle's counts."""
        end = self.duration - 1e-9
        return (self.world_status.get('finished') == 'True'
                and all(float(self.world_counts.get(v.namespace, {}).get('sim_time', -1.0)) >= end
                        for v in self.flown))

    def unanswered_last_states(self) -> list[str]:
        """Lockstep: the vehicles flying their own commands whose every published state the world has not yet
        counted an answer to. It says `finished` as soon as it publishes the last state, so its first counts
        after that can lack the answer to that state, which the bench still records: the count would be one
        short until the world counts it."""
        unanswered = []
        for vehicle in self.flown:
            counts = self.world_counts.get(vehicle.namespace, {})
            if vehicle.own_commands and not every_state_answered(counts):
                unanswered.append(vehicle.namespace)
        return unanswered

    def last_answers_counted(self) -> bool:
        """Lockstep: the world has counted an answer to every state it published (`unanswered_last_states`)."""
        return not self.unanswered_last_states()

    def expected_counts(self) -> dict[str, int]:
        """Messages the bench must hold per topic: what the world says it published and accepted."""
        expected = {}
        for vehicle in self.flown:
            counts = self.world_counts[vehicle.namespace]
            for name in (*STATE_TOPIC_NAMES, *((WIND.name,) if self.wind else ()),
                         *(TRUTH_TOPIC_NAMES if self.measured else ())):
                expected[topic_in(vehicle.namespace, name)] = int(counts.get('states_published', 0))
            if vehicle.own_commands:
                expected[topic_in(vehicle.namespace, COMMAND_TOPIC)] = int(counts.get('command_stamps_accepted', 0))
        return expected

    def unheard_controllers(self) -> list[str]:
        """The command topics of the controlled vehicles that no publisher is matched to at the bench yet."""
        return [topic for topic in (topic_in(v.namespace, COMMAND_TOPIC) for v in self.flown if v.own_commands)
                if not self.bench_publishers.get(topic, 0)]

    def bench_holds(self, expected: dict[str, int]) -> bool:
        return all(self.bench_counts.get(topic, 0) >= n for topic, n in expected.items())


def status_line(scenario: Scenario, vehicle: FlownVehicle, odometry: Any, sim_time: float,
                real_time_factor: float) -> str:
    """Sim time, real-time factor, the vehicle's position (ENU) and its setpoint error, as the summary measures it."""
    p = odometry.pose.pose.position
    t = ns_from_time(odometry.header.stamp) * 1e-9
    error = setpoint_error(scenario, (p.x, p.y, p.z), target_at(scenario, vehicle.start, t))
    what = 'altitude error' if scenario.mode == 'attitude' else 'position error'
    return (f'\rt = {sim_time:6.2f} s  RTF {real_time_factor:5.2f}x  {vehicle.namespace}: '
            f'({p.x:6.2f}, {p.y:6.2f}, {p.z:6.2f}) m  {what} {error:6.3f} m')
