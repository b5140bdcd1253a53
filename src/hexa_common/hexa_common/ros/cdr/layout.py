"""CDR (XCDR1), as rmw_fastrtps_cpp writes it: the primitives every reader and writer of the suite uses.

The layout: a 4-byte encapsulation header (its second byte says the byte order; the suite
writes little endian), then each field aligned to its own size counted from the end of that
header; a string is a uint32 length that counts its NUL, then the bytes; a sequence is a
uint32 count, then its items (aligned only when there are any). A message that begins with a
std_msgs/Header (or is a builtin_interfaces/Time, as /clock) has its stamp first, so
`serialized_stamp_ns` reads the stamp of any of them.
"""

from __future__ import annotations

import struct

NS_PER_S = 1_000_000_000
ENCAPSULATION = b'\x00\x01\x00\x00'  # CDR, little endian
CDR_ORIGIN = len(ENCAPSULATION)  # CDR aligns every field counting from the end of the encapsulation header
STAMP = struct.Struct('<iI')  # builtin_interfaces/Time: int32 sec, uint32 nanosec
AFTER_STAMP = CDR_ORIGIN + STAMP.size  # a Header's int32 sec and uint32 nanosec come first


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


def serialized_stamp_ns(data: bytes) -> int | None:
    """The stamp of a CDR-serialised message that begins with a std_msgs/Header or a Time (/clock), or None.

    The stamp's int32 sec and uint32 nanosec are the first fields after the 4-byte
    encapsulation header, whose second byte says the byte order: read them without
    deserialising the rest (a flood of stale commands is refused on this alone).
    """
    return stamp_at(data, CDR_ORIGIN)


def stamp_at(data: bytes, offset: int) -> int | None:
    """The int32 sec and uint32 nanosec at offset of CDR data, in the byte order its header says, as ns."""
    if len(data) < offset + 8:
        return None
    sec, nanosec = struct.unpack_from('<iI' if data[1] & 1 else '>iI', data, offset)
    return sec * NS_PER_S + nanosec


def count_at(data: bytes, order: str, offset: int, item_size: int) -> tuple[int, int]:
    """(offset of the first item, count) of the uint32 count aligned at offset; items of item_size must fit."""
    offset += cdr_padding(offset, 4)
    count = struct.unpack_from(order + 'I', data, offset)[0]
    offset += 4
    if count:
        offset += cdr_padding(offset, item_size)
    if offset + count * item_size > len(data):
        raise IndexError('count past the end')
    return offset, count


def skip_string(data: bytes, order: str, offset: int) -> int:
    offset, length = count_at(data, order, offset, 1)
    text_at(data, offset, length)
    return offset + length


def text_at(data: bytes, offset: int, length: int) -> str:
    """A CDR string's text: length counts its NUL."""
    if length and data[offset + length - 1] != 0:
        raise IndexError('a string without its NUL')
    return data[offset:offset + length - 1].decode() if length else ''
