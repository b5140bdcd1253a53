"""One vehicle's ROS side in the dynamics process: its parameters, commands and state output.

The world node (`dynamics_node`) owns time; an endpoint lives on the node of its vehicle
(`/<ns>/hexa_dynamics`, or the world node itself for the single, un-namespaced vehicle),
declares that vehicle's parameters, adds the vehicle to the world, takes and judges its
commands (and tells the world of one it took), and publishes the vehicle's state when asked,
with the QoS of `hexa_common.ros.interface`. Its robot model and fixed frames are rebuilt
when its geometry changes, not when a rotor fails.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Sequence
from typing import Any

from geometry_msgs.msg import PoseStamped, Vector3Stamped
from nav_msgs.msg import Odometry
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.node import Node
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import String

from hexa_common.core.vehicle import VehicleParameters
from hexa_common.ros.cdr.joint_state import SerializedJointState, serialized_command
from hexa_common.ros.cdr.layout import serialized_stamp_ns
from hexa_common.ros.conversions import time_from_ns
from hexa_common.ros.interface import COMMAND, ROBOT_DESCRIPTION, STATE_TOPICS, TRUTH_TOPICS, WIND
from hexa_common.ros.ros_parameters import DataclassParameters
from hexa_common.ros.throttled_log import ThrottledWarnings
from hexa_dynamics.description.frame_tree import PropellerAngles, frame_tree
from hexa_dynamics.description.urdf import robot_description
from hexa_dynamics.physics.simulation import COUNTER_NAMES, CommandRefusal, Simulator
from hexa_dynamics.physics.vehicle_setup import VehicleSetup
from hexa_dynamics.physics.world import World
from hexa_dynamics.physics.world_parameters import WorldParameters
from hexa_dynamics.ros.state_messages import StateMessages
from hexa_dynamics.ros.transforms import VehicleTransforms


class VehicleEndpoint:
    """The parameters, subscription and publishers of one simulated vehicle."""

    def __init__(self, node: Node, world: World, lock: threading.Lock, on_accepted: Callable[[], None],
                 on_geometry: Callable[[], None]) -> None:
        """on_accepted: the world's, called under `lock` when a command was taken; on_geometry: called
        (under `lock`) when the vehicle's fixed frames changed."""
        self.node = node
        self.namespace = node.get_namespace()
        self._lock, self._on_accepted, self._on_geometry = lock, on_accepted, on_geometry
        self.warnings = ThrottledWarnings(node.get_logger())
        self._wind_pub = None  # made once the world models the air
        self._wind_msg = Vector3Stamped()
        self._parameters = DataclassParameters(node, (VehicleParameters, VehicleSetup), self._reconfigure,
                                               check=self._check_change)
        vehicle, setup = self._parameters.values
        self.sim: Simulator = world.add(self.namespace, vehicle, setup)
        self.transforms = self._transforms()
        self.messages = StateMessages(self.sim.frames, vehicle.rotor_names, self.transforms.tree.imu.child)
        self.command_layout = SerializedJointState(vehicle.rotor_names, vehicle.rotor_count)  # the controller's
        self._description_pub = node.create_publisher(String, ROBOT_DESCRIPTION.name, ROBOT_DESCRIPTION.qos)
        self._publish_description()
        # A RELIABLE, VOLATILE publisher matches any volatile subscriber, so the default QoS-event
        # handlers would only add waitables that every executor iteration has to scan.
        quiet = PublisherEventCallbacks(use_default_callbacks=False)
        # In the order of StateMessages.data; odometry first: send_odometry and send_others split the list there.
        self._publishers = [node.create_publisher(kind, topic.name, topic.qos, event_callbacks=quiet)
                            for kind, topic in zip((Odometry, PoseStamped, Imu, JointState), STATE_TOPICS, strict=True)]
        # The exact state, always (INTERFACE.md, as RotorS's ground_truth/*): the odom, pose and imu bytes
        # themselves unless the world measures; sent only to whoever subscribes.
        self._truth_pubs = [node.create_publisher(kind, topic.name, topic.qos, event_callbacks=quiet)
                            for kind, topic in zip((Odometry, PoseStamped, Imu), TRUTH_TOPICS, strict=True)]
        # Relative, unless it follows another vehicle's (an Euler shadow).
        command = COMMAND.under(setup.command_source) if setup.command_source else COMMAND.name
        self.command_topic = node.resolve_topic_name(command)
        # Any publisher matches a BEST_EFFORT, VOLATILE subscription: QoS events cannot fire.
        # Serialised (raw): the world reads the stamp first and deserialises only a command it may take.
        node.create_subscription(JointState, command, self._on_command, COMMAND.reader_qos,
                                 event_callbacks=SubscriptionEventCallbacks(use_default_callbacks=False), raw=True)

    def _on_command(self, data: bytes) -> None:
        decoded: list[list[float]] = []

        def decode() -> tuple[list[str], list[float]]:
            names, speeds = serialized_command(data, self.command_layout)
            decoded.append(speeds)
            return names, speeds

        with self._lock:
            verdict = self.sim.submit_decoded(serialized_stamp_ns(data), decode)
            if verdict.accepted:
                self._on_accepted()
        if not verdict.accepted and verdict.rejection is not CommandRefusal.DUPLICATE_STAMP:
            # Duplicates are routine: a client answering republished states sends them.
            self.warnings.warning(verdict.rejection.value, f'command rejected ({verdict.rejection.value}): '
                                  f'{verdict.detail}')
        elif verdict.clamped:
            self.warnings.warning('clamped', f'command speeds clamped to '
                                  f'[0, {self.sim.vehicle.max_rotor_speed:g}] rad/s: {decoded[0]}')

    def fill(self) -> None:
        """Write the current state (and, while the world measures, its measurement) into the messages; counts
        it as one more state published."""
        sim = self.sim
        wind = sim.air.wind if sim.air is not None else None
        measured = None if sim.sensors is None else (
            sim.sensors.measure(sim.step_index, sim.model, sim.state, wind), sim.sensors)
        self.messages.fill(sim.model, sim.state, sim.time_ns, wind, measured)
        self.transforms.advance(self.sim.state.rotor_speeds, self.sim.time_ns)
        self.sim.counters['states_published'] += 1

    def _transforms(self, spin: PropellerAngles | None = None) -> VehicleTransforms:
        sim = self.sim
        return VehicleTransforms(frame_tree(sim.vehicle, sim.frames, sim.setup.frame_prefix), sim.frames, spin)

    def _publish_description(self) -> None:
        name = self.namespace.strip('/') or 'hexacopter'
        self._description_pub.publish(String(data=robot_description(self.sim.vehicle, self.transforms.tree, name)))

    def send_odometry(self) -> None:
        """Publish the odometry, which a controller answers: the world sends every vehicle's first."""
        self._send(self._publishers[:1], self.messages.data[:1])

    def send_others(self) -> None:
        """Publish the pose, IMU and rotor speeds, which only recorders and tools read, the truth
        (`ground_truth/*`), and the wind felt while the world models the air (its publisher made then)."""
        self._send(self._publishers[1:], self.messages.data[1:])
        self._send(self._truth_pubs, self.messages.truth)
        air = self.sim.air
        if air is not None:
            if self._wind_pub is None:
                self._wind_pub = self.node.create_publisher(Vector3Stamped, WIND.name, WIND.qos)
            frames = self.sim.frames
            x, y, z = frames.position_from_core(air.wind)  # a world vector: the odometry frame's axes
            self._wind_msg.header.stamp = time_from_ns(self.messages.stamp_ns)
            self._wind_msg.header.frame_id = frames.world_frame
            self._wind_msg.vector.x, self._wind_msg.vector.y, self._wind_msg.vector.z = x, y, z
            self._wind_pub.publish(self._wind_msg)

    @staticmethod
    def _send(publishers: Sequence[Any], data: Sequence[bytes]) -> None:
        for publisher, message in zip(publishers, data):
            if publisher.get_subscription_count():  # handing DDS one that nobody subscribes to is wasted time
                publisher.publish(message)

    def log_started(self, settings: WorldParameters) -> None:
        """One line on what this vehicle is and how the world flies it."""
        sim = self.sim
        mode = 'lockstep' if settings.lockstep else f'free-running x{settings.real_time_factor:g}'
        self.node.get_logger().info(
            f'{sim.setup.attitude_representation} model, {sim.vehicle.rotor_count} rotors, '
            f'{settings.physics_rate:g} Hz physics, {settings.publish_rate:g} Hz publish, {mode}, '
            f'frames {sim.frames.world_frame} -> {sim.frames.body_frame}, commands from {self.command_topic}')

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
        sim = getattr(self, 'sim', None)  # None while the node still declares its parameters (rclpy checks those too)
        if sim is not None:
            Simulator.check(values[0], sim.world, sim.vehicle.rotor_count)

    def _reconfigure(self, values: tuple) -> None:
        vehicle, setup = values
        with self._lock:
            sim = self.sim
            before = (sim.vehicle.healthy(), sim.setup.frame_prefix, sim.setup.frame_convention)
            sim.reconfigure(vehicle, setup)
            if (vehicle.healthy(), setup.frame_prefix, setup.frame_convention) != before:
                # The arms, the rotors or the frames changed (a fault changes none): the robot model,
                # the hubs and the command layout follow.
                self.transforms = self._transforms(self.transforms.spin)
                self.command_layout = SerializedJointState(vehicle.rotor_names, vehicle.rotor_count)
                self._publish_description()
                self._on_geometry()
        self.node.get_logger().info('parameters updated')
