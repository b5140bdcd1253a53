"""The `hexa_dynamics` node: rotor-speed commands in; odometry, pose, IMU, rotor speeds out.

A thin adapter around `simulation.Simulator`. Two ways to run:

- free-running (default): a steady wall-clock timer paces sim time at `real_time_factor`;
  each tick integrates the physics steps that are due, at the fixed dt, and publishes at
  every publish period. The latest valid command is used; after `command_timeout` of sim
  time without one the motors spin down to zero (failsafe) until commands come back.
- lockstep (`lockstep: true`): after each publish period the node publishes `/clock` and
  the state, then waits for the command whose `header.stamp` equals that state's stamp,
  and only then steps. While it waits it republishes the same messages, same stamp, every
  `lockstep_republish_period` seconds of wall time, so a late subscriber or a lost message
  never stalls the loop. Only the first matching command counts.

`paused: true` holds sim time in either mode; in lockstep the awaited state is still
republished and its answer kept, so a run can start paused until every listener is there.

QoS: state topics are RELIABLE, KEEP_LAST 10, VOLATILE. The command subscription is
BEST_EFFORT, KEEP_LAST 1000, so reliable and best-effort publishers both connect; a
command lost on the way is recovered by the lockstep republish.
"""

from __future__ import annotations

import collections
import statistics
import sys
import threading
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import Imu, JointState

from hexa_dynamics.conversions import StateMessages, command_from_msg, diagnostics_msg
from hexa_dynamics.node_main import run
from hexa_dynamics.params import VehicleParameters
from hexa_dynamics.ros_parameters import DataclassParameters
from hexa_dynamics.simulation import Rejection, SimulationParameters, Simulator

STATE_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST)
# Deep enough that a lockstep follower, fed ahead by another vehicle's controller, keeps up.
COMMAND_QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.BEST_EFFORT, history=HistoryPolicy.KEEP_LAST)
DIAGNOSTICS_PERIOD = 0.5  # s of wall time between /diagnostics messages
MAX_CATCH_UP = 0.25  # s of sim time a free-running tick may integrate before it drops time
PAUSED_POLL = 0.01  # s of wall time between looks at the paused flag, free-running


class DynamicsNode(Node):
    """Simulates one hexacopter and publishes its state."""

    def __init__(self) -> None:
        super().__init__('hexa_dynamics')
        self._parameter_set = DataclassParameters(self, (VehicleParameters, SimulationParameters), self._reconfigure)
        vehicle, simulation = self._parameter_set.values
        self._sim = Simulator(vehicle, simulation)
        self._messages = StateMessages(self._sim.frames, vehicle.rotor_names)
        # A RELIABLE, VOLATILE publisher matches any volatile subscriber, so the default QoS-event
        # handlers would only add waitables that every executor iteration has to scan.
        quiet = {'qos_profile': STATE_QOS, 'event_callbacks': PublisherEventCallbacks(use_default_callbacks=False)}
        self._odometry_pub = self.create_publisher(Odometry, 'odom', **quiet)
        self._pose_pub = self.create_publisher(PoseStamped, 'pose', **quiet)
        self._imu_pub = self.create_publisher(Imu, 'imu', **quiet)
        self._motor_pub = self.create_publisher(JointState, 'motor_speed', **quiet)
        self._clock_pub = self.create_publisher(ClockMsg, '/clock', **quiet) if simulation.publish_clock else None
        self._diagnostics_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        # Any publisher matches a BEST_EFFORT, VOLATILE subscription: QoS events cannot fire.
        self.create_subscription(JointState, 'command/motor_speed', self._on_command, COMMAND_QOS,
                                 event_callbacks=SubscriptionEventCallbacks(use_default_callbacks=False))
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._last_publish_wall = 0.0
        self._wait_started_wall = time.monotonic()
        self._longest_wait = 0.0
        self._physics_thread: threading.Thread | None = None
        self._stopping = threading.Event()
        self._lock = threading.Lock()
        self._lateness: collections.deque[float] = collections.deque(maxlen=10_000)  # s, free-running
        # Lockstep periods, s: (waiting for the command, physics, building and publishing the state)
        self._period_costs: collections.deque[tuple[float, float, float]] = collections.deque(maxlen=2_000)
        self.create_timer(DIAGNOSTICS_PERIOD, self._publish_diagnostics, clock=self._steady)
        if simulation.lockstep:
            self.create_timer(simulation.lockstep_republish_period, self._republish_if_waiting, clock=self._steady)
        else:
            self._start_free_running()
        self._publish_state()
        self.get_logger().info(
            f'{simulation.attitude_representation} model, {vehicle.rotor_count} rotors, '
            f'{simulation.physics_rate:g} Hz physics, {simulation.publish_rate:g} Hz publish, '
            f'{"lockstep" if simulation.lockstep else f"free-running x{simulation.real_time_factor:g}"}, '
            f'frames {self._sim.frames.world_frame} -> {self._sim.frames.body_frame}'
        )

    @property
    def busy_wait(self) -> float:
        """Wall time, s, the executor polls for a command before sleeping: only in lockstep."""
        simulation = self._sim.simulation
        return simulation.lockstep_busy_wait if simulation.lockstep else 0.0

    # -- commands -------------------------------------------------------------------------

    def _on_command(self, msg: JointState) -> None:
        names, speeds, stamp_ns = command_from_msg(msg)
        with self._lock:
            verdict = self._sim.submit(names, speeds, stamp_ns)
            if verdict.accepted and self._sim.simulation.lockstep:
                self._step_lockstep()
        if not verdict.accepted and verdict.rejection not in (Rejection.DUPLICATE_STAMP, Rejection.QUEUED):
            # Duplicates are routine: a client answering republished states sends them.
            self.get_logger().warning(
                f'command rejected ({verdict.rejection.value}): {verdict.detail}', throttle_duration_sec=1.0
            )
        elif verdict.clamped:
            self.get_logger().warning(
                f'command speeds clamped to [0, {self._sim.vehicle.max_rotor_speed:g}] rad/s: {speeds}',
                throttle_duration_sec=1.0,
            )

    # -- time -----------------------------------------------------------------------------

    def _step_lockstep(self) -> None:
        """Step every publish period that has its answer, unless time is paused. Holds the lock."""
        sim = self._sim
        while sim.ready_to_step:
            started = time.monotonic()
            wait = started - self._wait_started_wall
            self._longest_wait = max(self._longest_wait, wait)
            sim.advance(sim.simulation.steps_per_publish)
            stepped = time.monotonic()
            self._publish_state()
            self._period_costs.append((wait, stepped - started, time.monotonic() - stepped))
            # A follower may already hold the answer to the state it just published.
            queued = sim.take_queued()
            if queued is not None:
                sim.submit(*queued, sim.time_ns)

    def _start_free_running(self) -> None:
        self._physics_thread = threading.Thread(target=self._free_run, name='hexa_physics', daemon=True)
        self._physics_thread.start()

    def _free_run(self) -> None:
        """Pace sim time against the steady wall clock; integrate and publish what is due.

        A thread of its own, sleeping between steps, costs far less CPU than a 1 kHz
        executor timer; commands, parameters and diagnostics share the simulator under a lock.
        """
        sim = self._sim
        origin_wall, origin_step, pace = time.monotonic(), sim.step_index, None
        while not self._stopping.is_set():
            with self._lock:
                simulation = sim.simulation
                now = time.monotonic()
                steps_per_second = 0.0 if simulation.paused else simulation.real_time_factor * simulation.physics_rate
                if pace != steps_per_second:  # start, pause, resume or a new real_time_factor: re-anchor
                    origin_wall, origin_step, pace = now, sim.step_index, steps_per_second
                if not pace:  # paused: sim time holds
                    next_due = now + PAUSED_POLL
                else:
                    behind = origin_step + int((now - origin_wall) * pace) - sim.step_index
                    if behind > 0:
                        self._lateness.append(now - origin_wall - (sim.step_index + 1 - origin_step) / pace)
                    limit = int(MAX_CATCH_UP * simulation.physics_rate)
                    if behind > limit:
                        # Cannot keep up: drop the backlog rather than spiral, and count it.
                        sim.counters['dropped_steps'] += behind - limit
                        origin_step -= behind - limit
                        behind = limit
                    self._advance_publishing(behind)
                    next_due = origin_wall + (sim.step_index + 1 - origin_step) / pace
            self._stopping.wait(max(0.0, next_due - time.monotonic()))

    def _advance_publishing(self, steps: int) -> None:
        """Integrate `steps` physics steps, publishing at every publish period. Holds the lock."""
        sim = self._sim
        steps_per_publish = sim.simulation.steps_per_publish
        while steps > 0:
            chunk = min(steps, steps_per_publish - sim.step_index % steps_per_publish)
            sim.advance(chunk)
            steps -= chunk
            if sim.step_index % steps_per_publish == 0:
                self._publish_state()

    def destroy_node(self) -> None:
        self._stopping.set()
        if self._physics_thread is not None:
            self._physics_thread.join(timeout=2.0)
        super().destroy_node()

    def _republish_if_waiting(self) -> None:
        now = time.monotonic()
        if now - self._last_publish_wall < self._sim.simulation.lockstep_republish_period:
            return
        self._sim.counters['lockstep_republishes'] += 1
        self._send()
        wait = now - self._wait_started_wall
        self._longest_wait = max(self._longest_wait, wait)
        if wait > self._sim.simulation.lockstep_warn_after:
            self.get_logger().warning(
                f'lockstep: waiting {wait:.1f} s for the command stamped {self._messages.stamp_ns} ns '
                f'on {self.resolve_topic_name("command/motor_speed")}', throttle_duration_sec=5.0,
            )

    # -- output ---------------------------------------------------------------------------

    def _publish_state(self) -> None:
        self._messages.fill(self._sim.model, self._sim.state, self._sim.time_ns)
        self._send()
        self._wait_started_wall = self._last_publish_wall

    def _send(self) -> None:
        messages = self._messages
        if self._clock_pub is not None:
            self._clock_pub.publish(messages.clock)
        # Serialising a message nobody subscribes to is wasted time in the lockstep loop.
        for publisher, message in ((self._odometry_pub, messages.odometry), (self._pose_pub, messages.pose),
                                   (self._imu_pub, messages.imu), (self._motor_pub, messages.motor_speed)):
            if publisher.get_subscription_count():
                publisher.publish(message)
        self._last_publish_wall = time.monotonic()

    def _publish_diagnostics(self) -> None:
        with self._lock:
            self._publish_diagnostics_locked()

    def _publish_diagnostics_locked(self) -> None:
        sim = self._sim
        if sim.halted_reason:
            level, message = DiagnosticStatus.ERROR, f'model halted: {sim.halted_reason}'
        elif sim.simulation.paused:
            level, message = DiagnosticStatus.OK, 'paused: sim time held'
        elif sim.failsafe_active and sim.counters['commands_accepted']:
            level, message = DiagnosticStatus.WARN, 'failsafe: command timeout, motors spun down'
        elif sim.failsafe_active:
            level, message = DiagnosticStatus.OK, 'waiting for the first command; motors off'
        else:
            level, message = DiagnosticStatus.OK, 'running'
        waiting = time.monotonic() - self._wait_started_wall if sim.simulation.lockstep else 0.0
        values = {
            'sim_time': f'{sim.time_ns / 1e9:.9f}',
            'physics_steps': sim.step_index,
            'attitude_representation': sim.simulation.attitude_representation,
            'lockstep': sim.simulation.lockstep,
            'paused': sim.simulation.paused,
            'lockstep_awaited_stamp_ns': self._messages.stamp_ns if sim.simulation.lockstep else '',
            'lockstep_current_wait': f'{waiting:.3f}',
            'lockstep_longest_wait': f'{self._longest_wait:.3f}',
            'failsafe_active': sim.failsafe_active,
            'on_ground': sim.state.on_ground,
            'commands_accepted': sim.counters['commands_accepted'],
        }
        if self._period_costs:
            for index, name in enumerate(('wait', 'physics', 'publish')):
                median = statistics.median(cost[index] for cost in self._period_costs)
                values[f'lockstep_{name}_median_us'] = f'{1e6 * median:.0f}'
        if self._lateness:
            ordered = sorted(self._lateness)
            values['step_lateness_p99_ms'] = f'{1e3 * ordered[int(0.99 * (len(ordered) - 1))]:.3f}'
            values['step_lateness_max_ms'] = f'{1e3 * ordered[-1]:.3f}'
        for key in ('queued_future_commands', 'clamped_speeds', 'rejected_non_finite', 'rejected_wrong_length',
                    'rejected_unknown_rotor_name', 'rejected_stale_stamp', 'rejected_future_stamp', 'duplicate_answer',
                    'lockstep_republishes', 'failsafe_events', 'dropped_steps', 'model_halted'):
            values[key] = sim.counters[key]
        self._diagnostics_pub.publish(diagnostics_msg(
            sim.time_ns, f'{self.get_name()}: simulation', self.get_namespace(), level, message, values=values,
        ))

    # -- parameters -----------------------------------------------------------------------

    def _reconfigure(self, values: tuple) -> None:
        vehicle, simulation = values
        with self._lock:
            self._sim.reconfigure(vehicle, simulation)
            if simulation.lockstep:
                self._step_lockstep()  # resumed with the awaited answer already in
        self.get_logger().info('parameters updated')


def main(args: list[str] | None = None) -> int:
    return run(DynamicsNode, 'hexa_dynamics', args)


if __name__ == '__main__':
    sys.exit(main())
