"""What the bench records of each vehicle, and how its /diagnostics say how much it holds.

No rclpy and no message classes here: the bring-up and the flight summary read these names
without starting a node.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from hexa_dynamics.ros.diagnostics import diagnostic_values

COMMAND_TOPIC = 'command/motor_speed'
# (topic relative to the vehicle's namespace, message type) of everything recorded per vehicle
VEHICLE_TOPICS = (
    ('odom', 'nav_msgs/msg/Odometry'),
    ('pose', 'geometry_msgs/msg/PoseStamped'),
    ('imu', 'sensor_msgs/msg/Imu'),
    ('motor_speed', 'sensor_msgs/msg/JointState'),
    (COMMAND_TOPIC, 'sensor_msgs/msg/JointState'),
)
STATE_TOPICS = tuple(name for name, _ in VEHICLE_TOPICS if name != COMMAND_TOPIC)
COUNT_PREFIX = 'messages '  # the bench's status value 'messages <topic>': messages it holds of that topic


def topic_in(namespace: str, name: str) -> str:
    """The absolute topic of a vehicle's relative one ('/' is the un-namespaced vehicle)."""
    return f'{namespace.rstrip("/")}/{name}'


def recorded_counts(values: dict[str, str]) -> dict[str, int]:
    """Messages recorded by topic, from the values of one bench status."""
    return {k[len(COUNT_PREFIX):]: int(v) for k, v in values.items() if k.startswith(COUNT_PREFIX)}


def bench_counts(diagnostics: Sequence[Any]) -> dict[str, int]:
    """Messages the bench has recorded, by topic, from its newest status in a /diagnostics list."""
    for msg in reversed(diagnostics):
        values = diagnostic_values(msg, 'hexa_bench')
        if values:
            return recorded_counts(values)
    return {}
