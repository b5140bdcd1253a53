"""The conversions between the core's values and ROS messages that every node of the suite shares.

The core is NED/FRD with scalar-first quaternions (q0, q1, q2, q3); messages carry named
x, y, z, w fields in the node's output frames (ENU/FLU by default). Stamps, quaternions,
rotor-speed commands and odometry are read here, from messages or straight from their CDR
bytes; the world's own state messages are packed in `hexa_dynamics.ros.state_messages`.
"""

from __future__ import annotations

import struct
from collections.abc import Sequence
from typing import NamedTuple

from builtin_interfaces.msg import Time
from geometry_msgs.msg import Quaternion
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState

from hexa_common.ros.serialized_messages import (
    CDR_ORIGIN,
    NS_PER_S,
    STAMP,
    SerializedJointState,
    cdr_padding,
)

_AFTER_STAMP = CDR_ORIGIN + STAMP.size  # a Header's int32 sec and uint32 nanosec come first


def time_from_ns(ns: int) -> Time:
    return Time(sec=ns // NS_PER_S, nanosec=ns % NS_PER_S)


def ns_from_time(stamp: Time) -> int:
    return stamp.sec * NS_PER_S + stamp.nanosec


def serialized_stamp_ns(data: bytes) -> int | None:
    """The stamp of a CDR-serialised message that begins with a std_msgs/Header or a Time (/clock), or None.

    The stamp's int32 sec and uint32 nanosec are the first fields after the 4-byte
    encapsulation header, whose second byte says the byte order: read them without
    deserialising the rest (a flood of stale commands is refused on this alone).
    """
    return _stamp_at(data, CDR_ORIGIN)


def _stamp_at(data: bytes, offset: int) -> int | None:
    """The int32 sec and uint32 nanosec at offset of CDR data, in the byte order its header says, as ns."""
    if len(data) < offset + 8:
        return None
    sec, nanosec = struct.unpack_from('<iI' if data[1] & 1 else '>iI', data, offset)
    return sec * NS_PER_S + nanosec


def serialized_tf_stamp_ns(data: bytes) -> int | None:
    """The stamp of a CDR-serialised TFMessage's first transform (the world stamps all of a period's alike), or None.

    After the encapsulation header come the transforms' uint32 count, then the first header's stamp.
    """
    if len(data) < 8 or not struct.unpack_from('<I' if data[1] & 1 else '>I', data, CDR_ORIGIN)[0]:
        return None
    return _stamp_at(data, CDR_ORIGIN + 4)


def quaternion_to_msg(q: Sequence[float], msg: Quaternion | None = None) -> Quaternion:
    """Scalar-first (q0, q1, q2, q3) into a message's w, x, y, z, with w >= 0.

    q and -q are one rotation; the one with w >= 0 is published, so that a level vehicle at
    rest reads w = 1 (not -1) and component-wise checks and the usual yaw formulas work. A
    rotation through 180 degrees therefore flips the published signs.
    """
    msg = msg if msg is not None else Quaternion()
    msg.x, msg.y, msg.z, msg.w = quaternion_xyzw(q)
    return msg


def quaternion_xyzw(q: Sequence[float]) -> tuple[float, float, float, float]:
    """Scalar-first (q0, q1, q2, q3) as a message's (x, y, z, w), with w >= 0 (see quaternion_to_msg)."""
    sign = -1.0 if q[0] < 0.0 else 1.0
    return sign * float(q[1]), sign * float(q[2]), sign * float(q[3]), sign * float(q[0])


def quaternion_from_msg(msg: Quaternion) -> tuple[float, float, float, float]:
    """A message's x, y, z, w as a scalar-first (q0, q1, q2, q3)."""
    return (msg.w, msg.x, msg.y, msg.z)


def command_from_cdr(data: bytes) -> tuple[list[str], list[float]] | None:
    """Names and velocities of a CDR-serialised sensor_msgs/JointState; None if the bytes are not one.

    The world reads every command, and deserialising the whole message into Python objects
    costs about 40 µs: this walks the layout (header, then name, position and velocity, each
    a uint32 count and its items, aligned as CDR aligns them from the end of the 4-byte
    encapsulation header) and stops after the velocities. Bytes it cannot read (cut short,
    counts past the end, text that is not UTF-8) give None: rclpy's deserialiser then says
    what is wrong with them, as it always has.
    """
    try:
        order = '<' if data[1] & 1 else '>'
        offset = _skip_string(data, order, _AFTER_STAMP)  # past the frame_id
        offset, count = _count_at(data, order, offset, 4)
        names = []
        for _ in range(count):
            offset, length = _count_at(data, order, offset, 1)
            names.append(_text(data, offset, length))
            offset += length
        offset, positions = _count_at(data, order, offset, 8)
        offset, velocities = _count_at(data, order, offset + 8 * positions, 8)
        _count_at(data, order, offset + 8 * velocities, 8)  # the efforts must be there too, as rclpy reads them
        return names, list(struct.unpack_from(f'{order}{velocities}d', data, offset))
    except (IndexError, struct.error, UnicodeDecodeError):
        return None


def serialized_command(data: bytes, layout: SerializedJointState | None = None) -> tuple[list[str], list[float]]:
    """Names and velocities of a serialised JointState command: at once when the bytes are laid out as
    `layout` writes them, else from its bytes when they read as one (command_from_cdr), else from rclpy's
    deserialiser, which raises on what is not a JointState."""
    if layout is not None and (velocities := layout.read(data)) is not None:
        return list(layout.names), velocities
    read = command_from_cdr(data)
    if read is not None:
        return read
    names, speeds, _ = command_from_msg(deserialize_message(data, JointState))
    return names, speeds


def _count_at(data: bytes, order: str, offset: int, item_size: int) -> tuple[int, int]:
    """(offset of the first item, count) of the uint32 count aligned at offset; items of item_size must fit."""
    offset += cdr_padding(offset, 4)
    count = struct.unpack_from(order + 'I', data, offset)[0]
    offset += 4
    if count:
        offset += cdr_padding(offset, item_size)
    if offset + count * item_size > len(data):
        raise IndexError('count past the end')
    return offset, count


def _skip_string(data: bytes, order: str, offset: int) -> int:
    offset, length = _count_at(data, order, offset, 1)
    _text(data, offset, length)
    return offset + length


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
    return OdometryFields(ns_from_time(msg.header.stamp), msg.header.frame_id,
                          (pose.position.x, pose.position.y, pose.position.z), quaternion_from_msg(pose.orientation),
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
        text_at, length = _count_at(data, order, _AFTER_STAMP, 1)
        frame_id = _text(data, text_at, length)
        offset = _skip_string(data, order, text_at + length)
        offset += cdr_padding(offset, 8)
        if offset + 85 * 8 > len(data):
            raise IndexError('cut short')
        x, y, z, qx, qy, qz, qw = struct.unpack_from(order + '7d', data, offset)
        vx, vy, vz, wx, wy, wz = struct.unpack_from(order + '6d', data, offset + 43 * 8)
    except (IndexError, struct.error, UnicodeDecodeError):
        return odometry_fields(deserialize_message(data, Odometry))
    return OdometryFields(serialized_stamp_ns(data), frame_id, (x, y, z), (qw, qx, qy, qz), (vx, vy, vz),
                          (wx, wy, wz))


def _text(data: bytes, offset: int, length: int) -> str:
    """A CDR string's text: length counts its NUL."""
    if length and data[offset + length - 1] != 0:
        raise IndexError('a string without its NUL')
    return data[offset:offset + length - 1].decode() if length else ''


def command_from_msg(msg: JointState) -> tuple[list[str], list[float], int]:
    """Names, velocities and stamp of a rotor speed command, unchecked."""
    return list(msg.name), list(msg.velocity), ns_from_time(msg.header.stamp)


def command_to_msg(speeds: Sequence[float], stamp_ns: int, names: Sequence[str] = ()) -> JointState:
    msg = JointState()
    msg.header.stamp = time_from_ns(stamp_ns)
    msg.name = list(names)
    msg.velocity = [float(w) for w in speeds]
    return msg
