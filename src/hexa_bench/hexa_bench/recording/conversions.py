"""Every conversion between the bench's values and ROS messages, in one place."""

from __future__ import annotations

import struct

from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message

from hexa_bench.recording.divergence import PoseSample
from hexa_dynamics.ros.conversions import ns_from_time, quaternion_from_msg, serialized_stamp_ns

_CDR_ORIGIN = 4  # CDR aligns each field to its size, counted from the end of the encapsulation header


def pose_sample(serialized_odometry: bytes) -> PoseSample:
    """(stamp ns, position, scalar-first quaternion) of a serialised nav_msgs/Odometry.

    Read from the CDR bytes where the pose lies, after the header's stamp and the two frame
    names: the bench does this for every odometry of every vehicle, and deserialising the
    whole message (two covariance arrays) costs several times more.
    """
    data = serialized_odometry
    try:
        order = '<' if data[1] & 1 else '>'
        offset = _CDR_ORIGIN + 8  # past the stamp
        for _ in range(2):  # header.frame_id, child_frame_id: uint32 length (with the NUL), then the text
            offset += -(offset - _CDR_ORIGIN) % 4
            offset += 4 + struct.unpack_from(order + 'I', data, offset)[0]
        offset += -(offset - _CDR_ORIGIN) % 8
        x, y, z, qx, qy, qz, qw = struct.unpack_from(order + '7d', data, offset)
    except (IndexError, struct.error):  # not the layout of an Odometry: let rclpy say what is wrong with it
        return _deserialised_pose_sample(data)
    return serialized_stamp_ns(data), (x, y, z), (qw, qx, qy, qz)


def _deserialised_pose_sample(serialized_odometry: bytes) -> PoseSample:
    odometry = deserialize_message(serialized_odometry, Odometry)
    p = odometry.pose.pose.position
    return ns_from_time(odometry.header.stamp), (p.x, p.y, p.z), quaternion_from_msg(odometry.pose.pose.orientation)
