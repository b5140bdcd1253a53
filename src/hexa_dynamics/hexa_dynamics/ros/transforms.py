"""TF messages of the simulated vehicles: what moves on /tf, what is fixed on /tf_static.

On /tf, per vehicle and publish period: `odom -> base_link` (the odometry's pose, same
stamp) and each `rotor_<k> -> propeller_<k>` (the propeller's spin angle). On /tf_static:
each rotor hub and the IMU below the body, and with several vehicles `world -> <prefix>odom`
for each. Every vehicle's odom frame shares the world's origin (a vehicle's
`initial_position` is given in it), so that transform is the identity for an ENU vehicle and
the NED-to-ENU half turn for an NED one. Frames come from `description.frame_tree`;
quaternions leave the core through `conversions.quaternion_to_msg` (or `quaternion_xyzw`
into the serialised /tf message, `hexa_common.ros.cdr.tf_message`).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

from builtin_interfaces.msg import Time
from geometry_msgs.msg import TransformStamped
from rclpy.event_handler import PublisherEventCallbacks
from rclpy.node import Node
from tf2_msgs.msg import TFMessage

from hexa_common.core.frames import FrameConvention
from hexa_common.ros.cdr.tf_message import SerializedTFMessage
from hexa_common.ros.conversions import quaternion_to_msg, quaternion_xyzw
from hexa_common.ros.interface import TF, TF_STATIC
from hexa_dynamics.description.frame_tree import FixedFrame, FrameTree, PropellerAngles, rotation_about_z
from hexa_dynamics.ros.state_messages import StateMessages


def fixed_transform(frame: FixedFrame, stamp: Time | None = None) -> TransformStamped:
    """A TransformStamped of a fixed frame (stamped 0 unless given, as static broadcasters do)."""
    transform = TransformStamped()
    if stamp is not None:
        transform.header.stamp = stamp
    transform.header.frame_id = frame.parent
    transform.child_frame_id = frame.child
    transform.transform.translation.x, transform.transform.translation.y, transform.transform.translation.z = \
        frame.translation
    quaternion_to_msg(frame.rotation, transform.transform.rotation)
    return transform


def world_frame_transform(world_frame: str, frames: FrameConvention) -> TransformStamped:
    """world -> a vehicle's odometry frame: they share the origin; only an NED frame is turned."""
    return fixed_transform(FixedFrame(world_frame, frames.world_frame, (0.0, 0.0, 0.0), frames.world_in_enu))


class VehicleTransforms:
    """One vehicle's transforms: the fixed ones, and the moving ones packed each publish period."""

    def __init__(self, tree: FrameTree, frames: FrameConvention, spin: PropellerAngles | None = None) -> None:
        self.tree = tree
        self.frames = frames
        self.spin = spin if spin is not None else PropellerAngles(tree.spin_signs)  # kept across a reconfigure
        # The moving frames: the body in the odometry frame, then each propeller on its hub.
        self.moving = ((frames.world_frame, tree.body), *((p.parent, p.child) for p in tree.propellers))

    def advance(self, rotor_speeds: Sequence[float], stamp_ns: int) -> None:
        """Turn the propellers to stamp_ns; done every period, so the angles do not depend on who listens."""
        self.spin.update(rotor_speeds, stamp_ns)

    def pack(self, message: SerializedTFMessage, first: int, state: StateMessages) -> int:
        """The moving transforms at the stamp and pose of the vehicle's state messages, as transforms
        first, first + 1, ... of message; the index after them."""
        stamp_ns = state.stamp_ns
        message.pack(first, stamp_ns, state.position, state.orientation_xyzw)
        for index, (frame, angle) in enumerate(zip(self.tree.propellers, self.spin.angles), first + 1):
            message.pack(index, stamp_ns, frame.translation, quaternion_xyzw(rotation_about_z(angle)))
        return first + len(self.moving)

    def fixed(self) -> list[TransformStamped]:
        return [fixed_transform(frame) for frame in self.tree.fixed]


def static_transforms(vehicles: Iterable[VehicleTransforms], world_frame: str = '') -> list[TransformStamped]:
    """Everything fixed of these vehicles, and world -> each odometry frame when world_frame is given."""
    transforms: list[TransformStamped] = []
    for vehicle in vehicles:
        if world_frame:
            transforms.append(world_frame_transform(world_frame, vehicle.frames))
        transforms.extend(vehicle.fixed())
    return transforms


class TransformBroadcaster:
    """/tf and /tf_static of a whole world: one message per period for every vehicle."""

    def __init__(self, node: Node) -> None:
        quiet = PublisherEventCallbacks(use_default_callbacks=False)  # as the state publishers: no events can fire
        self._tf = node.create_publisher(TFMessage, TF.name, TF.qos, event_callbacks=quiet)
        self._static = node.create_publisher(TFMessage, TF_STATIC.name, TF_STATIC.qos)
        self._message: SerializedTFMessage | None = None  # laid out again when the frames change

    def send(self, vehicles: Iterable[tuple[VehicleTransforms, StateMessages]]) -> None:
        """The moving transforms of every vehicle at its state messages' pose, if anyone listens."""
        if not self._tf.get_subscription_count():
            return
        vehicles = list(vehicles)
        frames = tuple(pair for transforms, _ in vehicles for pair in transforms.moving)
        if self._message is None or self._message.frames != frames:
            self._message = SerializedTFMessage(frames)
        index = 0
        for transforms, state in vehicles:
            index = transforms.pack(self._message, index, state)
        self._tf.publish(self._message.data)

    def send_static(self, vehicles: Iterable[VehicleTransforms], world_frame: str = '') -> None:
        self._static.publish(TFMessage(transforms=static_transforms(vehicles, world_frame)))
