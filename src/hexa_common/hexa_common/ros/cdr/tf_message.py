"""tf2_msgs/TFMessage in CDR: the world's writer of /tf (each period packs only what changes), and its stamp reader.

The world's moving frames stay the same from one period to the next; only the stamps and
the seven doubles of each transform change. rclpy takes about 225 µs to serialise the
TFMessage of 8 vehicles (56 transforms) and its Python objects cost more to fill; packing
the numbers into bytes laid out once costs a small fraction of that, and rclpy's publish
takes the bytes as they are.

The layout (`layout`): a uint32 count and that many TransformStamped, each the
header's stamp and frame_id, the child_frame_id, then translation x, y, z and rotation x, y,
z, w. test_serialized_tf checks the message against rclpy's own serialisation.
"""

from __future__ import annotations

import struct
from collections.abc import Sequence

from hexa_common.ros.cdr.layout import CDR_ORIGIN, NS_PER_S, STAMP, CdrTemplate, stamp_at

_VALUES = struct.Struct('<7d')


class SerializedTFMessage:
    """The CDR bytes of a TFMessage of fixed (parent, child) frame pairs, refilled in place."""

    def __init__(self, frames: Sequence[tuple[str, str]]) -> None:
        self.frames = tuple(frames)
        layout = CdrTemplate()
        layout.uint32(len(self.frames))
        self._offsets: list[tuple[int, int]] = []  # per transform: where its stamp and its doubles go
        for parent, child in self.frames:
            stamp_at = layout.reserve(STAMP.size, 4)
            layout.string(parent)
            layout.string(child)
            self._offsets.append((stamp_at, layout.reserve(_VALUES.size, 8)))
        self._buffer = layout.buffer

    def pack(self, index: int, stamp_ns: int, translation: Sequence[float],
             rotation_xyzw: Sequence[float]) -> None:
        """Set transform `index`: its stamp, its translation and its rotation as a message's x, y, z, w."""
        stamp_at, values_at = self._offsets[index]
        STAMP.pack_into(self._buffer, stamp_at, stamp_ns // NS_PER_S, stamp_ns % NS_PER_S)
        _VALUES.pack_into(self._buffer, values_at, *translation, *rotation_xyzw)

    @property
    def data(self) -> bytes:
        """The message as it stands, for `Publisher.publish`."""
        return bytes(self._buffer)


def serialized_tf_stamp_ns(data: bytes) -> int | None:
    """The stamp of a CDR-serialised TFMessage's first transform (the world stamps all of a period's alike), or None.

    After the encapsulation header come the transforms' uint32 count, then the first header's stamp.
    """
    if len(data) < 8 or not struct.unpack_from('<I' if data[1] & 1 else '>I', data, CDR_ORIGIN)[0]:
        return None
    return stamp_at(data, CDR_ORIGIN + 4)
