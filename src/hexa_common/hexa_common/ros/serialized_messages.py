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

NS_PER_S = 1_000_000_000
ENCAPSULATION = b'\x00\x01\x00\x00'  # CDR, little endian
CDR_ORIGIN = len(ENCAPSULATION)  # CDR aligns every field counting from the end of the encapsulation header
STAMP = struct.Struct('<iI')  # builtin_interfaces/Time: int32 sec, uint32 nanosec


def cdr_padding(offset: int, size: int) -> int:
    """Bytes of padding before a field of `size` bytes at offset, in CDR (XCDR1) data."""
    return -(offset - CDR_ORIGIN) % size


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
        self.names = list(names)
        # What read() compares: everything between the stamp and the velocities, and from there to the efforts.
        self._fixed = (slice(self._stamp_at + STAMP.size, self._velocity_at),
                       slice(self._velocity_at + self._velocity.size, self._effort_at))

    def read(self, data: bytes) -> list[float] | None:
        """The velocities of `data` if it is laid out exactly as this class writes it (a peer of the
        suite's sent it), else None: then a full reader must decide (`conversions.serialized_command`).
        Two slices compared and one unpack, where walking the names costs a dozen reads."""
        buffer = self._buffer
        if len(data) != len(buffer) or data[:self._stamp_at] != buffer[:self._stamp_at] or any(
                data[part] != buffer[part] for part in self._fixed):
            return None
        return list(self._velocity.unpack_from(data, self._velocity_at))

    def data(self, stamp_ns: int, velocity: Sequence[float], effort: Sequence[float] = ()) -> bytes:
        """The message's bytes at this stamp, for `Publisher.publish`; the counts must be the layout's."""
        buffer = self._buffer
        STAMP.pack_into(buffer, self._stamp_at, stamp_ns // NS_PER_S, stamp_ns % NS_PER_S)
        self._velocity.pack_into(buffer, self._velocity_at, *velocity)
        self._effort.pack_into(buffer, self._effort_at, *effort)
        return bytes(buffer)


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
