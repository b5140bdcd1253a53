"""What a viewer layout names, checked against a recording: every topic, field and frame must be there.

For the suite's own layouts (`bringup.layouts`) and for yours: `missing(rviz_text,
foxglove_text, bag)` lists each topic the bag lacks, each plotted field its messages lack
and each frame that neither /tf nor /tf_static carries. Empty means the layouts open ready.
"""

from __future__ import annotations

import json
import re
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import yaml

from hexa_bench.recording.recorder import read_recording

_INDEX = re.compile(r'^(\w+)\[(\d+)\]$')


def _walk(node: Any, key: str = '') -> Iterator[tuple[str, Any]]:
    if isinstance(node, dict):
        for k, v in node.items():
            yield k, v
            yield from _walk(v, k)
    elif isinstance(node, list):
        for item in node:
            yield from _walk(item, key)


def rviz_names(text: str) -> tuple[set[str], set[str]]:
    """(topics, frames) an rviz2 config names."""
    topics, frames = set(), set()
    for key, value in _walk(yaml.safe_load(text)):
        if key in ('Topic', 'Description Topic') and isinstance(value, dict):
            topics.add(value['Value'])
        elif key in ('Fixed Frame', 'Reference Frame', 'Target Frame') and value != '<Fixed Frame>':
            frames.add(value)
    return topics, frames


def foxglove_names(text: str) -> tuple[set[str], set[str], set[str]]:
    """(topics, plotted message paths up to the first @function, frames) a Foxglove layout names."""
    topics, paths, frames = set(), set(), set()
    for key, value in _walk(json.loads(text)['configById']):
        if key == 'topics' and isinstance(value, dict):
            topics.update(value)
        elif key == 'topic':
            topics.add(value)
        elif key in ('followTf', 'frameId'):
            frames.add(value)
        elif key == 'paths':
            for path in value:
                field_path = path['value'].split('.@', 1)[0]
                paths.add(field_path)
                topics.add(field_path.split('.', 1)[0])
    return topics, paths, frames


def _resolves(message: Any, fields: list[str]) -> bool:
    for name in fields:
        indexed = _INDEX.match(name)
        attribute, index = (indexed.group(1), int(indexed.group(2))) if indexed else (name, None)
        message = getattr(message, attribute, None)
        if message is None:
            return False
        if index is not None:
            if index >= len(message):
                return False
            message = message[index]
    return True


def missing(rviz_text: str, foxglove_text: str, bag: Path) -> list[str]:
    """Everything the two layouts name that the recording does not hold."""
    rviz_topics, rviz_frames = rviz_names(rviz_text)
    fox_topics, paths, fox_frames = foxglove_names(foxglove_text)
    newest: dict[str, Any] = {}
    frames: set[str] = set()
    for topic, _, message in read_recording(bag):
        newest[topic] = message
        if topic in ('/tf', '/tf_static'):
            for transform in message.transforms:
                frames.update((transform.header.frame_id, transform.child_frame_id))
    problems = [f'topic {t} is not in the bag' for t in sorted(rviz_topics | fox_topics) if t not in newest]
    for path in sorted(paths):
        topic, _, rest = path.partition('.')
        if topic in newest and not _resolves(newest[topic], rest.split('.')):
            problems.append(f'{path}: no such field in {topic}')
    problems += [f'frame {f} is on neither /tf nor /tf_static' for f in sorted((rviz_frames | fox_frames) - frames)]
    return problems
