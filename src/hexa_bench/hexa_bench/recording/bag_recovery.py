"""Make whole a bag whose MCAP file a kill cut short, with the `mcap` library, as `mcap recover` does.

The recorder appends one record per message and writes the summary and footer only at its
close (`recorder`), so a recorder killed with SIGKILL leaves a file that ends after its last
flushed record, or inside one, with no footer. Reading it record by record keeps every whole
record; the cut one, if any, is dropped (the reader raises at its end). The recovered file
(summary and footer written) takes the cut one's place atomically, the cut one is kept beside it
as `<name>.mcap.cut` (nothing of a user's is thrown away), and metadata.yaml is rewritten with
what it really holds, so rosbags, `ros2 bag` and Foxglove open it as any bag. A file that does
not begin as an MCAP file does is refused (`NotAnMcapFileError`) and left as it is.

    python -m hexa_bench.recording.bag_recovery BAG_FOLDER   # a bag, or a recording of parts
"""

from __future__ import annotations

import struct
import sys
from collections.abc import Collection, Iterator
from dataclasses import dataclass
from pathlib import Path

from mcap.exceptions import McapError
from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import Writer

from hexa_bench.recording.bag_metadata import LIBRARY, TopicRecord, recording_parts, topic_from_channel, write_metadata

MAGIC = b'\x89MCAP0\r\n'  # the MCAP file's first and last eight bytes


class NotAnMcapFileError(ValueError):
    """A bag's file that is not an MCAP file, whole or cut: nothing is recovered from it, and it is left alone."""


@dataclass(frozen=True)
class Recovery:
    """What a recovery kept of a cut file."""

    path: Path
    messages: int  # whole message records kept
    cut_size: int  # bytes of the cut file
    kept: Path  # the cut file, as it was


def is_whole(path: Path) -> bool:
    """Whether an MCAP file ends with its footer's magic (a file the recorder closed)."""
    with path.open('rb') as file:
        size = file.seek(0, 2)
        if size < 2 * len(MAGIC):
            return False
        file.seek(size - len(MAGIC))
        return file.read() == MAGIC


def mcap_file(bag: Path) -> Path:
    """The one MCAP file of a bag folder."""
    files = sorted(bag.glob('*.mcap'))
    if len(files) != 1:
        raise FileNotFoundError(f'{bag}: expected one .mcap file, found {len(files)}')
    return files[0]


def whole_records(path: Path) -> Iterator[Schema | Channel | Message]:
    """The schemas, channels and messages of an MCAP file, whole or cut, in file order, up to any cut record.

    Reads only: a file a recorder is still writing can be read, and stays the recorder's."""
    with path.open('rb') as source:
        try:
            for record in StreamReader(source).records:
                if isinstance(record, (Schema, Channel, Message)):
                    yield record
        except (McapError, ValueError, struct.error):  # EndOfFile in the cut record; a cut magic or string
            return


def cut_bag_messages(bag: Path, topics: Collection[str] | None = None) -> Iterator[tuple[str, str, int, bytes]]:
    """(topic, message type, receive time ns, CDR bytes) of a cut bag's whole messages, in the order written."""
    types: dict[int, str] = {}
    channels: dict[int, tuple[str, str]] = {}
    for record in whole_records(mcap_file(bag)):
        if isinstance(record, Schema):
            types[record.id] = record.name
        elif isinstance(record, Channel):
            channels[record.id] = (record.topic, types[record.schema_id])
        else:
            topic, message_type = channels[record.channel_id]
            if topics is None or topic in topics:
                yield topic, message_type, record.log_time, record.data


def recover_cut_bag(bag: Path) -> Recovery | None:
    """Recover the bag folder's MCAP file if a kill cut it; None when it is whole (nothing is written).
    Only for a bag nobody writes any more: the recovered file replaces the one a writer would hold."""
    path = mcap_file(bag)
    if is_whole(path):
        return None
    with path.open('rb') as file:
        start = file.read(len(MAGIC))
    if not MAGIC.startswith(start):  # a file cut inside its magic is a prefix of it
        raise NotAnMcapFileError(f'{path}: not an MCAP file (it begins {start!r}); left as it is')
    staged = path.with_suffix('.mcap.recovering')
    topics: dict[int, TopicRecord] = {}
    schemas: dict[int, tuple[int, str]] = {}  # source schema id -> (recovered id, type name)
    channels: dict[int, int] = {}  # source channel id -> recovered channel id
    kept = 0
    with staged.open('wb') as target:
        writer = Writer(target, use_chunking=False)
        writer.start(profile='ros2', library=LIBRARY)
        for record in whole_records(path):
            if isinstance(record, Schema):
                schemas[record.id] = (writer.register_schema(record.name, record.encoding, record.data), record.name)
            elif isinstance(record, Channel):
                schema_id, message_type = schemas[record.schema_id]
                channels[record.id] = writer.register_channel(record.topic, record.message_encoding, schema_id,
                                                              record.metadata)
                topics[record.id] = topic_from_channel(record.topic, message_type, record.metadata)
            else:
                writer.add_message(channels[record.channel_id], record.log_time, record.data, record.publish_time,
                                   record.sequence)
                topics[record.channel_id].add(record.log_time)
                kept += 1
        writer.finish()
    cut_size = path.stat().st_size
    original = path.with_suffix('.mcap.cut')
    path.replace(original)
    staged.replace(path)
    write_metadata(bag, path.name, list(topics.values()))
    return Recovery(path, kept, cut_size, original)


def recover_recording(path: Path) -> list[Recovery]:
    """Recover every cut part of a recording nobody writes any more (a bag, or a folder of parts)."""
    return [recovery for part in recording_parts(path) if (recovery := recover_cut_bag(part)) is not None]


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 1:
        print('usage: python -m hexa_bench.recording.bag_recovery BAG_FOLDER', file=sys.stderr)
        return 2
    parts = recording_parts(Path(args[0]))
    if not parts:
        print(f'bag_recovery: no bag (metadata.yaml) in {args[0]}', file=sys.stderr)
        return 2
    status = 0
    for part in parts:
        try:
            recovery = recover_cut_bag(part)
        except (OSError, ValueError) as error:  # no .mcap, not an MCAP file, unreadable
            print(f'bag_recovery: {error}', file=sys.stderr)
            status = 1
            continue
        print(f'{part}: whole, nothing to do' if recovery is None else
              f'{recovery.path}: recovered {recovery.messages} whole messages of a file cut at '
              f'{recovery.cut_size} bytes (kept as {recovery.kept.name})')
    return status


if __name__ == '__main__':
    sys.exit(main())
