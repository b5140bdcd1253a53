"""What the bench records of each vehicle, and how its /diagnostics say how much it holds.

The names, types and QoS are the interface's (`hexa_common.ros.interface`); no message
classes here: the bring-up and the flight summary read these without starting a node.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from hexa_common.ros.diagnostics import diagnostic_values
from hexa_common.ros.interface import (
    COMMAND,
    COMMAND_TRAJECTORY,
    GROUND_TRUTH_ODOM,
    ODOM,
    STATE_TOPICS,
    TRUTH_TOPICS,
    WIND,
    Topic,
)

COMMAND_TOPIC = COMMAND.name
# (topic relative to the vehicle's namespace, message type) of everything recorded per vehicle; the wind
# exists only while the world models the air, and the world does not wait for it (not a state topic), nor
# for the reference a trajectory scenario sends before t = 0 (`command/trajectory`), nor for the truth
# while the world measures (`ground_truth/*`, one per state, in the writers' history as the states are).
VEHICLE_TOPICS = tuple((topic.name, topic.type_name)
                       for topic in (*STATE_TOPICS, COMMAND, WIND, COMMAND_TRAJECTORY, *TRUTH_TOPICS))
TRUTH_TOPIC_NAMES = tuple(topic.name for topic in TRUTH_TOPICS)


def flown_odometry(measured: bool) -> Topic:
    """The odometry a flight is judged by: the truth, which is `odom` itself unless the world measures."""
    return GROUND_TRUTH_ODOM if measured else ODOM
STATE_TOPIC_NAMES = tuple(topic.name for topic in STATE_TOPICS)
COUNT_PREFIX = 'messages '  # the bench's status value 'messages <topic>': messages it holds of that topic
PUBLISHERS_PREFIX = 'publishers '  # 'publishers <command topic>': publishers matched to the bench's subscription


def recorded_counts(values: dict[str, str]) -> dict[str, int]:
    """Messages recorded by topic, from the values of one bench status."""
    return {k[len(COUNT_PREFIX):]: int(v) for k, v in values.items() if k.startswith(COUNT_PREFIX)}


def matched_publishers(values: dict[str, str]) -> dict[str, int]:
    """Publishers matched to the bench's command subscriptions, by topic, from the values of one bench status."""
    return {k[len(PUBLISHERS_PREFIX):]: int(v) for k, v in values.items() if k.startswith(PUBLISHERS_PREFIX)}


def bench_counts(diagnostics: Sequence[Any]) -> dict[str, int]:
    """Messages the bench has recorded, by topic, from its newest status in a /diagnostics list."""
    for msg in reversed(diagnostics):
        values = diagnostic_values(msg, 'hexa_bench')
        if values:
            return recorded_counts(values)
    return {}
