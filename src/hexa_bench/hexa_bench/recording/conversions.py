"""Every conversion between the bench's values and ROS messages, in one place."""

from __future__ import annotations

from hexa_bench.recording.divergence import PoseSample
from hexa_common.ros.conversions import serialized_odometry


def pose_sample(serialized_odometry_data: bytes) -> PoseSample:
    """(stamp ns, position, scalar-first quaternion) of a serialised nav_msgs/Odometry, read from its bytes."""
    odometry = serialized_odometry(serialized_odometry_data)
    return odometry.stamp_ns, odometry.position, odometry.orientation
