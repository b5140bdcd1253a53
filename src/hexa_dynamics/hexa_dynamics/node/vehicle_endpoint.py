"""One vehicle's ROS side in the dynamics process: its parameters, command input and state output.

The world node (`dynamics_node`) owns time; an endpoint lives on the node of its vehicle
(`/<ns>/hexa_dynamics`, or the world node itself for the single, un-namespaced vehicle),
declares that vehicle's parameters, hands every command to the world and publishes the
vehicle's state when asked, with the QoS of `topics`.
"""

from __future__ import annotations

from collections.abc import Callable

from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.node import Node
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import String

from hexa_dynamics.description.frame_tree import PropellerAngles, frame_tree
from hexa_dynamics.description.urdf import robot_description
from hexa_dynamics.physics.params import VehicleParameters
from hexa_dynamics.physics.simulation import COUNTER_NAMES, Simulator, VehicleSetup
from hexa_dynamics.physics.world_parameters import WorldParameters
from hexa_dynamics.ros.conversions import StateMessages
from hexa_dynamics.ros.ros_parameters import DataclassParameters
from hexa_dynamics.ros.serialized_messages import SerializedJointState
from hexa_dynamics.ros.throttled_log import ThrottledWarnings
from hexa_dynamics.ros.topics import COMMAND_QOS, STATE_QOS
from hexa_dynamics.ros.transforms import LATCHED_QOS, VehicleTransforms


class VehicleEndpoint:
    """The parameters, subscription and publishers of one simulated vehicle."""

    def __init__(self, node: Node, world: WorldParameters, on_command: Callable[[VehicleEndpoint, bytes], None],
                 on_change: Callable[[VehicleEndpoint, tuple], None]) -> None:
        self.node = node
        self.namespace = node.get_namespace()
        self._on_change = on_change
        self.warnings = ThrottledWarnings(node.get_logger())
        self.sim: Simulator | None = None
        self._parameters = DataclassParameters(node, (VehicleParameters, VehicleSetup), self._reconfigure,
                                               check=self._check_change)
        vehicle, setup = self._parameters.values
        self.sim = Simulator(vehicle, setup, world)
        self.transforms = self._transforms()
        self.messages = StateMessages(self.sim.frames, vehicle.rotor_names, self.transforms.tree.imu.child)
        self.command_layout = SerializedJointState(vehicle.rotor_names, vehicle.rotor_count)  # the controller's
        self._description_pub = node.create_publisher(String, 'robot_description', LATCHED_QOS)
        self._publish_description()
        # A RELIABLE, VOLATILE publisher matches any volatile subscriber, so the default QoS-event
        # handlers would only add waitables that every executor iteration has to scan.
        quiet = {'qos_profile': STATE_QOS, 'event_callbacks': PublisherEventCallbacks(use_default_callbacks=False)}
        # In the order of StateMessages.data; odometry first: send_odometry and send_others split the list there.
        self._publishers = [node.create_publisher(kind, topic, **quiet) for kind, topic in (
            (Odometry, 'odom'), (PoseStamped, 'pose'), (Imu, 'imu'), (JointState, 'motor_speed'))]
        # Any publisher matches a BEST_EFFORT, VOLATILE subscription: QoS events cannot fire.
        self.command_topic = node.resolve_topic_name(setup.command_topic)
        # Serialised (raw): the world reads the stamp first and deserialises only a command it may take.
        node.create_subscription(JointState, setup.command_topic, lambda data: on_command(self, data), COMMAND_QOS,
                                 event_callbacks=SubscriptionEventCallbacks(use_default_callbacks=False), raw=True)

    def fill(self) -> None:
        """Write the current state into the messages; counts it as one more state published."""
        self.messages.fill(self.sim.model, self.sim.state, self.sim.time_ns)
        self.transforms.advance(self.sim.state.rotor_speeds, self.sim.time_ns)
        self.sim.counters['states_published'] += 1

    def describe(self) -> None:
        """After a change of the vehicle figures: rebuild the frames and publish the new robot model."""
        self.transforms = self._transforms(self.transforms.spin)
        self.command_layout = SerializedJointState(self.sim.vehicle.rotor_names, self.sim.vehicle.rotor_count)
        self._publish_description()

    def _transforms(self, spin: PropellerAngles | None = None) -> VehicleTransforms:
        sim = self.sim
        return VehicleTransforms(frame_tree(sim.vehicle, sim.frames, sim.setup.frame_prefix), sim.frames, spin)

    def _publish_description(self) -> None:
        name = self.namespace.strip('/') or 'hexacopter'
        self._description_pub.publish(String(data=robot_description(self.sim.vehicle, self.transforms.tree, name)))

    def send_odometry(self) -> None:
        """Publish the odometry, which a controller answers: the world sends every vehicle's first."""
        self._send(0, 1)

    def send_others(self) -> None:
        """Publish the pose, IMU and rotor speeds, which only recorders and tools read."""
        self._send(1, len(self._publishers))

    def _send(self, first: int, end: int) -> None:
        for publisher, data in zip(self._publishers[first:end], self.messages.data[first:end]):
            if publisher.get_subscription_count():  # handing DDS one that nobody subscribes to is wasted time
                publisher.publish(data)

    def status_values(self) -> dict[str, object]:
        """This vehicle's figures for /diagnostics."""
        sim = self.sim
        values: dict[str, object] = {
            'sim_time': f'{sim.time_ns / 1e9:.9f}',
            'physics_steps': sim.step_index,
            'attitude_representation': sim.setup.attitude_representation,
            'command_topic': self.command_topic,
            'failsafe_active': sim.failsafe_active,
            'on_ground': sim.state.on_ground,
            'halted_reason': sim.halted_reason,
            'active_faults': sim.vehicle.fault_text() or 'none',
        }
        for key in COUNTER_NAMES:
            values[key] = sim.counters[key]
        return values

    def _check_change(self, values: tuple) -> None:
        """Refuse a run-time change the simulator cannot take; at start-up `Simulator` checks for itself."""
        if self.sim is not None:
            Simulator.check(values[0], self.sim.world, self.sim.vehicle.rotor_count)

    def _reconfigure(self, values: tuple) -> None:
        self._on_change(self, values)
