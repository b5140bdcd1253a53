"""The conversions between the core's values and ROS messages that every node of the suite shares.

The core is NED/FRD with scalar-first quaternions (q0, q1, q2, q3); messages carry named
x, y, z, w fields in the node's output frames (ENU/FLU by default). Stamps, quaternions and
rotor-speed commands are converted here, as message objects; what is read or written straight
as CDR bytes is in `hexa_common.ros.cdr`, a module per message type.
"""

from __future__ import annotations

from collections.abc import Sequence

from builtin_interfaces.msg import Time
from geometry_msgs.msg import Quaternion
from sensor_msgs.msg import JointState

from hexa_common.ros.cdr.layout import NS_PER_S


def time_from_ns(ns: int) -> Time:
    return Time(sec=ns // NS_PER_S, nanosec=ns % NS_PER_S)


def ns_from_time(stamp: Time) -> int:
    return stamp.sec * NS_PER_S + stamp.nanosec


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


def command_from_msg(msg: JointState) -> tuple[list[str], list[float], int]:
    """Names, velocities and stamp of a rotor speed command, unchecked."""
    return list(msg.name), list(msg.velocity), ns_from_time(msg.header.stamp)


def command_to_msg(speeds: Sequence[float], stamp_ns: int, names: Sequence[str] = ()) -> JointState:
    msg = JointState()
    msg.header.stamp = time_from_ns(stamp_ns)
    msg.name = list(names)
    msg.velocity = [float(w) for w in speeds]
    return msg
