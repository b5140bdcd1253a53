"""Messages kept serialised, refilled in place: a fixed layout laid out once, numbers packed per period.

rclpy turns a Python message into C before it serialises it, field by field; for the few
messages the lockstep loop sends every period, with fixed frames and names, packing the
numbers into bytes laid out once costs a fraction of that, and rclpy's publish takes the
bytes as they are.

The layout is CDR (XCDR1) little endian, what rmw_fastrtps_cpp writes: a 4-byte
encapsulation header, then each field aligned to its own size counted from the end of that
header; a string is a uint32 length that counts its NUL, then the bytes; a sequence is a
uint32 count, then its items (aligned only when there are any). The tests check each
message against rclpy's own serialisation, byte for byte.
"""

from __future__ import annotations

import struct
from collections.abc import Sequence

from hexa_dynamics.ros.conversions import NS_PER_S, cdr_padding

ENCAPSULATION = b'\x00\x01\x00\x00'  # CDR, little endian
STAMP = struct.Struct('<iI')  # builtin_interfaces/Time: int32 sec, uint32 nanosec


class CdrTemplate:
    """The bytes of a message being laid out: fixed fields written, slots for the changing ones reserved."""

    def __init__(self) -> None:
        self.buffer = bytearray(ENCAPSULATION)

    def align(self, size: int) -> int:
        """Pad for a field of `size` bytes; its offset."""
        self.buffer += bytes(cdr_padding(len(self.buffer), size))
        return len(self.buffer)

    def uint32(self, value: int) -> None:
        self.align(4)
        self.buffer += struct.pack('<I', value)

    def string(self, text: str) -> None:
        data = text.encode() + b'\0'
        self.uint32(len(data))
        self.buffer += data

    def reserve(self, size: int, alignment: int) -> int:
        """Room for `size` bytes aligned to `alignment`, packed later; its offset."""
        offset = self.align(alignment)
        self.buffer += bytes(size)
        return offset

    def doubles(self, count: int) -> int:
        """A sequence of `count` float64 to pack later: its count now, its offset for the values."""
        self.uint32(count)
        return self.reserve(8 * count, 8) if count else len(self.buffer)


class SerializedJointState:
    """A sensor_msgs/JointState with a fixed frame and joint names, no positions, and `velocity_count`
    velocities and `effort_count` efforts set per message."""

    def __init__(self, names: Sequence[str], velocity_count: int, effort_count: int = 0,
                 frame_id: str = '') -> None:
        layout = CdrTemplate()
        self._stamp_at = layout.reserve(STAMP.size, 4)
        layout.string(frame_id)
        layout.uint32(len(names))
        for name in names:
            layout.string(name)
        layout.doubles(0)  # position
        self._velocity_at = layout.doubles(velocity_count)
        self._effort_at = layout.doubles(effort_count)
        self._velocity = struct.Struct(f'<{velocity_count}d')
        self._effort = struct.Struct(f'<{effort_count}d')
        self._buffer = layout.buffer

    def data(self, stamp_ns: int, velocity: Sequence[float], effort: Sequence[float] = ()) -> bytes:
        """The message's bytes at this stamp, for `Publisher.publish`; the counts must be the layout's."""
        buffer = self._buffer
        STAMP.pack_into(buffer, self._stamp_at, stamp_ns // NS_PER_S, stamp_ns % NS_PER_S)
        self._velocity.pack_into(buffer, self._velocity_at, *velocity)
        self._effort.pack_into(buffer, self._effort_at, *effort)
        return bytes(buffer)
