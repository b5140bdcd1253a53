"""Recording to rosbag2 (MCAP storage) with the `mcap` library's writer, no rosbag2 needed.

Messages are stored as they arrived, serialised (CDR), with their receive times. A
recording is one bag, or with `split_seconds` > 0 a folder of bags (`part_0000`, ...).

Crash-safe through the MCAP tooling, not around it: the writer does not chunk, so each
message is one record appended to the file, and every `CHECKPOINT_PERIOD` s of wall time
the file is flushed and metadata.yaml rewritten (atomically) with the counts so far. A
process killed with SIGKILL therefore leaves a file that holds every record up to the
last flush, and at most one record cut short, with no summary or footer: `bag_recovery`
reads it record by record with the `mcap` library and writes it whole, as `mcap recover`
does. The readers here (`read_recording`, `read_raw`) do that first for a bag that needs
it, so a killed bench's bag opens; `python -m hexa_bench.recording.bag_recovery BAG` does
it for `ros2 bag` or any other reader. `close` writes the summary and footer.

Measured against the alternatives (BENCHMARKS.md, "Bag recovery"): the writer killed at
random moments loses what it wrote in the last few tens of milliseconds (its file
buffer); rosbags' own writer keeps a 1 MiB chunk in memory and loses all of it.
"""

from __future__ import annotations

import time
from collections.abc import Collection, Iterator
from pathlib import Path
from typing import BinaryIO

from mcap.writer import Writer
from rosbags.highlevel import AnyReader
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime

from hexa_bench.recording.bag_metadata import (
    LIBRARY,
    TYPESTORE,
    TopicRecord,
    new_topic,
    recording_parts,
    write_metadata,
)
from hexa_bench.recording.bag_recovery import cut_bag_messages, is_whole, mcap_file

CHECKPOINT_PERIOD = 0.25  # s of wall time between two flushes of the open bag
_NEVER = QosTime(sec=0, nsec=0)
# What a latched topic (/tf_static, robot_description) is offered with: `ros2 bag play` latches it again.
LATCHED_QOS = Qos(history=QosHistory.KEEP_LAST, depth=1, reliability=QosReliability.RELIABLE,
                  durability=QosDurability.TRANSIENT_LOCAL, deadline=_NEVER, lifespan=_NEVER,
                  liveliness=QosLiveliness.AUTOMATIC, liveliness_lease_duration=_NEVER,
                  avoid_ros_namespace_conventions=False)


class BagRecorder:
    """Writes (topic, type, serialised message, receive time) into rosbag2 MCAP bags."""

    def __init__(self, path: Path, split_seconds: float = 0.0) -> None:
        self.path = path
        self.split_seconds = split_seconds
        self.counts: dict[str, int] = {}
        self._types: dict[str, str] = {}
        self._file: BinaryIO | None = None
        self._writer: Writer | None = None
        self._bag: Path = path
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}  # topic -> MCAP channel id
        self._topics: dict[str, TopicRecord] = {}  # topic -> what metadata.yaml says of it
        self._latched: dict[str, tuple[bytes, int]] = {}  # newest message of each latched topic written
        self._latched_topics: set[str] = set()
        self._part = 0
        self._opened_at = 0.0
        self._checkpointed_at = 0.0
        self._dirty = False  # messages written since the last checkpoint
        if path.exists():
            raise FileExistsError(f'{path} already exists; choose a new output folder')

    def open(self) -> None:
        """Create the bag now (an MCAP file with its header, and metadata.yaml), not at the first message; once."""
        if self._writer is None:
            self._open()

    def _open(self) -> None:
        self._bag = self.path / f'part_{self._part:04d}' if self.split_seconds > 0 else self.path
        self._bag.mkdir(parents=True)
        self._file = (self._bag / f'{self._bag.name}.mcap').open('wb')
        self._writer = Writer(self._file, use_chunking=False)
        self._writer.start(profile='ros2', library=LIBRARY)
        self._schemas, self._channels, self._topics = {}, {}, {}
        for topic, message_type in self._types.items():
            self._connect(topic, message_type)
        for topic, (data, receive_time_ns) in self._latched.items():  # each part opens whole, as rosbag2's do
            self._append(topic, data, receive_time_ns)
        self._opened_at = self._checkpointed_at = time.monotonic()
        self._dirty = True
        self.checkpoint()  # a bag that opens from the very start, even before its first message

    def _connect(self, topic: str, message_type: str) -> None:
        if message_type not in self._schemas:
            definition, _ = TYPESTORE.generate_msgdef(message_type, ros_version=2)
            self._schemas[message_type] = self._writer.register_schema(message_type, 'ros2msg', definition.encode())
        record = new_topic(topic, message_type, [LATCHED_QOS] if topic in self._latched_topics else [])
        self._channels[topic] = self._writer.register_channel(topic, 'cdr', self._schemas[message_type],
                                                              record.channel_metadata())
        self._topics[topic] = record

    def _append(self, topic: str, data: bytes, receive_time_ns: int) -> None:
        self._writer.add_message(self._channels[topic], receive_time_ns, data, receive_time_ns)
        self._topics[topic].add(receive_time_ns)

    def write(self, topic: str, message_type: str, data: bytes, receive_time_ns: int, latched: bool = False) -> None:
        """Store one message; message_type as 'nav_msgs/msg/Odometry'. A latched topic's newest
        message is also the first of every later bag part."""
        if latched:
            self._latched_topics.add(topic)
        if self._writer is None:
            self._open()
        elif self.split_seconds > 0 and time.monotonic() - self._opened_at >= self.split_seconds:
            self._close_writer()
            self._part += 1
            self._open()
        if topic not in self._channels:
            self._types[topic] = message_type
            self._connect(topic, message_type)
        self._append(topic, data, receive_time_ns)
        if latched:
            self._latched[topic] = (bytes(data), receive_time_ns)
        self.counts[topic] = self.counts.get(topic, 0) + 1
        self._dirty = True
        if time.monotonic() - self._checkpointed_at >= CHECKPOINT_PERIOD:
            self.checkpoint()

    def checkpoint(self) -> None:
        """Put the open bag's records on disk as they stand, and metadata.yaml with them: what a SIGKILL
        now would leave (the page cache holds them; a SIGKILL does not lose it)."""
        if self._writer is None or not self._dirty:
            return
        self._file.flush()
        self._write_metadata()
        self._checkpointed_at, self._dirty = time.monotonic(), False

    def _write_metadata(self) -> None:
        write_metadata(self._bag, f'{self._bag.name}.mcap', list(self._topics.values()))

    def _close_writer(self) -> None:
        if self._writer is not None:
            self._writer.finish()  # the summary and footer: a whole MCAP file with its index
            self._file.close()
            self._write_metadata()
            self._writer = self._file = None

    def close(self) -> None:
        self._close_writer()


def read_recording(path: Path, topics: Collection[str] | None = None) -> Iterator[tuple[str, int, object]]:
    """(topic, receive time ns, deserialised message) for every message of a recording, or of
    `topics` only (the others are not even deserialised)."""
    for topic, message_type, timestamp, data in _read(path, topics):
        yield topic, timestamp, TYPESTORE.deserialize_cdr(data, message_type)


def read_raw(path: Path, topics: Collection[str] | None = None) -> Iterator[tuple[str, int, bytes]]:
    """(topic, receive time ns, CDR bytes) of every message of a recording, or of `topics` only, one at a
    time: a reader of a long flight holds one message, not the flight."""
    for topic, _type, timestamp, data in _read(path, topics):
        yield topic, timestamp, data


def _read(path: Path, topics: Collection[str] | None) -> Iterator[tuple[str, str, int, bytes]]:
    """The whole parts through rosbags (in receive-time order), then a part a kill cut short, if any (only
    the last one can be: the recorder closes a part before it opens the next), in the order it was written.
    Nothing is written: a bag still being recorded reads as what is on disk so far."""
    parts = recording_parts(path)
    if not parts:
        raise FileNotFoundError(f'no readable bag in {path}')
    whole = [part for part in parts if is_whole(mcap_file(part))]
    if whole:
        with AnyReader(whole, default_typestore=TYPESTORE) as reader:
            chosen = reader.connections if topics is None else [c for c in reader.connections if c.topic in topics]
            if chosen:
                for connection, timestamp, data in reader.messages(connections=chosen):
                    yield connection.topic, connection.msgtype, timestamp, data
    for part in parts:
        if part not in whole:
            yield from cut_bag_messages(part, topics)
