"""Recording to rosbag2 (MCAP storage) with the pure-Python `rosbags` writer, no rosbag2 needed.

Messages are stored as they arrived, serialised (CDR), with their receive times. A
recording is one bag, or with `split_seconds` > 0 a folder of bags (`part_0000`, ...), each
closed and complete when the next begins, so a process killed without warning loses at
most the part it was writing. `read_recording` reads either layout back.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from pathlib import Path

from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)


class BagRecorder:
    """Writes (topic, type, serialised message, receive time) into rosbag2 MCAP bags."""

    def __init__(self, path: Path, split_seconds: float = 0.0) -> None:
        self.path = path
        self.split_seconds = split_seconds
        self.counts: dict[str, int] = {}
        self._types: dict[str, str] = {}
        self._writer: Writer | None = None
        self._connections: dict[str, object] = {}
        self._part = 0
        self._opened_at = 0.0
        if path.exists():
            raise FileExistsError(f'{path} already exists; choose a new output folder')

    def _open(self) -> None:
        target = self.path / f'part_{self._part:04d}' if self.split_seconds > 0 else self.path
        if self.split_seconds > 0:
            self.path.mkdir(parents=True, exist_ok=True)
        self._writer = Writer(target, version=9, storage_plugin=StoragePlugin.MCAP)
        self._writer.open()
        self._connections = {topic: self._writer.add_connection(topic, kind, typestore=TYPESTORE)
                             for topic, kind in self._types.items()}
        self._opened_at = time.monotonic()

    def write(self, topic: str, message_type: str, data: bytes, receive_time_ns: int) -> None:
        """Store one message; message_type as 'nav_msgs/msg/Odometry'."""
        if self._writer is None:
            self._open()
        elif self.split_seconds > 0 and time.monotonic() - self._opened_at >= self.split_seconds:
            self._writer.close()
            self._part += 1
            self._open()
        if topic not in self._connections:
            self._types[topic] = message_type
            self._connections[topic] = self._writer.add_connection(topic, message_type, typestore=TYPESTORE)
        self._writer.write(self._connections[topic], receive_time_ns, data)
        self.counts[topic] = self.counts.get(topic, 0) + 1

    def close(self) -> None:
        if self._writer is not None:
            self._writer.close()
            self._writer = None


def recording_parts(path: Path) -> list[Path]:
    """The bag folders of a recording, in order: itself, or its part_NNNN folders."""
    if (path / 'metadata.yaml').exists():
        return [path]
    return sorted(p for p in path.glob('part_*') if (p / 'metadata.yaml').exists())


def read_recording(path: Path) -> Iterator[tuple[str, int, object]]:
    """(topic, receive time ns, deserialised message) for every message of a recording."""
    parts = recording_parts(path)
    if not parts:
        raise FileNotFoundError(f'no readable bag in {path}')
    with AnyReader(parts, default_typestore=TYPESTORE) as reader:
        for connection, timestamp, data in reader.messages():
            yield connection.topic, timestamp, reader.deserialize(data, connection.msgtype)
