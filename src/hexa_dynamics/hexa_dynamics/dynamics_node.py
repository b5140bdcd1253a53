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

QoS: state topics are RELIABLE, KEEP_LAST 10, VOLATILE. The command subscription is
BEST_EFFORT, KEEP_LAST 10, so reliable and best-effort publishers both connect; a command
lost on the way is recovered by the lockstep republish.
"""

from __future__ import annotations

import sys
import time

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import Imu, JointState

from hexa_dynamics.conversions import StateMessages, command_from_msg, diagnostics_msg
from hexa_dynamics.params import VehicleParameters
from hexa_dynamics.ros_parameters import DataclassParameters, ParameterError
from hexa_dynamics.simulation import SimulationParameters, Simulator

STATE_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST)
COMMAND_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT, history=HistoryPolicy.KEEP_LAST)
DIAGNOSTICS_PERIOD = 0.5  # s of wall time between /diagnostics messages
MAX_CATCH_UP = 0.25  # s of sim time a free-running tick may integrate before it drops time


class DynamicsNode(Node):
    """Simulates one hexacopter and publishes its state."""

    def __init__(self) -> None:
        super().__init__('hexa_dynamics')
        self._parameter_set = DataclassParameters(self, (VehicleParameters, SimulationParameters), self._reconfigure)
        vehicle, simulation = self._parameter_set.values
        self._sim = Simulator(vehicle, simulation)
        self._messages = StateMessages(self._sim.frames, vehicle.rotor_names)
        self._odometry_pub = self.create_publisher(Odometry, 'odom', STATE_QOS)
        self._pose_pub = self.create_publisher(PoseStamped, 'pose', STATE_QOS)
        self._imu_pub = self.create_publisher(Imu, 'imu', STATE_QOS)
        self._motor_pub = self.create_publisher(JointState, 'motor_speed', STATE_QOS)
        self._clock_pub = self.create_publisher(ClockMsg, '/clock', STATE_QOS) if simulation.publish_clock else None
        self._diagnostics_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.create_subscription(JointState, 'command/motor_speed', self._on_command, COMMAND_QOS)
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._last_publish_wall = 0.0
        self._wait_started_wall = time.monotonic()
        self._longest_wait = 0.0
        self._free_timer = None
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

    # -- commands -------------------------------------------------------------------------

    def _on_command(self, msg: JointState) -> None:
        names, speeds, stamp_ns = command_from_msg(msg)
        verdict = self._sim.submit(names, speeds, stamp_ns)
        if not verdict.accepted:
            if verdict.rejection.value != 'duplicate_answer':
                self.get_logger().warning(
                    f'command rejected ({verdict.rejection.value}): {verdict.detail}', throttle_duration_sec=1.0
                )
            return
        if verdict.clamped:
            self.get_logger().warning(
                f'command speeds clamped to [0, {self._sim.vehicle.max_rotor_speed:g}] rad/s: {speeds}',
                throttle_duration_sec=1.0,
            )
        if self._sim.simulation.lockstep:
            wait = time.monotonic() - self._wait_started_wall
            self._longest_wait = max(self._longest_wait, wait)
            self._sim.advance(self._sim.simulation.steps_per_publish)
            self._publish_state()

    # -- time -----------------------------------------------------------------------------

    def _start_free_running(self) -> None:
        simulation = self._sim.simulation
        if self._free_timer is not None:
            self.destroy_timer(self._free_timer)
        self._origin_wall = time.monotonic()
        self._origin_step = self._sim.step_index
        # At most 1 kHz of wall-clock ticks; a tick runs every step that is due.
        period = max(simulation.dt / simulation.real_time_factor, 1e-3)
        self._free_timer = self.create_timer(period, self._free_running_tick, clock=self._steady)

    def _free_running_tick(self) -> None:
        simulation = self._sim.simulation
        elapsed = time.monotonic() - self._origin_wall
        due = self._origin_step + int(elapsed * simulation.real_time_factor * simulation.physics_rate)
        behind = due - self._sim.step_index
        limit = int(MAX_CATCH_UP * simulation.physics_rate)
        if behind > limit:
            # Cannot keep up: drop the backlog rather than spiral, and say so.
            self._sim.counters['dropped_steps'] += behind - limit
            self._origin_step -= behind - limit
            behind = limit
        steps_per_publish = simulation.steps_per_publish
        while behind > 0:
            to_boundary = steps_per_publish - self._sim.step_index % steps_per_publish
            chunk = min(behind, to_boundary)
            self._sim.advance(chunk)
            behind -= chunk
            if self._sim.step_index % steps_per_publish == 0:
                self._publish_state()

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
        self._odometry_pub.publish(messages.odometry)
        self._pose_pub.publish(messages.pose)
        self._imu_pub.publish(messages.imu)
        self._motor_pub.publish(messages.motor_speed)
        self._last_publish_wall = time.monotonic()

    def _publish_diagnostics(self) -> None:
        sim = self._sim
        if sim.halted_reason:
            level, message = DiagnosticStatus.ERROR, f'model halted: {sim.halted_reason}'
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
            'lockstep_awaited_stamp_ns': self._messages.stamp_ns if sim.simulation.lockstep else '',
            'lockstep_current_wait': f'{waiting:.3f}',
            'lockstep_longest_wait': f'{self._longest_wait:.3f}',
            'failsafe_active': sim.failsafe_active,
            'on_ground': sim.state.on_ground,
            'commands_accepted': sim.counters['commands_accepted'],
        }
        for key in ('clamped_speeds', 'rejected_non_finite', 'rejected_wrong_length', 'rejected_unknown_rotor_name',
                    'rejected_stale_stamp', 'rejected_future_stamp', 'duplicate_answer', 'lockstep_republishes',
                    'failsafe_events', 'dropped_steps', 'model_halted'):
            values[key] = sim.counters[key]
        self._diagnostics_pub.publish(diagnostics_msg(
            sim.time_ns, f'{self.get_name()}: simulation', self.get_namespace(), level, message, values=values,
        ))

    # -- parameters -----------------------------------------------------------------------

    def _reconfigure(self, values: tuple) -> None:
        vehicle, simulation = values
        previous = self._sim.simulation
        self._sim.reconfigure(vehicle, simulation)
        if not simulation.lockstep and simulation.real_time_factor != previous.real_time_factor:
            self._start_free_running()
        self.get_logger().info('parameters updated')


def main(args: list[str] | None = None) -> int:
    rclpy.init(args=args)
    node = None
    try:
        node = DynamicsNode()
        rclpy.spin(node)
    except ParameterError as error:
        print(f'hexa_dynamics: invalid parameter: {error}', file=sys.stderr)
        return 1
    except ValueError as error:  # e.g. a start pose the model refuses
        print(f'hexa_dynamics: cannot start: {error}', file=sys.stderr)
        return 1
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
