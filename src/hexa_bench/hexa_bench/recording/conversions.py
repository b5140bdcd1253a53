"""Every conversion between the bench's values and ROS messages, in one place."""

from __future__ import annotations

from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message

from hexa_bench.recording.divergence import PoseSample
from hexa_dynamics.ros.conversions import ns_from_time, quaternion_from_msg


def pose_sample(serialized_odometry: bytes) -> PoseSample:
    """(stamp ns, position, scalar-first quaternion) of a serialised nav_msgs/Odometry."""
    odometry = deserialize_message(serialized_odometry, Odometry)
    p = odometry.pose.pose.position
    return ns_from_time(odometry.header.stamp), (p.x, p.y, p.z), quaternion_from_msg(odometry.pose.pose.orientation)
