"""The `hexa_bench` node: records live flights of several vehicles into one rosbag2 bag.

For each vehicle namespace in `vehicles` it records `odom`, `pose`, `imu`, `motor_speed`
and `command/motor_speed` (and, when sent, `wind` and the reference on
`command/trajectory`), plus `/clock` and `/tf` (and, latched, `/tf_static` and each
vehicle's `robot_description`), as received (serialised, with receive times) into
an MCAP bag under `output_dir`. It also keeps every vehicle's poses, and when it stops it
writes `poses.csv`, and `divergence.csv` with `divergence.png` (not when the process that started it
is gone, SIGHUP: it must follow that one at once): how far each vehicle
drifted from the first one, matched by stamp. The usual pairing is the quaternion vehicle
and an Euler-model shadow fed the same commands (see docs/bench_node.md).

Recording runs while the `recording` parameter is true; the `~/start_recording` and
`~/stop_recording` services (std_srvs/Trigger) set it too. SIGINT or SIGTERM close the bag
cleanly; a SIGKILL leaves a bag cut short that `read_recording` reads as it is and
`bag_recovery` makes whole, holding all but the bench's last write (see `recorder`). With `bag_split_seconds` > 0 the
bag is written in parts of that length.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped, Vector3Stamped
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.subscription import Subscription
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Header, String
from std_srvs.srv import Trigger
from tf2_msgs.msg import TFMessage
from trajectory_msgs.msg import MultiDOFJointTrajectory

from hexa_bench.conversions import pose_sample
from hexa_bench.folders import ensure_writable
from hexa_bench.recording.divergence import PoseSample, write_divergence, write_poses
from hexa_bench.recording.ledger import RecordLedger
from hexa_bench.recording.parameters import BenchParameters
from hexa_bench.recording.recorded_topics import (
    COMMAND_TOPIC,
    COUNT_PREFIX,
    PUBLISHERS_PREFIX,
    STATE_TOPIC_NAMES,
    TRUTH_TOPIC_NAMES,
    VEHICLE_TOPICS,
)
from hexa_bench.recording.recorder import CHECKPOINT_PERIOD, BagRecorder
from hexa_common.ros.cdr.layout import serialized_stamp_ns
from hexa_common.ros.cdr.tf_message import serialized_tf_stamp_ns
from hexa_common.ros.conversions import time_from_ns
from hexa_common.ros.diagnostics import diagnostics_msg
from hexa_common.ros.interface import (
    CLOCK,
    DIAGNOSTICS,
    LATCHED_QOS,
    ODOM,
    RECORD_QOS,
    RECORDED_QOS,
    ROBOT_DESCRIPTION,
    TF,
    TF_STATIC,
    recorded_topic,
    topic_in,
)
from hexa_common.ros.node_main import SpinParameters, run
from hexa_common.ros.ros_parameters import DataclassParameters
from hexa_common.ros.stop_signals import PARENT_GONE, STOP

MESSAGE_CLASSES = {'nav_msgs/msg/Odometry': Odometry, 'geometry_msgs/msg/PoseStamped': PoseStamped,
                   'sensor_msgs/msg/Imu': Imu, 'sensor_msgs/msg/JointState': JointState,
                   'geometry_msgs/msg/Vector3Stamped': Vector3Stamped,
                   'trajectory_msgs/msg/MultiDOFJointTrajectory': MultiDOFJointTrajectory}
OUTPUTS = ('bag', 'poses.csv', 'divergence.csv', 'divergence.png')  # what a bench writes into its output_dir
FIRST_CLOCK_GRACE = 2.0  # s of wall time the first word waits for /clock to match (RecordLedger's clock_grace)
# Deep reliable queues: what the world does not wait for (commands) still has room.


class BenchNode(Node):
    """Records the suite's vehicles into a bag and compares their flights."""

    def __init__(self) -> None:
        super().__init__('hexa_bench')
        self._parameter_set = DataclassParameters(self, (BenchParameters, SpinParameters), self._reconfigure)
        parameters, _ = self._parameter_set.values
        self._settings: BenchParameters = parameters
        self._output = Path(parameters.output_dir)
        try:
            ensure_writable(self._output)
            earlier = [name for name in OUTPUTS if (self._output / name).exists()]
            if earlier:  # an earlier run's results: never written over
                raise FileExistsError(f'it holds {", ".join(earlier)} of an earlier run; choose a new folder')
            self._recorder = BagRecorder(self._output / 'bag', parameters.bag_split_seconds)
            self._recorder.open()  # the bag exists from the start, empty until a message comes
        except OSError as error:
            raise ValueError(f'output_dir {str(self._output)!r} cannot take a recording: {error}') from None
        self._poses: dict[str, list[PoseSample]] = {v: [] for v in parameters.vehicles}
        self._finished = False
        self._ledger = RecordLedger(
            [topic_in(v, name) for v in parameters.vehicles for name in STATE_TOPIC_NAMES],
            [CLOCK.name] * parameters.record_clock + [TF.name] * parameters.record_tf,
            [topic_in(v, COMMAND_TOPIC) for v in parameters.vehicles], clock_grace=FIRST_CLOCK_GRACE)
        self._recorded_pub = self.create_publisher(Header, recorded_topic(self.get_fully_qualified_name()),
                                                   RECORDED_QOS)
        self._recorded_msg = Header(frame_id=self.get_fully_qualified_name())
        self._say_recorded = False  # the word is due after this executor pass
        self._recorded_subscriptions: dict[str, Subscription] = {}  # the recorded topics with stamps, by name
        for vehicle in parameters.vehicles:
            for name, type_name in VEHICLE_TOPICS:
                if name in TRUTH_TOPIC_NAMES and not parameters.record_ground_truth:
                    continue  # the same bytes as odom, pose and imu unless the world measures
                topic = topic_in(vehicle, name)
                pose_of = vehicle if name == ODOM.name else None
                self._recorded_subscriptions[topic] = self.create_subscription(
                    MESSAGE_CLASSES[type_name], topic, self._recorder_callback(topic, type_name, pose_of),
                    RECORD_QOS, raw=True)
        if parameters.record_clock:
            self._recorded_subscriptions[CLOCK.name] = self.create_subscription(
                ClockMsg, CLOCK.name, self._recorder_callback(CLOCK.name, CLOCK.type_name), RECORD_QOS, raw=True)
        if parameters.record_tf:
            self._recorded_subscriptions[TF.name] = self.create_subscription(
                TFMessage, TF.name, self._recorder_callback(TF.name, TF.type_name, stamp_of=serialized_tf_stamp_ns),
                RECORD_QOS, raw=True)
            for topic, type_name, kind in [(TF_STATIC.name, TF_STATIC.type_name, TFMessage)] + [
                    (ROBOT_DESCRIPTION.under(v), ROBOT_DESCRIPTION.type_name, String) for v in parameters.vehicles]:
                self.create_subscription(kind, topic, self._latched_callback(topic, type_name), LATCHED_QOS, raw=True)
        self._command_topics = [topic_in(v, COMMAND_TOPIC) for v in parameters.vehicles]
        self._diagnostics_pub = self.create_publisher(DiagnosticArray, DIAGNOSTICS.name, DIAGNOSTICS.qos)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(0.5, self._publish_diagnostics, clock=steady)
        # Also while no message comes: the bag on disk never lags what was received by much more.
        self.create_timer(CHECKPOINT_PERIOD, self._recorder.checkpoint, clock=steady)
        self.create_service(Trigger, '~/start_recording', lambda _r, response: self._switch(True, response))
        self.create_service(Trigger, '~/stop_recording', lambda _r, response: self._switch(False, response))
        self.get_logger().info(f'recording {", ".join(parameters.vehicles)} into {self._output / "bag"}')

    def _latched_callback(self, topic: str, type_name: str) -> Callable[[bytes], None]:
        """Each message of a latched topic, as it comes: no stamps to order them by, none to wait for."""
        def on_message(data: bytes) -> None:
            if not self._finished and self._settings.recording:
                self._recorder.write(topic, type_name, data, self.get_clock().now().nanoseconds, latched=True)
        return on_message

    def _recorder_callback(self, topic: str, type_name: str, pose_of: str | None = None,
                           stamp_of: Callable[[bytes], int | None] = serialized_stamp_ns) -> Callable[[bytes], None]:
        def on_message(data: bytes) -> None:
            if self._finished:
                return
            stamp = stamp_of(data)
            if stamp is None:  # e.g. an empty TFMessage of some other node: nothing to place it by
                self.get_logger().warning(f'{topic}: a message without a stamp, not recorded',
                                          throttle_duration_sec=5.0)
                return
            if not self._ledger.accept(topic, stamp):
                # A republish: the world may not have heard the word, or (before the first) the word may wait
                # for /clock, whose grace ends between two messages.
                if self._ledger.recorded_ns < 0:
                    self._ledger.advance(self._matched)
                self._say_recorded = self._say_recorded or self._ledger.recorded_ns >= 0
                return
            if self._settings.recording:  # paused on purpose, nothing is kept, and the world is not held up
                self._recorder.write(topic, type_name, data, self.get_clock().now().nanoseconds)
                if pose_of is not None:
                    self._poses[pose_of].append(pose_sample(data))
            if self._ledger.advance(self._matched):  # only once the message is in the bag
                self._say_recorded = True
        return on_message

    def _matched(self, topic: str) -> bool:
        """Whether a publisher of the topic is matched to our subscription: from then on none of its
        messages is missed, so the ledger waits for them (the graph's count of publishers can
        know one before the subscription is matched to it)."""
        return self._recorded_subscriptions[topic].get_publisher_count() > 0

    def after_spin_once(self) -> None:
        """Say how far the bag holds every state, once per executor pass however many periods the pass
        recorded (`node_main.run` calls it): each word wakes the world, which needs only the newest."""
        if self._say_recorded:
            self._say_recorded = False
            self._recorded_msg.stamp = time_from_ns(self._ledger.recorded_ns)
            self._recorded_pub.publish(self._recorded_msg)

    def _switch(self, on: bool, response: Trigger.Response) -> Trigger.Response:
        result = self.set_parameters([Parameter('recording', value=on)])[0]
        response.success, response.message = result.successful, ('recording' if on else 'paused') \
            if result.successful else result.reason
        return response

    def _publish_diagnostics(self) -> None:
        # The word again, twice a second: a world that missed the last one (it once waited for ever, the
        # bench holding every state and the world withholding the republishes that would have woken it)
        # hears it now; a word it had changes nothing.
        self._say_recorded = self._say_recorded or self._ledger.recorded_ns >= 0
        values = {'recording': self._settings.recording, 'bag': str(self._output / 'bag'),
                  'recorded_stamp_ns': self._ledger.recorded_ns,
                  **{f'{COUNT_PREFIX}{topic}': count for topic, count in sorted(self._recorder.counts.items())},
                  **{f'repeats {topic}': count for topic, count in sorted(self._ledger.repeats.items()) if count},
                  # Bring-up starts the world only once the bench hears each vehicle's controller.
                  **{f'{PUBLISHERS_PREFIX}{topic}': self._recorded_subscriptions[topic].get_publisher_count()
                     for topic in self._command_topics}}
        self._diagnostics_pub.publish(diagnostics_msg(
            self.get_clock().now().nanoseconds, f'{self.get_name()}: recorder', self.get_namespace(),
            DiagnosticStatus.OK, 'recording' if self._settings.recording else 'paused', values=values))

    def _reconfigure(self, values: tuple) -> None:
        self._settings, _ = values
        self.get_logger().info('recording' if self._settings.recording else 'recording paused')

    def finish(self) -> None:
        """Close the bag and write the pose and divergence files (once)."""
        if self._finished:
            return
        self._finished = True
        self._recorder.close()
        if STOP.first == PARENT_GONE:  # nodes must follow a dead suite within 2 s, whatever the flight's length
            self.get_logger().warning('stopped by SIGHUP, the process that started this bench is gone: the bag '
                                      'is closed; poses.csv and divergence.csv/png are not written')
            return
        if not any(self._recorder.counts.get(ODOM.under(v), 0) for v in self._settings.vehicles):
            self.get_logger().warning(f'heard no odometry of {", ".join(self._settings.vehicles)}: the bag holds '
                                      f'{sum(self._recorder.counts.values())} messages and poses.csv no pose')
        write_poses(self._output / 'poses.csv', self._poses)
        write_divergence(self._output, self._poses, self._settings.vehicles, draw=self._settings.draw_divergence)

    def destroy_node(self) -> None:
        self.finish()
        super().destroy_node()


def main(args: list[str] | None = None) -> int:
    return run(BenchNode, 'hexa_bench', args)


if __name__ == '__main__':
    import sys

    sys.exit(main())
