"""A probe in the lockstep loop: as the controller that answers states, or as a recorder the world waits for."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from hexa_bench.bringup.probe import RosProbe


class LockstepResponder:
    """Answers each odometry message with a rotor command stamped with its stamp.

    `command(odometry)` returns the rotor speeds; every message received is answered,
    republished duplicates included, as a simple controller would.
    """

    def __init__(self, probe: RosProbe, command: Callable[[Any], Sequence[float]], namespace: str = '') -> None:
        from nav_msgs.msg import Odometry
        from sensor_msgs.msg import JointState

        from hexa_common.ros.conversions import command_to_msg, ns_from_time
        from hexa_common.ros.interface import COMMAND, ODOM

        commands, states = (COMMAND.under(namespace), ODOM.under(namespace)) if namespace else (COMMAND.name, ODOM.name)
        self._publisher = probe.publisher(commands, JointState)
        self._to_msg, self._ns = command_to_msg, ns_from_time
        self._command = command
        self.states = probe.subscribe(states, Odometry, callback=self._answer)

    def _answer(self, odometry: Any) -> None:
        self._publisher.publish(self._to_msg(self._command(odometry), self._ns(odometry.header.stamp)))

    def stamps_ns(self) -> list[int]:
        return [self._ns(msg.header.stamp) for msg in self.states]


class LockstepRecorder:
    """Makes a probe a lockstep recorder: a world that names it waits until the probe holds each state.

    Start the dynamics node with `lockstep_recorders: [probe.node.get_fully_qualified_name()]`;
    `states` and `commands` then hold every state and every answer of the flight (repeats
    included, as received), however slowly the test process keeps up.
    """

    def __init__(self, probe: RosProbe, namespace: str = '') -> None:
        from nav_msgs.msg import Odometry
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Header

        from hexa_bench.recording.ledger import RecordLedger
        from hexa_common.ros.conversions import ns_from_time, time_from_ns
        from hexa_common.ros.interface import COMMAND, ODOM, RECORDED_QOS, recorded_topic

        state, command = (ODOM.under(namespace), COMMAND.under(namespace)) if namespace else (ODOM.name, COMMAND.name)
        self._ledger = RecordLedger([state], command_topics=[command])
        self._ns, self._time, self._node = ns_from_time, time_from_ns, probe.node
        self.hold_ns: int | None = None
        self._word = Header(frame_id=probe.node.get_fully_qualified_name())
        self._publisher = probe.node.create_publisher(Header, recorded_topic(self._word.frame_id), RECORDED_QOS)
        self.states = probe.subscribe(state, Odometry, qos=10_000, callback=lambda m: self._heard(state, m))
        self.commands = probe.subscribe(command, JointState, qos=10_000, callback=lambda m: self._heard(command, m))

    def hold(self, stamp_ns: int | None) -> None:
        """Keep the world at the state stamped stamp_ns (it waits for this recorder); None lets it go on."""
        self.hold_ns = stamp_ns
        self._say()

    @property
    def holding(self) -> bool:
        """Whether the world has reached the state it is held at (and waits there)."""
        return self.hold_ns is not None and any(self._ns(m.header.stamp) >= self.hold_ns for m in self.states[-1:])

    def _heard(self, topic: str, msg: Any) -> None:
        self._ledger.accept(topic, self._ns(msg.header.stamp))
        self._ledger.advance(lambda t: self._node.count_publishers(t) > 0)
        self._say()

    def _say(self) -> None:
        recorded = self._ledger.recorded_ns
        if recorded < 0:
            return
        if self.hold_ns is not None:
            recorded = min(recorded, self.hold_ns - 1)  # not yet the held state: the world waits at it
        self._word.stamp = self._time(recorded)
        self._publisher.publish(self._word)  # again on a repeat: the world may not have heard
