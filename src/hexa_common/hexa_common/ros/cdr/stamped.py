"""Messages that are a std_msgs/Header, fixed strings, then float64 in a row: the writer, and the odometry reader.

nav_msgs/Odometry, geometry_msgs/PoseStamped and sensor_msgs/Imu are all of that shape
(`SerializedStampedDoubles` writes the world's, refilled in place); the controller and the
bench read every odometry straight from its bytes (`serialized_odometry`), and leave what does
not read as one to rclpy.
"""

from __future__ import annotations

import struct
from collections.abc import Sequence
from typing import NamedTuple

from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message

from hexa_common.ros.cdr.layout import (
    AFTER_STAMP,
    NS_PER_S,
    STAMP,
    CdrTemplate,
    cdr_padding,
    count_at,
    serialized_stamp_ns,
    skip_string,
    text_at,
)


class SerializedStampedDoubles:
    """A message that is a std_msgs/Header, fixed strings, then `count` float64 in a row: nav_msgs/Odometry
    (child_frame_id, then pose, its covariance, twist, its covariance: 85), geometry_msgs/PoseStamped (7),
    sensor_msgs/Imu (orientation, angular velocity and linear acceleration, each with its covariance: 37).
    The doubles not packed stay 0, as rclpy leaves an unset covariance."""

    def __init__(self, frame_id: str, count: int, strings: Sequence[str] = ()) -> None:
        layout = CdrTemplate()
        self._stamp_at = layout.reserve(STAMP.size, 4)
        for text in (frame_id, *strings):
            layout.string(text)
        self._doubles_at = layout.reserve(8 * count, 8)
        self._count = count
        self._buffer = layout.buffer

    def pack(self, stamp_ns: int, *blocks: tuple[int, Sequence[float]]) -> None:
        """Stamp the message and, for each (first, values) block, set doubles first, first + 1, ... to values."""
        STAMP.pack_into(self._buffer, self._stamp_at, stamp_ns // NS_PER_S, stamp_ns % NS_PER_S)
        for first, values in blocks:
            if not 0 <= first <= first + len(values) <= self._count:
                raise IndexError(f'doubles {first} to {first + len(values)} of a message of {self._count}')
            struct.pack_into(f'<{len(values)}d', self._buffer, self._doubles_at + 8 * first, *values)

    @property
    def data(self) -> bytes:
        """The message as it stands, for `Publisher.publish`."""
        return bytes(self._buffer)


class OdometryFields(NamedTuple):
    """What the suite reads of a nav_msgs/Odometry, as plain values; the orientation scalar-first."""

    stamp_ns: int
    frame_id: str
    position: tuple[float, float, float]
    orientation: tuple[float, float, float, float]  # (q0, q1, q2, q3) of the message's x, y, z, w
    linear: tuple[float, float, float]  # twist, in the child (body) frame
    angular: tuple[float, float, float]


def odometry_fields(msg: Odometry) -> OdometryFields:
    pose, twist = msg.pose.pose, msg.twist.twist
    stamp, q = msg.header.stamp, pose.orientation
    return OdometryFields(stamp.sec * NS_PER_S + stamp.nanosec, msg.header.frame_id,
                          (pose.position.x, pose.position.y, pose.position.z), (q.w, q.x, q.y, q.z),
                          (twist.linear.x, twist.linear.y, twist.linear.z),
                          (twist.angular.x, twist.angular.y, twist.angular.z))


def serialized_odometry(data: bytes) -> OdometryFields:
    """The fields of a CDR-serialised Odometry, read where they lie; rclpy deserialises what does not read
    as one (and raises RuntimeError on what is not an Odometry).

    After the stamp come the frame_id and child_frame_id, then 85 doubles in a row: the pose
    (7), its covariance (36), the twist (6) and its covariance (36). The controller and the
    bench read every odometry; rclpy builds about thirty Python objects for each.
    """
    try:
        order = '<' if data[1] & 1 else '>'
        frame_at, length = count_at(data, order, AFTER_STAMP, 1)
        frame_id = text_at(data, frame_at, length)
        offset = skip_string(data, order, frame_at + length)
        offset += cdr_padding(offset, 8)
        if offset + 85 * 8 > len(data):
            raise IndexError('cut short')
        x, y, z, qx, qy, qz, qw = struct.unpack_from(order + '7d', data, offset)
        vx, vy, vz, wx, wy, wz = struct.unpack_from(order + '6d', data, offset + 43 * 8)
    except (IndexError, struct.error, UnicodeDecodeError):
        return odometry_fields(deserialize_message(data, Odometry))
    return OdometryFields(serialized_stamp_ns(data), frame_id, (x, y, z), (qw, qx, qy, qz), (vx, vy, vz),
                          (wx, wy, wz))
