"""The suite's ROS interface in one place: every topic's name, message type and QoS.

Every node, the bench, bring-up and the docs read them here (INTERFACE.md is the outside
contract these implement). A vehicle's topics are relative, so that its namespace places them
(`ODOM.under('/hexa1')` is '/hexa1/odom'); the world's are absolute.

QoS, by side:
- State topics (odom, pose, imu, motor_speed, and /clock) are RELIABLE, KEEP_LAST 10,
  VOLATILE: reliable and best-effort subscribers both connect, and a subscriber that falls
  ten periods behind loses states, never slows the loop.
- The command is published RELIABLE, KEEP_LAST 1000 by the suite's controller, and taken
  by the world BEST_EFFORT, KEEP_LAST 1000, so that reliable and best-effort publishers
  (a user's controller, `ros2 topic pub`) both connect; in lockstep a command lost on the way
  is recovered by the republish of the state it answers.
- Setpoints are RELIABLE, KEEP_LAST 1000: a script of setpoints is queued whole; so are
  `command/pose` (RotorS's name for the same PoseStamped) and `command/trajectory`
  (trajectory_msgs/MultiDOFJointTrajectory, one message a whole trajectory).
- /tf is RELIABLE, KEEP_LAST 100; /tf_static and robot_description are latched (RELIABLE,
  TRANSIENT_LOCAL, depth 1), as robot_state_publisher offers them.
- A lockstep recorder says how far it holds every state on `<its node>/recorded`
  (std_msgs/Header, its stamp): RELIABLE, TRANSIENT_LOCAL, depth 1, so a world that matches
  late gets the newest word at once.
- The bench subscribes RELIABLE, KEEP_LAST 1000 to what it records.
"""

from __future__ import annotations

from dataclasses import dataclass

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

STATE_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST)
COMMAND_PUBLISHER_QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
COMMAND_SUBSCRIPTION_QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.BEST_EFFORT,
                                      history=HistoryPolicy.KEEP_LAST)
SETPOINT_QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
TF_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
LATCHED_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
RECORDED_QOS = LATCHED_QOS
RECORD_QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
DIAGNOSTICS_QOS = 10  # rclpy's default depth, as every ROS diagnostics publisher


@dataclass(frozen=True)
class Topic:
    """One topic of the interface: its name (relative: under a vehicle's namespace), type and QoS."""

    name: str
    type_name: str  # the ROS type, as rosbag2 and the bag's schema name it
    qos: QoSProfile | int  # what the suite's publisher of it offers
    subscription_qos: QoSProfile | None = None  # what the suite's own subscriber asks, when it asks less

    @property
    def reader_qos(self) -> QoSProfile | int:
        """The QoS the suite's nodes subscribe with (the command: any publisher matches it)."""
        return self.qos if self.subscription_qos is None else self.subscription_qos

    def under(self, namespace: str) -> str:
        """The absolute topic of a vehicle's relative one ('/' is the un-namespaced vehicle)."""
        return self.name if self.name.startswith('/') else topic_in(namespace, self.name)


def topic_in(namespace: str, name: str) -> str:
    """The absolute topic of a relative name under namespace ('/' is the un-namespaced vehicle)."""
    return f'{namespace.rstrip("/")}/{name}'


ODOM = Topic('odom', 'nav_msgs/msg/Odometry', STATE_QOS)
POSE = Topic('pose', 'geometry_msgs/msg/PoseStamped', STATE_QOS)
IMU = Topic('imu', 'sensor_msgs/msg/Imu', STATE_QOS)
MOTOR_SPEED = Topic('motor_speed', 'sensor_msgs/msg/JointState', STATE_QOS)
COMMAND = Topic('command/motor_speed', 'sensor_msgs/msg/JointState', COMMAND_PUBLISHER_QOS, COMMAND_SUBSCRIPTION_QOS)
SETPOINT = Topic('setpoint', 'geometry_msgs/msg/PoseStamped', SETPOINT_QOS)
COMMAND_POSE = Topic('command/pose', 'geometry_msgs/msg/PoseStamped', SETPOINT_QOS)  # as RotorS names it
COMMAND_TRAJECTORY = Topic('command/trajectory', 'trajectory_msgs/msg/MultiDOFJointTrajectory', SETPOINT_QOS)
ROBOT_DESCRIPTION = Topic('robot_description', 'std_msgs/msg/String', LATCHED_QOS)
CLOCK = Topic('/clock', 'rosgraph_msgs/msg/Clock', STATE_QOS)
TF = Topic('/tf', 'tf2_msgs/msg/TFMessage', TF_QOS)
TF_STATIC = Topic('/tf_static', 'tf2_msgs/msg/TFMessage', LATCHED_QOS)
DIAGNOSTICS = Topic('/diagnostics', 'diagnostic_msgs/msg/DiagnosticArray', DIAGNOSTICS_QOS)
RECORDED = Topic('<recorder>/recorded', 'std_msgs/msg/Header', RECORDED_QOS)  # recorded_topic() names it
WIND = Topic('wind', 'geometry_msgs/msg/Vector3Stamped', STATE_QOS)  # only while the world models the air
# The exact state, always: the same as odom, pose and imu unless the world measures (`sensors`).
GROUND_TRUTH_ODOM = Topic('ground_truth/odom', 'nav_msgs/msg/Odometry', STATE_QOS)
GROUND_TRUTH_POSE = Topic('ground_truth/pose', 'geometry_msgs/msg/PoseStamped', STATE_QOS)
GROUND_TRUTH_IMU = Topic('ground_truth/imu', 'sensor_msgs/msg/Imu', STATE_QOS)
TRUTH_TOPICS = (GROUND_TRUTH_ODOM, GROUND_TRUTH_POSE, GROUND_TRUTH_IMU)  # in the order of StateMessages.truth
TOPICS = (ODOM, POSE, IMU, MOTOR_SPEED, COMMAND, SETPOINT, COMMAND_POSE, COMMAND_TRAJECTORY, ROBOT_DESCRIPTION, CLOCK,
          TF, TF_STATIC, DIAGNOSTICS, RECORDED, WIND, GROUND_TRUTH_ODOM, GROUND_TRUTH_POSE, GROUND_TRUTH_IMU)

# What a vehicle of the world publishes each period, in the order the world packs them.
STATE_TOPICS = (ODOM, POSE, IMU, MOTOR_SPEED)


def recorded_topic(recorder: str) -> str:
    """Where the recorder node `recorder` (a fully qualified name, e.g. '/hexa_bench') says what it holds."""
    return f'{recorder.rstrip("/")}/recorded'
