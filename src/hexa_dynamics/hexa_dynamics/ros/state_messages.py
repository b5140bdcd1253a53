"""The messages one vehicle of the world publishes each period, packed as CDR bytes in place.

The layouts (`hexa_common.ros.cdr`) live as long as the vehicle, so a lockstep
republish sends exactly what was sent before, with the same stamp.
"""

from __future__ import annotations

from collections.abc import Sequence

from hexa_common.core.frames import FrameConvention
from hexa_common.core.rotations import rotate_transposed
from hexa_common.ros.cdr.joint_state import SerializedJointState
from hexa_common.ros.cdr.stamped import SerializedStampedDoubles
from hexa_common.ros.conversions import quaternion_xyzw
from hexa_dynamics.physics.rigid_body import MultirotorModel
from hexa_dynamics.physics.state import VehicleState


class StateMessages:
    """The messages one vehicle publishes each period, as CDR bytes (`hexa_common.ros.cdr`) refilled in
    place; `data` holds odom, pose, imu and motor_speed, in that order, as the last fill left them."""

    ODOMETRY_TWIST = 43  # the twist's first double in an Odometry: after the pose (7) and its covariance (36)
    IMU_RATE, IMU_FORCE = 13, 25  # after the orientation (4) and its covariance (9); then past the rate's

    def __init__(self, frames: FrameConvention, rotor_names: Sequence[str], imu_frame: str) -> None:
        self.frames = frames
        self.odometry = SerializedStampedDoubles(frames.world_frame, 85, strings=(frames.body_frame,))
        self.pose = SerializedStampedDoubles(frames.world_frame, 7)
        self.imu = SerializedStampedDoubles(imu_frame, 37)
        self.motor_speed = SerializedJointState(rotor_names, len(rotor_names), len(rotor_names))
        self.stamp_ns = -1
        self.position: tuple[float, float, float] = (0.0, 0.0, 0.0)  # of the last fill, in the output frame
        self.orientation_xyzw: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)  # as published
        self.data: tuple[bytes, ...] = ()

    def fill(self, model: MultirotorModel, state: VehicleState, stamp_ns: int) -> None:
        """Write one state, stamped stamp_ns, into every message."""
        frames = self.frames
        self.stamp_ns = stamp_ns
        position = self.position = frames.position_from_core(state.position)
        orientation = self.orientation_xyzw = quaternion_xyzw(frames.quaternion_from_core(model.quaternion(state)))
        body_velocity = frames.body_vector_from_core(rotate_transposed(model.rotation_matrix(state), state.velocity))
        body_rate = frames.body_vector_from_core(state.angular_velocity)
        pose = (*position, *orientation)
        self.odometry.pack(stamp_ns, (0, pose), (self.ODOMETRY_TWIST, (*body_velocity, *body_rate)))
        self.pose.pack(stamp_ns, (0, pose))
        self.imu.pack(stamp_ns, (0, orientation), (self.IMU_RATE, body_rate),
                      (self.IMU_FORCE, frames.body_vector_from_core(model.specific_force(state))))
        speeds = state.rotor_speeds
        motor_speed = self.motor_speed.data(stamp_ns, speeds, [model.params.rotor_thrust(w) for w in speeds])  # N
        self.data = (self.odometry.data, self.pose.data, self.imu.data, motor_speed)
