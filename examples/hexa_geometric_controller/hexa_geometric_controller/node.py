"""The `geometric_controller` node: the suite's lockstep contract, kept with rclpy and nothing of the suite.

    ros2 run hexa_geometric_controller geometric_controller --ros-args -r __ns:=/hexa1 \
        -p use_sim_time:=true --params-file firefly.yaml --params-file firefly_lee.yaml

Reads `odom` and `setpoint`, answers every odometry message with one `command/motor_speed`
stamped with that odometry's stamp (the contract in the suite's docs/dynamics_node.md), and
flies the newest setpoint whose stamp has come. Before its first setpoint it commands the
rotors still. The vehicle figures are the suite's vehicle-file parameters (declared here with
the Firefly's values); other keys of that file are left alone.
"""

from __future__ import annotations

import bisect
import sys

import numpy as np
import rclpy
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

from hexa_geometric_controller.se3 import Gains, GeometricController, Vehicle, rotation_from_quaternion

FIREFLY = {
    'mass': 1.5, 'inertia': [0.0347563, 0.0458929, 0.0977], 'arm_length': 0.215,
    'rotor_angles': [0.5235987755982988, 1.5707963267948966, 2.6179938779914944, 3.6651914291880923,
                     4.71238898038469, 5.759586531581287],
    'rotor_directions': [1, -1, 1, -1, 1, -1], 'thrust_coefficient': 8.54858e-06, 'moment_constant': 0.016,
    'max_rotor_speed': 838.0, 'gravity': 9.81,
}
GAINS = {'position_gain': [6.0, 6.0, 6.0], 'velocity_gain': [4.7, 4.7, 4.7], 'attitude_gain': [3.0, 3.0, 0.035],
         'angular_rate_gain': [0.52, 0.52, 0.025]}


def _nanoseconds(stamp) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec


class GeometricControllerNode(Node):
    def __init__(self) -> None:
        super().__init__('geometric_controller')
        values = {name: self.declare_parameter(name, default).value for name, default in {**FIREFLY, **GAINS}.items()}
        vehicle = Vehicle(**{name: tuple(v) if isinstance(v, (list, tuple)) else float(v)
                             for name, v in values.items() if name in FIREFLY})
        gains = Gains(tuple(values['position_gain']), tuple(values['velocity_gain']), tuple(values['attitude_gain']),
                      tuple(values['angular_rate_gain']))
        self._controller = GeometricController(vehicle, gains)
        self._rotors = len(vehicle.rotor_angles)
        self._stamps: list[int] = []  # setpoint stamps, sorted
        self._targets: list[tuple[np.ndarray, float]] = []  # (position, yaw), in the same order
        self._command = self.create_publisher(JointState, 'command/motor_speed', 10)
        self.create_subscription(Odometry, 'odom', self._on_odometry, 10)
        queue = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        self.create_subscription(PoseStamped, 'setpoint', self._on_setpoint, queue)
        self.get_logger().info(f'geometric SE(3) control of {self._rotors} rotors')

    def _on_setpoint(self, msg: PoseStamped) -> None:
        p, q = msg.pose.position, msg.pose.orientation
        yaw = float(np.arctan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z)))
        stamp = _nanoseconds(msg.header.stamp)
        index = bisect.bisect_right(self._stamps, stamp)
        self._stamps.insert(index, stamp)
        self._targets.insert(index, (np.array([p.x, p.y, p.z]), yaw))

    def _on_odometry(self, msg: Odometry) -> None:
        command = JointState()
        command.header.stamp = msg.header.stamp  # the contract: the stamp of the state it answers
        index = bisect.bisect_right(self._stamps, _nanoseconds(msg.header.stamp)) - 1
        if index < 0:
            command.velocity = [0.0] * self._rotors  # no target yet: rotors still
        else:
            pose, twist = msg.pose.pose, msg.twist.twist
            rotation = rotation_from_quaternion(pose.orientation.x, pose.orientation.y, pose.orientation.z,
                                                pose.orientation.w)
            position = np.array([pose.position.x, pose.position.y, pose.position.z])
            velocity = rotation @ np.array([twist.linear.x, twist.linear.y, twist.linear.z])  # body -> world
            body_rate = np.array([twist.angular.x, twist.angular.y, twist.angular.z])
            target, yaw = self._targets[index]
            command.velocity = self._controller.rotor_speeds(position, velocity, rotation, body_rate, target=target,
                                                             yaw=yaw).tolist()
        self._command.publish(command)


def main(args: list[str] | None = None) -> int:
    rclpy.init(args=args)
    node = None
    try:
        node = GeometricControllerNode()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
