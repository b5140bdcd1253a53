"""The MCAP writer's file, kept a whole MCAP file on disk at every instant, even under SIGKILL.

A SIGKILL can cut a write short at any page boundary: one 400 kB commit was seen cut at
393,216 bytes, and the bag's end magic with it. So nothing a reader sees changes by a big
write. The file on disk is always

    [header and committed records][G]    G = a pad record (opcode 0x80, length 37) around
                                         the interim footer (no summary: readers scan)

MCAP readers skip private records (opcodes 0x80-0xFF), and a zero byte reads as an empty
record of 9 bytes. A commit of records D (padded to a multiple of 9 bytes) then goes:

1. the next G, at its final place beyond the end, over a hole of zeros that readers step through;
2. a pad header Q over the hole, at its start, so that readers skip it;
3. D into the hole: the one big write; cut anywhere, it stays inside Q, unseen;
4. Q's length set to 0 (aligned 8 bytes): readers step into D, then to the new G.

The writes of steps 1, 2 and 4 each lie within one page (the padding sees to it), and a
write within a page is whole or not done at all. The writer's offsets stay right because
`tell()` counts the records added between commits. Only `close` appends its tail (summary
and real footer, a few kB, after a last safe commit) in one plain write.
"""

from __future__ import annotations

import os
import struct
from collections.abc import Callable
from typing import BinaryIO

PAGE = 4096  # bytes: a write within one page is not cut by a signal
PAD = 0x80  # a private MCAP opcode: readers skip the record
_FOOTER = b'\x02' + struct.pack('<QQQI', 20, 0, 0, 0) + b'\x89MCAP0\r\n'  # no summary section
GUARDED_FOOTER = bytes([PAD]) + struct.pack('<Q', len(_FOOTER)) + _FOOTER  # G: 46 bytes
_RECORD_HEADER = 9  # opcode and uint64 length
_SMALL_WRITES = len(GUARDED_FOOTER) + _RECORD_HEADER  # G and the next Q, kept within one page


def pad_record(size: int) -> bytes:
    """A private record of exactly `size` bytes (at least 9)."""
    return bytes([PAD]) + struct.pack('<Q', size - _RECORD_HEADER) + bytes(size - _RECORD_HEADER)


def padding_for(data_end: int, data_size: int) -> int:
    """Bytes of pad record after data_size bytes of records that end at data_end: a multiple
    of 9 in all, and the G and Q that follow within one page."""
    remainder = -data_size % 9
    size = remainder if remainder == 0 else remainder + 9  # a pad record has at least 9 bytes
    while (data_end + size) % PAGE > PAGE - _SMALL_WRITES:
        size += 9
    return size


class CommittedFile:
    """Stands in for the MCAP writer's file: what it writes waits in memory until `commit`."""

    def __init__(self, raw: BinaryIO, pwrite: Callable[[int, bytes, int], int] | None = None) -> None:
        raw.flush()  # the writer's magic and header
        self._raw = raw
        self._fd = raw.fileno()
        self._pwrite = pwrite if pwrite is not None else os.pwrite
        start = raw.tell()
        pad = padding_for(start, 0)
        self._write(pad_record(pad) + GUARDED_FOOTER if pad else GUARDED_FOOTER, start)
        self._guard = start + pad  # where the G of the file's end begins
        self._pending = bytearray()

    @property
    def _data_start(self) -> int:
        return self._guard + _SMALL_WRITES  # where the next committed records land, after G and Q

    def write(self, data: bytes) -> int:
        self._pending += data
        return len(data)

    def tell(self) -> int:
        return self._data_start + len(self._pending)

    @property
    def has_pending(self) -> bool:
        return bool(self._pending)

    def commit(self) -> None:
        """Put the pending records on disk; a reader sees all of them or none, whenever this is cut."""
        if not self._pending:
            return
        start = self._data_start
        pad = padding_for(start + len(self._pending), len(self._pending))
        records = bytes(self._pending) + (pad_record(pad) if pad else b'')
        queue_at = self._guard + len(GUARDED_FOOTER)
        next_guard = start + len(records)
        self._write(GUARDED_FOOTER, next_guard)  # 1: the new end, over a hole
        self._write(bytes([PAD]) + struct.pack('<Q', len(records)), queue_at)  # 2: Q hides the hole
        self._write(records, start)  # 3: the records, inside Q
        self._write(struct.pack('<Q', 0), queue_at + 1)  # 4: Q empty: the records are in the file
        self._guard = next_guard
        self._pending.clear()

    def close(self) -> None:
        """The writer's summary and real footer are pending: append them behind an empty Q, end there."""
        self._write(bytes([PAD]) + struct.pack('<Q', 0) + bytes(self._pending), self._guard + len(GUARDED_FOOTER))
        self._pending.clear()
        self._raw.close()

    def _write(self, data: bytes, offset: int) -> None:
        view = memoryview(data)
        while view:
            written = self._pwrite(self._fd, view, offset)
            view, offset = view[written:], offset + written
