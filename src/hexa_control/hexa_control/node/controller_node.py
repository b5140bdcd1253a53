"""The `hexa_controller` node: odometry and setpoints or trajectories in, six rotor speeds out.

A thin adapter around `controller.CascadedController`. For each odometry message it
computes one command and publishes it on `command/motor_speed` with the odometry's stamp,
so a lockstep dynamics node takes it as the answer to that state. A repeated odometry
(the same stamp, as lockstep republishes it) is answered with the same command again.
The time step is the difference of odometry stamps, which are sim time.

Modes (`mode`): `position` tracks the setpoint position and heading; `attitude` tracks the
setpoint orientation and holds the setpoint altitude. Before any setpoint it holds where it
is, or idles on the ground.

Setpoints take effect at their `header.stamp` (sim time): one stamped ahead waits in a
queue until the odometry reaches its time, so a script can send a trajectory ahead and
have it flown to the period, whatever the message timing. A setpoint stamped 0, or in the
past, takes effect at the next odometry. Consecutive attitude setpoints of a stream also
give the trajectory's body rate, fed forward to the rate loop (`control.setpoints`).
`command/pose` is the same as `setpoint` (RotorS's name). A MultiDOFJointTrajectory on
`command/trajectory` is queued by its stamp too and, while in force, sampled at each
odometry's time, its velocity and acceleration fed forward through the cascade.

Finite but absurd odometry and setpoints (beyond the `input_max_*` parameters) are refused
and counted, as NaN is. The handling of each input is `control.loop.ControlLoop`, free of ROS.

A stopped rotor is mixed around once the node is told (`rotor_failed`, a vehicle parameter)
or once it finds it from `motor_speed`, measured far below the command for a while
(`control.fault_detection`); thrust, roll and pitch come first, yaw last, and /diagnostics
says which rotors are out and when each was found.
"""

from __future__ import annotations

import sys
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.node import Node
from sensor_msgs.msg import Imu, JointState
from trajectory_msgs.msg import MultiDOFJointTrajectory

from hexa_common.core.frames import FrameConvention
from hexa_common.core.trajectory import Trajectory
from hexa_common.core.vehicle import VehicleParameters
from hexa_common.ros.cdr.joint_state import SerializedJointState
from hexa_common.ros.cdr.stamped import serialized_odometry
from hexa_common.ros.diagnostics import diagnostics_msg
from hexa_common.ros.interface import (
    COMMAND,
    COMMAND_POSE,
    COMMAND_TRAJECTORY,
    DIAGNOSTICS,
    IMU,
    MOTOR_SPEED,
    ODOM,
    SETPOINT,
)
from hexa_common.ros.node_main import SpinParameters, run
from hexa_common.ros.ros_parameters import DataclassParameters
from hexa_common.ros.throttled_log import ThrottledWarnings
from hexa_control.control.controller import ControllerGains
from hexa_control.control.fault_detection import FailureDetection, ReadingRefusal
from hexa_control.control.interfaces import FlightState, Setpoint
from hexa_control.control.loop import ControlLoop
from hexa_control.control.rate_pairing import RatePairing
from hexa_control.node.conversions import (
    InputBounds,
    InputRefusal,
    RefusedInputError,
    WorldFrames,
    flight_state_from_odometry,
    gyroscope_rate,
    motor_speed_reading,
    setpoint_from_pose,
    trajectory_from_msg,
)
from hexa_control.node.parameters import ControlNodeParameters

DIAGNOSTICS_PERIOD = 0.5  # s of wall time
COUNTERS = (*(refusal.value for refusal in InputRefusal), *(refusal.value for refusal in ReadingRefusal),
            'repeated_odometry', 'saturated_commands', 'integrator_clamped_commands', 'trajectories_accepted')


class ControllerNode(Node):
    """Closes the loop for one vehicle: its own (`ros2 run`), or one of a `controller_host`'s."""

    def __init__(self, namespace: str = '', outbox: list[tuple[Any, bytes]] | None = None) -> None:
        """outbox: where to leave each command for whoever publishes it (`controller_host`); None: publish it."""
        super().__init__('hexa_controller', namespace=namespace)
        self._outbox = outbox
        self._parameter_set = DataclassParameters(
            self, (VehicleParameters, ControllerGains, ControlNodeParameters, FailureDetection, SpinParameters),
            self._reconfigure)
        vehicle, gains, node_parameters, detection, _ = self._parameter_set.values
        self._loop = ControlLoop(vehicle, gains, node_parameters.mode, detection)
        self._inputs = InputBounds.of(node_parameters)
        self._frames = WorldFrames.with_prefix(node_parameters.frame_prefix)
        self._odometry_convention = None
        self._lay_out(vehicle)
        self._last_command = b''  # serialised: the world and the bench read commands from their bytes
        self._counters = dict.fromkeys(COUNTERS, 0)
        self._warnings = ThrottledWarnings(self.get_logger())
        self._commands = 0
        # RELIABLE, VOLATILE endpoints match any volatile peer: QoS events could never fire, and
        # their waitables would cost every executor iteration of the control loop.
        self._command_pub = self.create_publisher(JointState, COMMAND.name, COMMAND.qos,
                                                  event_callbacks=PublisherEventCallbacks(use_default_callbacks=False))
        self._diagnostics_pub = self.create_publisher(DiagnosticArray, DIAGNOSTICS.name, DIAGNOSTICS.qos)
        # Serialised (raw): the pose and twist are read from the bytes (serialized_odometry).
        self.create_subscription(Odometry, ODOM.name, self._on_odometry, ODOM.qos, raw=True,
                                 event_callbacks=SubscriptionEventCallbacks(use_default_callbacks=False))
        self.create_subscription(PoseStamped, SETPOINT.name, self._on_setpoint, SETPOINT.qos)
        # rate_source imu: the rate loop flies the gyroscope, each odometry paired with the IMU of its stamp.
        self._pairing = RatePairing(lambda convention, rate: convention.body_vector_to_core(rate)) \
            if node_parameters.rate_source == 'imu' else None
        if self._pairing is not None:
            self.create_subscription(Imu, IMU.name, self._on_imu, IMU.qos)
        self.create_subscription(PoseStamped, COMMAND_POSE.name, self._on_setpoint, COMMAND_POSE.qos)
        self.create_subscription(MultiDOFJointTrajectory, COMMAND_TRAJECTORY.name, self._on_trajectory,
                                 COMMAND_TRAJECTORY.qos)
        # The measured rotor speeds, against the commands, tell of a stopped motor; read from the bytes.
        self.create_subscription(JointState, MOTOR_SPEED.name, self._on_motor_speed, MOTOR_SPEED.qos, raw=True,
                                 event_callbacks=SubscriptionEventCallbacks(use_default_callbacks=False))
        self.create_timer(DIAGNOSTICS_PERIOD, self._publish_diagnostics,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(f'{self._loop.mode} mode, {vehicle.rotor_count} rotors')

    def _lay_out(self, vehicle: VehicleParameters) -> None:
        """The byte layouts of this vehicle's commands (written) and motor_speed (read at once when they fit)."""
        self._command_bytes = SerializedJointState(vehicle.rotor_names, vehicle.rotor_count)
        self._motor_speed_layout = SerializedJointState(vehicle.rotor_names, vehicle.rotor_count, vehicle.rotor_count)

    def _refuse(self, refusal: RefusedInputError) -> None:
        self._counters[refusal.counter.value] += 1
        self._warnings.warning(refusal.counter.value, str(refusal))

    def _on_setpoint(self, msg: PoseStamped) -> None:
        try:
            setpoint, stamp = setpoint_from_pose(msg, self._frames, self._odometry_convention,
                                                 self._loop.mode == 'attitude', self._inputs)
        except RefusedInputError as refusal:
            self._refuse(refusal)
            return
        self._queue(setpoint, stamp)

    def _on_trajectory(self, msg: MultiDOFJointTrajectory) -> None:
        try:
            if self._loop.mode == 'attitude':
                raise RefusedInputError(InputRefusal.TRAJECTORY_IN_ATTITUDE_MODE,
                                        'a trajectory is flown in position mode; this controller is in attitude mode')
            trajectory, stamp = trajectory_from_msg(msg, self._frames, self._odometry_convention, self._inputs)
        except RefusedInputError as refusal:
            self._refuse(refusal)
            return
        if self._queue(trajectory, stamp):
            self._counters['trajectories_accepted'] += 1

    def _queue(self, entry: Setpoint | Trajectory, stamp: int) -> bool:
        """Queue a setpoint or trajectory for its stamp; a full queue refuses it, counted."""
        if self._loop.on_setpoint(entry, stamp):
            return True
        self._refuse(RefusedInputError(InputRefusal.SETPOINT_QUEUE_FULL,
                                       f'{self._loop.setpoints.capacity} setpoints already wait for their time'))
        return False

    def _on_odometry(self, data: bytes) -> None:
        try:
            odometry = serialized_odometry(data)
        except RuntimeError as error:  # rclpy's deserialiser: not an Odometry at all
            self._refuse(RefusedInputError(InputRefusal.ODOMETRY_MALFORMED,
                                           f'odometry that does not deserialise: {error}'))
            return
        try:
            state, convention, stamp = flight_state_from_odometry(odometry, self._frames, self._inputs)
        except RefusedInputError as refusal:
            self._refuse(refusal)
            return
        if self._pairing is not None:  # rate_source imu: flown once the gyroscope of this stamp is in
            paired = self._pairing.odometry(state, stamp, convention)
            if paired is None:
                return
            state, stamp, convention = paired
        self._fly(state, convention, stamp)

    def _on_imu(self, msg: Imu) -> None:
        try:
            rate, stamp = gyroscope_rate(msg, self._inputs)
        except RefusedInputError as refusal:
            self._refuse(refusal)
            return
        assert self._pairing is not None
        paired = self._pairing.imu(stamp, rate)
        if paired is not None:
            state, stamp, convention = paired
            self._fly(state, convention, stamp)

    def _fly(self, state: FlightState, convention: FrameConvention, stamp: int) -> None:
        """One command for a state (or the last one again for a state already answered)."""
        output = self._loop.on_state(state, stamp)
        if output is None:  # the same state again: the same answer
            self._counters['repeated_odometry'] += 1
            self._send_command()
            return
        self._odometry_convention = convention
        self._commands += 1
        self._counters['saturated_commands'] += bool(output.allocation and output.allocation.saturated)
        self._counters['integrator_clamped_commands'] += output.integrators_clamped
        self._last_command = self._command_bytes.data(stamp, output.rotor_speeds)
        self._send_command()

    def _send_command(self) -> None:
        if self._outbox is None:
            self._command_pub.publish(self._last_command)
        else:
            self._outbox.append((self._command_pub, self._last_command))

    def _on_motor_speed(self, data: bytes) -> None:
        try:
            measured = motor_speed_reading(data, self._motor_speed_layout, self._loop.controller.vehicle.rotor_names)
        except RefusedInputError as refusal:
            self._refuse(refusal)
            return
        stamp = measured[1]
        judgement = self._loop.on_rotor_speeds(*measured)
        if judgement.refused is not None:
            self._counters[judgement.refused.value] += 1
            self._warnings.warning(judgement.refused.value, f'motor_speed stamped {stamp * 1e-9:.3f} s refused '
                                   f'({judgement.refused.value}): the newest state flown is at '
                                   f'{(self._loop.newest_stamp or 0) * 1e-9:.3f} s')
        for found in judgement.found:
            self.get_logger().warning(
                f'rotor {found.rotor + 1} has stopped (measured far below its command since '
                f'{found.suspect_since_ns * 1e-9:.3f} s, declared at {found.detected_ns * 1e-9:.3f} s): '
                'mixing around it, yaw last')
        for rotor in judgement.restored:
            self.get_logger().warning(f'rotor {rotor + 1} turns with its command again: taken back into the mix')

    def _publish_diagnostics(self) -> None:
        output = self._loop.last_output
        saturated = bool(output and output.allocation and output.allocation.saturated)
        stopped = self._loop.controller.allocator.failed
        level = DiagnosticStatus.WARN if saturated or stopped else DiagnosticStatus.OK
        values = {'mode': self._loop.mode, 'commands': self._commands,
                  'has_setpoint': self._loop.setpoints.current is not None,
                  'queued_setpoints': len(self._loop.setpoints),
                  'idle': bool(output and output.idle), 'saturated': saturated, **self._counters}
        if output is not None:
            values['integrators'] = ' '.join(f'{v:.4g}' for v in output.integrators)
            if output.allocation is not None:
                values['roll_pitch_scale'] = f'{output.allocation.roll_pitch_scale:.3f}'
                values['yaw_scale'] = f'{output.allocation.yaw_scale:.3f}'
        values['stopped_rotors'] = ' '.join(str(rotor + 1) for rotor in stopped) or 'none'
        values['holds_yaw'] = self._loop.controller.allocator.holds_yaw
        found = self._loop.detector.detected.values()
        # The first stop's time as a number, for programs; the text below, for people.
        values['first_failure_detected_s'] = f'{min(d.detected_ns for d in found) * 1e-9:.3f}' if found else ''
        values['rotor_failures_detected'] = '; '.join(
            f'rotor {d.rotor + 1} at {d.detected_ns * 1e-9:.3f} s (suspect since {d.suspect_since_ns * 1e-9:.3f} s)'
            for d in self._loop.detector.detected.values()) or 'none'
        message = 'actuators saturated' if saturated else ('idle' if values['idle'] else 'running')
        if stopped:
            yaw = '' if values['holds_yaw'] else ', yaw given up'
            message = f'flying without rotor {values["stopped_rotors"]}{yaw}; {message}'
        self._diagnostics_pub.publish(diagnostics_msg(
            self._loop.last_stamp or 0, f'{self.get_name()}: control', self.get_namespace(), level, message,
            values=values))

    def _reconfigure(self, values: tuple) -> None:
        vehicle, gains, node_parameters, detection, _ = values
        self._loop.configure(vehicle, gains, node_parameters.mode, detection)
        self._lay_out(vehicle)
        self._inputs = InputBounds.of(node_parameters)
        self.get_logger().info('parameters updated')


def main(args: list[str] | None = None) -> int:
    return run(ControllerNode, 'hexa_controller', args)


if __name__ == '__main__':
    sys.exit(main())
