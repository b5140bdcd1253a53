"""The QoS of the dynamics process's topics, and the recorders' word, shared by every node that matches them.

State topics are RELIABLE, KEEP_LAST 10, VOLATILE: reliable and best-effort subscribers both
connect, and a subscriber that falls ten periods behind loses states, never slows the loop.
The command subscription is BEST_EFFORT, KEEP_LAST 1000, so reliable and best-effort
publishers both connect; a command lost on the way is recovered by the lockstep republish.
A lockstep recorder says how far it holds every state on `<its node>/recorded`
(std_msgs/Header, its stamp): RELIABLE, TRANSIENT_LOCAL, depth 1, so a world that matches
late gets the newest word at once.
"""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

STATE_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST)
COMMAND_QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.BEST_EFFORT, history=HistoryPolicy.KEEP_LAST)
RECORDED_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


def recorded_topic(recorder: str) -> str:
    """Where the recorder node `recorder` (a fully qualified name, e.g. '/hexa_bench') says what it holds."""
    return f'{recorder.rstrip("/")}/recorded'
