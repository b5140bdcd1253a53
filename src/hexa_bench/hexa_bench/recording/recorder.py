"""Recording to rosbag2 (MCAP storage) with the pure-Python `rosbags` writer, no rosbag2 needed.

Messages are stored as they arrived, serialised (CDR), with their receive times. A
recording is one bag, or with `split_seconds` > 0 a folder of bags (`part_0000`, ...).

Crash-safe: the MCAP writer's records reach the disk only through `committed_file`, which
keeps the file on disk a whole MCAP file at every instant, even when a SIGKILL cuts one of
its writes short. Every
`CHECKPOINT_PERIOD` s of wall time the pending chunk is closed and committed, and
metadata.yaml is rewritten (atomically) with the counts so far. A process killed with
SIGKILL therefore leaves a bag that rosbags' `AnyReader` (or `ros2 bag`) opens as it is,
holding everything up to the last commit. `close` commits what is left and then appends the
real index and summary.

This reaches into the pinned rosbags writer (`Writer.storage`, its file and pending chunk,
and the metadata layout of `Writer.close`); test_recorder fails if an upgrade moves them.
"""

from __future__ import annotations

import time
from collections.abc import Collection, Iterator
from pathlib import Path

import yaml
from rosbags.highlevel import AnyReader
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.rosbag2.metadata import dump_qos_v9
from rosbags.typesys import Stores, get_typestore

from hexa_bench.recording.committed_file import CommittedFile

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
# libyaml's emitter when PyYAML has it: metadata.yaml is rewritten four times a second, and the pure-Python
# one spent a sixth of the bench's CPU on it with 4 vehicles.
_YAML_DUMPER = getattr(yaml, 'CSafeDumper', yaml.SafeDumper)
CHECKPOINT_PERIOD = 0.25  # s of wall time between two states of the open bag that a reader can open
BAG_VERSION = 9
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
        self._writer: Writer | None = None
        self._connections: dict[str, object] = {}
        self._latched: dict[str, tuple[bytes, int]] = {}  # newest message of each latched topic written
        self._latched_topics: set[str] = set()
        self._part = 0
        self._opened_at = 0.0
        self._checkpointed_at = 0.0
        self._dirty = False  # messages written since the last checkpoint
        if path.exists():
            raise FileExistsError(f'{path} already exists; choose a new output folder')

    def open(self) -> None:
        """Create the bag now (a whole, empty MCAP file), not at the first message; once."""
        if self._writer is None:
            self._open()

    def _open(self) -> None:
        target = self.path / f'part_{self._part:04d}' if self.split_seconds > 0 else self.path
        if self.split_seconds > 0:
            self.path.mkdir(parents=True, exist_ok=True)
        self._writer = Writer(target, version=BAG_VERSION, storage_plugin=StoragePlugin.MCAP)
        self._writer.open()
        self._writer.storage.bio = CommittedFile(self._writer.storage.bio)
        self._connections = {topic: self._connect(topic, kind) for topic, kind in self._types.items()}
        for topic, (data, receive_time_ns) in self._latched.items():  # each part opens whole, as rosbag2's do
            self._writer.write(self._connections[topic], receive_time_ns, data)
        self._opened_at = self._checkpointed_at = time.monotonic()
        self._dirty = True
        self.checkpoint()  # a bag that opens from the very start, even before its first message

    def _connect(self, topic: str, message_type: str) -> object:
        qos = (LATCHED_QOS,) if topic in self._latched_topics else ()
        return self._writer.add_connection(topic, message_type, typestore=TYPESTORE, offered_qos_profiles=qos)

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
        if topic not in self._connections:
            self._types[topic] = message_type
            self._connections[topic] = self._connect(topic, message_type)
        self._writer.write(self._connections[topic], receive_time_ns, data)
        if latched:
            self._latched[topic] = (bytes(data), receive_time_ns)
        self.counts[topic] = self.counts.get(topic, 0) + 1
        self._dirty = True
        if time.monotonic() - self._checkpointed_at >= CHECKPOINT_PERIOD:
            self.checkpoint()
        elif self._writer.storage.bio.has_pending:
            self._writer.storage.bio.commit()  # the writer closed a full (1 MiB) chunk

    def checkpoint(self) -> None:
        """Make the open bag whole on disk as it stands: what a SIGKILL now would leave."""
        writer = self._writer
        if writer is None or not self._dirty:
            return
        storage = writer.storage
        if storage.chunk.bio.tell():
            storage.close_chunk()
        storage.bio.commit()
        metadata = writer.metapath.with_suffix('.yaml.tmp')
        metadata.write_text(_metadata_text(writer), 'utf8')
        metadata.replace(writer.metapath)
        self._checkpointed_at, self._dirty = time.monotonic(), False

    def _close_writer(self) -> None:
        writer = self._writer
        if writer is not None:
            self.checkpoint()  # every record safely in: only the summary goes in one plain write
            writer.close()
            self._writer = None

    def close(self) -> None:
        self._close_writer()


def _metadata_text(writer: Writer) -> str:
    """metadata.yaml of an open bag as `Writer.close` would write it now (version 9, MCAP, uncompressed)."""
    count = sum(writer.counts.values())
    start = writer.min_timestamp if count else 0
    duration = writer.max_timestamp - writer.min_timestamp if count else 0
    name = writer.storage.path.name
    information = {
        'version': BAG_VERSION,
        'storage_identifier': 'mcap',
        'relative_file_paths': [name],
        'duration': {'nanoseconds': duration},
        'starting_time': {'nanoseconds_since_epoch': start},
        'message_count': count,
        'topics_with_message_count': [
            {'topic_metadata': {'name': c.topic, 'type': c.msgtype,
                                'serialization_format': c.ext.serialization_format,
                                'offered_qos_profiles': dump_qos_v9(c.ext.offered_qos_profiles),
                                'type_description_hash': c.digest},
             'message_count': writer.counts[c.id]}
            for c in writer.connections
        ],
        'compression_format': '',
        'compression_mode': '',
        'files': [{'path': name, 'starting_time': {'nanoseconds_since_epoch': start},
                   'duration': {'nanoseconds': duration}, 'message_count': count}],
        'custom_data': None,
        'ros_distro': 'rosbags',
    }
    return yaml.dump({'rosbag2_bagfile_information': information}, Dumper=_YAML_DUMPER, default_flow_style=False,
                     sort_keys=False)


def recording_parts(path: Path) -> list[Path]:
    """The bag folders of a recording, in order: itself, or its part_NNNN folders."""
    if (path / 'metadata.yaml').exists():
        return [path]
    return sorted(p for p in path.glob('part_*') if (p / 'metadata.yaml').exists())


def read_recording(path: Path, topics: Collection[str] | None = None) -> Iterator[tuple[str, int, object]]:
    """(topic, receive time ns, deserialised message) for every message of a recording, or of
    `topics` only (the others are not even deserialised)."""
    with AnyReader(_parts(path), default_typestore=TYPESTORE) as reader:
        for connection, timestamp, data in _messages(reader, topics):
            yield connection.topic, timestamp, reader.deserialize(data, connection.msgtype)


def read_raw(path: Path, topics: Collection[str] | None = None) -> Iterator[tuple[str, int, bytes]]:
    """(topic, receive time ns, CDR bytes) of every message of a recording, or of `topics` only, one at a
    time: a reader of a long flight holds one message, not the flight."""
    with AnyReader(_parts(path), default_typestore=TYPESTORE) as reader:
        for connection, timestamp, data in _messages(reader, topics):
            yield connection.topic, timestamp, data


def _parts(path: Path) -> list[Path]:
    parts = recording_parts(path)
    if not parts:
        raise FileNotFoundError(f'no readable bag in {path}')
    return parts


def _messages(reader: AnyReader, topics: Collection[str] | None) -> Iterator[tuple[object, int, bytes]]:
    chosen = reader.connections if topics is None else [c for c in reader.connections if c.topic in topics]
    if chosen:
        yield from reader.messages(connections=chosen)
