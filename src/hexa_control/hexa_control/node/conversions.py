"""Every conversion between the controller core and ROS messages, in one place.

Odometry and setpoints arrive in ENU/FLU (`odom`) or NED/FRD (`odom_ned`), told apart by
their frame id; the core wants NED/FRD with scalar-first quaternions. Anything that is not
finite, or is in a frame this vehicle does not know, is refused with a reason.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import Imu
from trajectory_msgs.msg import MultiDOFJointTrajectory

from hexa_common.core.frames import FrameConvention, frame_convention
from hexa_common.core.refusals import Refusal
from hexa_common.core.rotations import Quaternion, Vector3, heading, quaternion_to_rotation_matrix, rotate
from hexa_common.core.trajectory import MAX_POINTS, Trajectory, TrajectoryError, TrajectoryPoint
from hexa_common.ros.cdr.joint_state import SerializedJointState, serialized_command
from hexa_common.ros.cdr.layout import serialized_stamp_ns
from hexa_common.ros.cdr.stamped import OdometryFields
from hexa_common.ros.conversions import ns_from_time, quaternion_from_msg
from hexa_control.control.interfaces import FlightState, Setpoint

UNIT_TOLERANCE = 1e-3  # how far from 1 the norm of a message's orientation may be (RViz warns at about 5e-3)
MAX_TRAJECTORY_ACCELERATION = 1e3  # m/s^2 on an axis: beyond 100 g a trajectory is not physical


class InputRefusal(Refusal):
    """Why an input was not used. The value is its counter name in /diagnostics."""

    ODOMETRY_NON_FINITE = 'rejected_odometry_non_finite'
    ODOMETRY_FRAME = 'rejected_odometry_frame'
    ODOMETRY_MALFORMED = 'rejected_odometry_malformed'  # bytes that are no Odometry, sent raw
    SETPOINT_NON_FINITE = 'rejected_setpoint_non_finite'
    SETPOINT_FRAME = 'rejected_setpoint_frame'
    SETPOINT_QUEUE_FULL = 'rejected_setpoint_queue_full'
    ODOMETRY_OUT_OF_BOUNDS = 'rejected_odometry_out_of_bounds'
    SETPOINT_OUT_OF_BOUNDS = 'rejected_setpoint_out_of_bounds'
    MOTOR_SPEED_MALFORMED = 'rejected_motor_speed_malformed'  # not a JointState of this vehicle's rotors, or not finite
    TRAJECTORY_NON_FINITE = 'rejected_trajectory_non_finite'
    TRAJECTORY_FRAME = 'rejected_trajectory_frame'
    TRAJECTORY_OUT_OF_BOUNDS = 'rejected_trajectory_out_of_bounds'
    TRAJECTORY_MALFORMED = 'rejected_trajectory_malformed'  # not one transform a point, times not increasing, ...
    TRAJECTORY_IN_ATTITUDE_MODE = 'rejected_trajectory_in_attitude_mode'  # trajectories are flown in position mode
    IMU_NON_FINITE = 'rejected_imu_non_finite'  # rate_source imu: a gyroscope reading that is not finite
    IMU_OUT_OF_BOUNDS = 'rejected_imu_out_of_bounds'  # ... or beyond input_max_body_rate

    @classmethod
    def of(cls, kind: str, problem: str) -> InputRefusal:
        """The refusal of a kind of input ('odometry', 'setpoint') for a problem ('non_finite', 'frame')."""
        return cls(f'rejected_{kind}_{problem}')


class RefusedInputError(ValueError):
    """A message the controller will not use; `counter` says which /diagnostics count it adds to."""

    def __init__(self, counter: InputRefusal, message: str) -> None:
        super().__init__(message)
        self.counter = counter


@dataclass(frozen=True)
class InputBounds:
    """The largest input values taken as physical, per axis (the node's input_max_* parameters)."""

    position: float = 1e6  # m
    speed: float = 1e3  # m/s
    body_rate: float = 100.0  # rad/s

    @classmethod
    def of(cls, parameters: Any) -> InputBounds:
        return cls(parameters.input_max_position, parameters.input_max_speed, parameters.input_max_body_rate)


def _within(kind: str, what: str, values: tuple[float, ...], bound: float, unit: str) -> None:
    if max(abs(v) for v in values) > bound:
        raise RefusedInputError(InputRefusal.of(kind, 'out_of_bounds'),
                                f'{kind} {what} {values!r} is beyond {bound:g} {unit} on an axis; not physical')


@dataclass(frozen=True)
class WorldFrames:
    """The frame ids this vehicle's messages may carry, and how to read each."""

    conventions: dict[str, FrameConvention]

    @classmethod
    def with_prefix(cls, prefix: str) -> WorldFrames:
        known = (frame_convention('enu', prefix), frame_convention('ned', prefix))
        return cls({c.world_frame: c for c in known})

    def convention(self, frame_id: str, kind: str, fallback: FrameConvention | None = None) -> FrameConvention:
        if frame_id in self.conventions:
            return self.conventions[frame_id]
        if not frame_id and fallback is not None:
            return fallback
        raise RefusedInputError(InputRefusal.of(kind, 'frame'), f'{kind} in unknown frame {frame_id!r}; known: '
                                                f'{sorted(self.conventions)}')


def _finite(kind: str, values: tuple[float, ...]) -> None:
    if not all(math.isfinite(v) for v in values):
        raise RefusedInputError(InputRefusal.of(kind, 'non_finite'), f'{kind} has a non-finite field: {values!r}')


def _unit_quaternion(kind: str, q: Quaternion) -> Quaternion:
    """q scaled to unit norm; refused unless it is a unit quaternion to within UNIT_TOLERANCE (float32
    sources are 1e-7 off, a quaternion of a message left at its zero default or built wrongly is not)."""
    norm = math.sqrt(sum(c * c for c in q))
    if not abs(norm - 1.0) <= UNIT_TOLERANCE:
        raise RefusedInputError(InputRefusal.of(kind, 'non_finite'),
                                f'{kind} orientation is not a unit quaternion (norm {norm:.6g}, off 1 by more '
                                f'than {UNIT_TOLERANCE:g})')
    return (q[0] / norm, q[1] / norm, q[2] / norm, q[3] / norm)


def flight_state_from_odometry(odometry: OdometryFields, frames: WorldFrames,
                               bounds: InputBounds = InputBounds()) -> tuple[FlightState, FrameConvention, int]:
    """The measured state in core frames, the convention it came in, and its stamp in ns.

    `odometry` as `serialized_odometry` reads it from a message's bytes (or `odometry_fields`
    from a message)."""
    convention = frames.convention(odometry.frame_id, 'odometry')
    position, orientation, linear, angular = odometry.position, odometry.orientation, odometry.linear, odometry.angular
    _finite('odometry', position + orientation + linear + angular)
    _within('odometry', 'position', position, bounds.position, 'm')
    _within('odometry', 'velocity', linear, bounds.speed, 'm/s')
    _within('odometry', 'body rate', angular, bounds.body_rate, 'rad/s')
    q = convention.quaternion_to_core(_unit_quaternion('odometry', orientation))
    # Odometry twist is in the body frame; the core wants world velocity.
    velocity = rotate(quaternion_to_rotation_matrix(q), convention.body_vector_to_core(linear))
    state = FlightState(convention.position_to_core(position), velocity, q, convention.body_vector_to_core(angular))
    return state, convention, odometry.stamp_ns


def gyroscope_rate(msg: Imu, bounds: InputBounds = InputBounds()) -> tuple[Vector3, int]:
    """An IMU message's angular velocity, as the message gives it (its body axes), and its stamp in ns."""
    w = msg.angular_velocity
    rate = (w.x, w.y, w.z)
    _finite('imu', rate)
    _within('imu', 'angular velocity', rate, bounds.body_rate, 'rad/s')
    return rate, ns_from_time(msg.header.stamp)


def setpoint_from_pose(msg: PoseStamped, frames: WorldFrames, fallback: FrameConvention | None,
                       attitude_mode: bool, bounds: InputBounds = InputBounds()) -> tuple[Setpoint, int]:
    """A core setpoint from a PoseStamped; an empty frame id means the odometry's frame."""
    convention = frames.convention(msg.header.frame_id, 'setpoint', fallback)
    p, o = msg.pose.position, msg.pose.orientation
    position = (p.x, p.y, p.z)
    orientation = quaternion_from_msg(o)
    _finite('setpoint', position + orientation)
    _within('setpoint', 'position', position, bounds.position, 'm')
    q = convention.quaternion_to_core(_unit_quaternion('setpoint', orientation))
    core_position = convention.position_to_core(position)
    if attitude_mode:
        return Setpoint(core_position, attitude=q), ns_from_time(msg.header.stamp)
    # The heading of the body x axis: a direction, not an Euler angle of the attitude loop.
    return Setpoint(core_position, yaw=heading(q)), ns_from_time(msg.header.stamp)


def trajectory_from_msg(msg: MultiDOFJointTrajectory, frames: WorldFrames, fallback: FrameConvention | None,
                        bounds: InputBounds = InputBounds()) -> tuple[Trajectory, int]:
    """A core trajectory (NED) and the stamp its time 0 is at, ns, from a MultiDOFJointTrajectory of one
    joint (the body, as RotorS sends it): each point one transform, and optionally one velocity and one
    acceleration twist, all in the world frame (`header.frame_id`; empty: the odometry's)."""
    convention = frames.convention(msg.header.frame_id, 'trajectory', fallback)
    if not 0 < len(msg.points) <= MAX_POINTS:
        raise RefusedInputError(InputRefusal.TRAJECTORY_MALFORMED,
                                f'a trajectory of {len(msg.points)} points; 1 to {MAX_POINTS} are flown')
    points = []
    for index, point in enumerate(msg.points):
        shape = (len(point.transforms), len(point.velocities), len(point.accelerations))
        if shape[0] != 1 or shape[1] > 1 or shape[2] > 1:
            raise RefusedInputError(InputRefusal.TRAJECTORY_MALFORMED,
                                    f'trajectory point {index} has {shape[0]} transforms, {shape[1]} velocities and '
                                    f'{shape[2]} accelerations; one joint (the body) takes 1, 0 or 1, 0 or 1')
        transform = point.transforms[0]
        t = transform.translation
        position = (t.x, t.y, t.z)
        orientation = quaternion_from_msg(transform.rotation)
        velocity = _twist_linear(point.velocities)
        acceleration = _twist_linear(point.accelerations)
        yaw_rate = point.velocities[0].angular.z if point.velocities else None
        _finite('trajectory', position + orientation + (velocity or ()) + (acceleration or ())
                + ((yaw_rate,) if yaw_rate is not None else ()))
        _within('trajectory', 'position', position, bounds.position, 'm')
        if velocity is not None:
            _within('trajectory', 'velocity', velocity, bounds.speed, 'm/s')
        if acceleration is not None:
            _within('trajectory', 'acceleration', acceleration, MAX_TRAJECTORY_ACCELERATION, 'm/s^2')
        if yaw_rate is not None:
            _within('trajectory', 'yaw rate', (yaw_rate,), bounds.body_rate, 'rad/s')
        q = convention.quaternion_to_core(_unit_quaternion('trajectory', orientation))
        # World vectors change frame as positions do (ENU <-> NED swaps x, y and flips z).
        points.append(TrajectoryPoint(
            point.time_from_start.sec + point.time_from_start.nanosec * 1e-9, convention.position_to_core(position),
            heading(q), convention.position_to_core(velocity) if velocity is not None else None,
            convention.position_to_core(acceleration) if acceleration is not None else None,
            convention.position_to_core((0.0, 0.0, yaw_rate))[2] if yaw_rate is not None else None))
    try:
        return Trajectory(tuple(points)), ns_from_time(msg.header.stamp)
    except TrajectoryError as error:
        raise RefusedInputError(InputRefusal.TRAJECTORY_MALFORMED, f'trajectory refused: {error}') from None


def _twist_linear(twists: Sequence[Any]) -> Vector3 | None:
    if not twists:
        return None
    linear = twists[0].linear
    return (linear.x, linear.y, linear.z)


def motor_speed_reading(data: bytes, layout: SerializedJointState,
                        rotor_names: Sequence[str]) -> tuple[tuple[float, ...], int]:
    """The measured speeds in rotor order and the stamp, ns, of a serialised motor_speed message;
    RefusedInputError (MOTOR_SPEED_MALFORMED) when it is no JointState of these rotors with finite speeds."""
    try:
        names, speeds = serialized_command(data, layout)
    except RuntimeError as error:  # rclpy's deserialiser: not a JointState at all
        raise RefusedInputError(InputRefusal.MOTOR_SPEED_MALFORMED,
                                f'motor_speed that does not deserialise: {error}') from None
    stamp = serialized_stamp_ns(data)
    reading = rotor_speeds_in_order(names, speeds, stamp if stamp is not None else 0, rotor_names)
    if reading is None or stamp is None:
        raise RefusedInputError(InputRefusal.MOTOR_SPEED_MALFORMED, f'motor_speed with {len(speeds)} speeds named '
                                f'{list(names)[:8]}, or not finite: not the {len(rotor_names)} rotors of this vehicle')
    return reading


def rotor_speeds_in_order(names: Sequence[str], speeds: Sequence[float], stamp_ns: int,
                          rotor_names: Sequence[str]) -> tuple[tuple[float, ...], int] | None:
    """Measured speeds in rotor order and the stamp, ns, of a motor_speed message's names and velocities;
    None if they do not fit this vehicle."""
    if len(speeds) != len(rotor_names):
        return None
    if names and list(names) != list(rotor_names):  # named, but not in rotor order (the world's are)
        if sorted(names) != sorted(rotor_names):
            return None
        by_name = dict(zip(names, speeds))
        speeds = [by_name[name] for name in rotor_names]
    if not all(math.isfinite(v) for v in speeds):
        return None
    return tuple(float(v) for v in speeds), stamp_ns
