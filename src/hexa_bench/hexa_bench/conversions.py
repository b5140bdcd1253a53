"""Every conversion between the bench package's values and ROS messages, in one place.

Scenario setpoints are ENU (`<ns>/odom`), relative to the vehicle's start; attitudes are
ZYX angles (roll, pitch, yaw) in that frame. Quaternions go through the core's scalar-first
functions and into the message's x, y, z, w at the boundary. The bench's pose samples are
read straight from the odometry's bytes.
"""

from __future__ import annotations

from collections.abc import Sequence

from builtin_interfaces.msg import Duration
from geometry_msgs.msg import PoseStamped, Transform, Twist
from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint

from hexa_bench.bringup.scenario import TimedSetpoint
from hexa_bench.bringup.trajectory import ScenarioTrajectory
from hexa_bench.recording.divergence import PoseSample
from hexa_common.core.rotations import euler_to_quaternion, yaw_quaternion
from hexa_common.ros.cdr.stamped import serialized_odometry
from hexa_common.ros.conversions import quaternion_to_msg, time_from_ns


def setpoint_pose(frame_id: str, start: Sequence[float], setpoint: TimedSetpoint) -> PoseStamped:
    """The PoseStamped of a scenario setpoint for a vehicle that starts at `start` (m, ENU)."""
    msg = PoseStamped()
    msg.header.frame_id = frame_id
    msg.header.stamp = time_from_ns(round(setpoint.t * 1e9))
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = (s + o for s, o in zip(start, setpoint.position))
    attitude = euler_to_quaternion(setpoint.attitude) if setpoint.attitude is not None \
        else yaw_quaternion(setpoint.yaw)
    quaternion_to_msg(attitude, msg.pose.orientation)
    return msg


def trajectory_msg(frame_id: str, start: Sequence[float], reference: ScenarioTrajectory) -> MultiDOFJointTrajectory:
    """The MultiDOFJointTrajectory of a scenario's trajectory for a vehicle that starts at `start` (m, ENU):
    one joint (the body, `base_link`), its time 0 at header.stamp; velocities and accelerations in the
    world frame (twist.angular.z: the yaw rate), as RotorS sends them, when the trajectory carries them."""
    msg = MultiDOFJointTrajectory()
    msg.header.frame_id = frame_id
    msg.header.stamp = time_from_ns(round(reference.t * 1e9))
    msg.joint_names = ['base_link']
    for point in reference.trajectory.points:
        out = MultiDOFJointTrajectoryPoint()
        transform = Transform()
        transform.translation.x, transform.translation.y, transform.translation.z = (
            s + o for s, o in zip(start, point.position))
        quaternion_to_msg(yaw_quaternion(point.yaw), transform.rotation)
        out.transforms = [transform]
        if point.velocity is not None:
            out.velocities = [_twist(point.velocity, point.yaw_rate or 0.0)]
        if point.acceleration is not None:
            out.accelerations = [_twist(point.acceleration, 0.0)]
        whole, nanoseconds = divmod(round(point.time * 1e9), 1_000_000_000)
        out.time_from_start = Duration(sec=whole, nanosec=nanoseconds)
        msg.points.append(out)
    return msg


def _twist(linear: Sequence[float], angular_z: float) -> Twist:
    twist = Twist()
    twist.linear.x, twist.linear.y, twist.linear.z = (float(v) for v in linear)
    twist.angular.z = float(angular_z)
    return twist


def pose_sample(serialized_odometry_data: bytes) -> PoseSample:
    """(stamp ns, position, scalar-first quaternion) of a serialised nav_msgs/Odometry, read from its bytes."""
    odometry = serialized_odometry(serialized_odometry_data)
    return odometry.stamp_ns, odometry.position, odometry.orientation
