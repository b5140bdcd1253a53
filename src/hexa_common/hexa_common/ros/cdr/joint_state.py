"""sensor_msgs/JointState in CDR: the suite's writer, and its one reader of anyone's.

The writer (`SerializedJointState`) lays out a fixed frame and fixed joint names once and packs
the velocities (and efforts) per message. The reader (`serialized_command`) takes bytes laid out
as a writer of the same names writes them at once, walks any other layout
(`command_from_cdr`: other names, positions, efforts, frame ids), and leaves what does not
read as a JointState to rclpy's deserialiser, which says what is wrong with it.
"""

from __future__ import annotations

import struct
from collections.abc import Sequence

from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState

from hexa_common.ros.cdr.layout import AFTER_STAMP, NS_PER_S, STAMP, CdrTemplate, count_at, skip_string, text_at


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
        suite's sent it), else None: then a full reader must decide (`serialized_command`).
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
        offset = skip_string(data, order, AFTER_STAMP)  # past the frame_id
        offset, count = count_at(data, order, offset, 4)
        names = []
        for _ in range(count):
            offset, length = count_at(data, order, offset, 1)
            names.append(text_at(data, offset, length))
            offset += length
        offset, positions = count_at(data, order, offset, 8)
        offset, velocities = count_at(data, order, offset + 8 * positions, 8)
        count_at(data, order, offset + 8 * velocities, 8)  # the efforts must be there too, as rclpy reads them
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
    msg = deserialize_message(data, JointState)
    return list(msg.name), list(msg.velocity)
