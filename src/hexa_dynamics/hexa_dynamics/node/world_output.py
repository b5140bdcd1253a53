"""What the world sends each period: every vehicle's state, /tf, /clock, and the fixed frames.

The order is the lockstep contract's: every vehicle's odometry first, for the controllers to
start on; then pose, IMU and rotor speeds, then /tf; /clock last, so that at t, t's states are
out. A republish sends the same bytes again, same stamp.
"""

from __future__ import annotations

import time
from collections.abc import Sequence

from rclpy.event_handler import PublisherEventCallbacks
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMsg

from hexa_common.ros.conversions import time_from_ns
from hexa_common.ros.interface import CLOCK
from hexa_dynamics.node.vehicle_endpoint import VehicleEndpoint
from hexa_dynamics.physics.world import World
from hexa_dynamics.ros.transforms import TransformBroadcaster


class WorldOutput:
    """The world node's publishers of the clock and TF, and the order it sends its vehicles' states in."""

    def __init__(self, node: Node, world: World, endpoints: Sequence[VehicleEndpoint], several: bool) -> None:
        settings = world.settings
        self._world, self._endpoints, self._several = world, endpoints, several
        quiet = PublisherEventCallbacks(use_default_callbacks=False)
        self._clock_pub = node.create_publisher(ClockMsg, CLOCK.name, CLOCK.qos, event_callbacks=quiet) \
            if settings.publish_clock else None
        self.clock_msg = ClockMsg()
        self._transforms = TransformBroadcaster(node) if settings.publish_tf else None
        self.last_publish_wall = 0.0  # s, monotonic: when the current state last went out

    def publish_states(self) -> None:
        """Fill and send the clock and every vehicle's state (the caller holds the world's lock)."""
        for endpoint in self._endpoints:
            endpoint.fill()
        self.clock_msg.clock = time_from_ns(self._world.time_ns)
        self.send()

    def send(self) -> None:
        """Send the current state, as filled last, once more on every topic."""
        for endpoint in self._endpoints:
            endpoint.send_odometry()
        for endpoint in self._endpoints:
            endpoint.send_others()
        if self._transforms is not None:
            self._transforms.send((e.transforms, e.messages) for e in self._endpoints)
        if self._clock_pub is not None:
            self._clock_pub.publish(self.clock_msg)
        self._world.note_published()
        self.last_publish_wall = time.monotonic()

    def send_static(self) -> None:
        """Every vehicle's fixed frames, and the world frame above their odometry frames when there are several."""
        if self._transforms is not None:
            world_frame = self._world.settings.world_frame if self._several else ''
            self._transforms.send_static((e.transforms for e in self._endpoints), world_frame)
