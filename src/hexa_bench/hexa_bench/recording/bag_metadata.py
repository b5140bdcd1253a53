"""metadata.yaml of a rosbag2 bag (version 9, MCAP storage), and what it says of each topic.

The recorder rewrites it at every checkpoint and at the close, `bag_recovery` after it has made
a cut file whole; both describe each topic with a `TopicRecord`.
"""

from __future__ import annotations

import textwrap
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import yaml
from rosbags.interfaces import Qos
from rosbags.rosbag2.metadata import dump_qos_v9
from rosbags.typesys import Stores, get_typestore

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
# libyaml's emitter when PyYAML has it: metadata.yaml is rewritten four times a second, and the pure-Python
# one spent a sixth of the bench's CPU on it with 4 vehicles.
_YAML_DUMPER = getattr(yaml, 'CSafeDumper', yaml.SafeDumper)
BAG_VERSION = 9
LIBRARY = 'hexa_bench'  # the MCAP header's library field
QOS_KEY = 'offered_qos_profiles'  # the MCAP channel metadata key rosbag2 keeps the offered QoS under
TOPICS_KEY = 'topics_with_message_count'
_ITEM_INDENT = '  '  # where PyYAML puts a list's items under rosbag2_bagfile_information: the key's own column


@dataclass
class TopicRecord:
    """One topic of a bag part: its type, offered QoS and the messages stored so far."""

    name: str
    message_type: str  # 'nav_msgs/msg/Odometry'
    type_hash: str  # RIHS01, as rosbag2 stores it
    offered_qos: list  # dump_qos_v9 form
    count: int = 0
    first_ns: int = 0  # receive time of the earliest message, ns
    last_ns: int = 0
    _fixed_yaml: str = field(default='', repr=False, compare=False)  # entry_yaml's unchanging part, once dumped

    def add(self, receive_time_ns: int) -> None:
        if self.count == 0:
            self.first_ns = self.last_ns = receive_time_ns
        self.first_ns, self.last_ns = min(self.first_ns, receive_time_ns), max(self.last_ns, receive_time_ns)
        self.count += 1

    def entry(self) -> dict:
        """This topic's item of metadata.yaml's topics_with_message_count."""
        return {'topic_metadata': {'name': self.name, 'type': self.message_type, 'serialization_format': 'cdr',
                                   'offered_qos_profiles': self.offered_qos, 'type_description_hash': self.type_hash},
                'message_count': self.count}

    def entry_yaml(self) -> str:
        """`entry()` as metadata.yaml holds it, under the bag's information. Only the count changes between
        two checkpoints, so the rest is dumped once: with 16 vehicles' 98 topics, dumping every item again took
        about 12 ms a checkpoint, four times a second."""
        if not self._fixed_yaml:
            fixed = {'topic_metadata': self.entry()['topic_metadata']}
            self._fixed_yaml = textwrap.indent(yaml.dump([fixed], Dumper=_YAML_DUMPER, default_flow_style=False,
                                                         sort_keys=False), _ITEM_INDENT)
        return f'{self._fixed_yaml}{_ITEM_INDENT}  message_count: {self.count}\n'

    def channel_metadata(self) -> dict[str, str]:
        """The MCAP channel's metadata, as rosbag2's MCAP storage writes it."""
        return {QOS_KEY: yaml.dump(self.offered_qos, Dumper=_YAML_DUMPER, default_flow_style=False).strip()}


def new_topic(name: str, message_type: str, offered_qos: Sequence[Qos]) -> TopicRecord:
    return TopicRecord(name, message_type, TYPESTORE.hash_rihs01(message_type), dump_qos_v9(list(offered_qos)))


def topic_from_channel(name: str, message_type: str, metadata: dict[str, str]) -> TopicRecord:
    """The record of a topic read back from an MCAP channel (its QoS as the channel stored it)."""
    offered = yaml.safe_load(metadata.get(QOS_KEY, '[]')) or []
    return TopicRecord(name, message_type, TYPESTORE.hash_rihs01(message_type), offered)


def write_metadata(bag: Path, file_name: str, topics: Sequence[TopicRecord]) -> None:
    """Write bag/metadata.yaml for one MCAP file of these topics, atomically (a reader sees the old or the new)."""
    staged = bag / 'metadata.yaml.tmp'
    staged.write_text(metadata_text(file_name, topics), 'utf8')
    staged.replace(bag / 'metadata.yaml')


def metadata_information(file_name: str, topics: Sequence[TopicRecord]) -> dict:
    """What metadata.yaml says of one MCAP file of these topics, as rosbag2 (bag version 9) writes it."""
    stored = [t for t in topics if t.count]
    count = sum(t.count for t in topics)
    start = min((t.first_ns for t in stored), default=0)
    duration = max((t.last_ns for t in stored), default=0) - start
    return {
        'version': BAG_VERSION,
        'storage_identifier': 'mcap',
        'relative_file_paths': [file_name],
        'duration': {'nanoseconds': duration},
        'starting_time': {'nanoseconds_since_epoch': start},
        'message_count': count,
        TOPICS_KEY: [t.entry() for t in topics],
        'compression_format': '',
        'compression_mode': '',
        'files': [{'path': file_name, 'starting_time': {'nanoseconds_since_epoch': start},
                   'duration': {'nanoseconds': duration}, 'message_count': count}],
        'custom_data': None,
        'ros_distro': 'jazzy',
    }


def metadata_text(file_name: str, topics: Sequence[TopicRecord]) -> str:
    """metadata.yaml's text: `metadata_information` dumped, its topics from their `entry_yaml`."""
    information = {**metadata_information(file_name, topics), TOPICS_KEY: []}  # the topics written in below
    text = yaml.dump({'rosbag2_bagfile_information': information}, Dumper=_YAML_DUMPER, default_flow_style=False,
                     sort_keys=False)
    if not topics:
        return text
    empty = f'\n{_ITEM_INDENT}{TOPICS_KEY}: []\n'
    head, tail = text.split(empty)
    return ''.join([head, f'\n{_ITEM_INDENT}{TOPICS_KEY}:\n', *(t.entry_yaml() for t in topics), tail])


def recording_parts(path: Path) -> list[Path]:
    """The bag folders of a recording, in order: itself, or its part_NNNN folders."""
    if (path / 'metadata.yaml').exists():
        return [path]
    return sorted(p for p in path.glob('part_*') if (p / 'metadata.yaml').exists())
