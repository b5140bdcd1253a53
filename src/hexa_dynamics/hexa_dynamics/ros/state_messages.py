"""The messages one vehicle of the world publishes each period, packed as CDR bytes in place.

The layouts (`hexa_common.ros.cdr`) live as long as the vehicle, so a lockstep
republish sends exactly what was sent before, with the same stamp. While the world measures
(`sensors`), `odom`, `pose` and `imu` carry the measurement, with REP-145 covariances (the
configured variances on the diagonals; an IMU gives no orientation: orientation_covariance[0] is
-1), stamped with the period they go out in. `truth` always holds the truth, for `ground_truth/*`.
"""

from __future__ import annotations

from collections.abc import Sequence

from hexa_common.core.frames import FrameConvention
from hexa_common.core.rotations import Vector3, quaternion_to_rotation_matrix, rotate_transposed
from hexa_common.ros.cdr.joint_state import SerializedJointState
from hexa_common.ros.cdr.stamped import SerializedStampedDoubles
from hexa_common.ros.conversions import quaternion_xyzw
from hexa_dynamics.physics.rigid_body import MultirotorModel
from hexa_dynamics.physics.state import VehicleState
from hexa_dynamics.physics.vehicle_sensors import Measurement, VehicleSensors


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
        self.imu_frame = imu_frame
        self.measured: MeasuredMessages | None = None  # made at the first measured fill
        self._measured_by: VehicleSensors | None = None
        self.truth: tuple[bytes, ...] = ()  # ground_truth/odom, /pose, /imu: the odom, pose, imu unless measured
        self.stamp_ns = -1
        self.position: tuple[float, float, float] = (0.0, 0.0, 0.0)  # of the last fill, in the output frame
        self.orientation_xyzw: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)  # as published
        self.data: tuple[bytes, ...] = ()

    def fill(self, model: MultirotorModel, state: VehicleState, stamp_ns: int, wind: Vector3 | None = None,
             measured: tuple[Measurement, VehicleSensors] | None = None) -> None:
        """Write one state, stamped stamp_ns, into every message (the truth's IMU feels `wind`, m/s NED);
        with `measured`, the measurement into odom, pose and imu, and the truth into `truth`."""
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
                      (self.IMU_FORCE, frames.body_vector_from_core(
                          model.specific_force(state, wind) if measured is None else measured[0].true_specific_force)))
        speeds = state.rotor_speeds
        motor_speed = self.motor_speed.data(stamp_ns, speeds, [model.params.rotor_thrust(w) for w in speeds])  # N
        if measured is None:  # the outputs are the truth, and ground_truth/* the same bytes
            self.data = (self.odometry.data, self.pose.data, self.imu.data, motor_speed)
            self.truth = self.data[:3]
            return
        if self._measured_by is not measured[1]:  # new sensors (or their first fill): their covariances
            self.measured, self._measured_by = MeasuredMessages(frames, self.imu_frame, *measured[1].variances()), \
                measured[1]
        self.truth = (self.odometry.data, self.pose.data, self.imu.data)
        self.data = (*self.measured.fill(measured[0], stamp_ns), motor_speed)  # type: ignore[union-attr]


class MeasuredMessages:
    """odom, pose and imu as a vehicle's sensors report them, with their covariances (packed once)."""

    def __init__(self, frames: FrameConvention, imu_frame: str, odometry_variances: Sequence[float],
                 imu_variances: tuple[float, float]) -> None:
        """odometry_variances: position, attitude, velocity, body rate, per axis."""
        self.frames = frames
        self.odometry = SerializedStampedDoubles(frames.world_frame, 85, strings=(frames.body_frame,))
        self.pose = SerializedStampedDoubles(frames.world_frame, 7)
        self.imu = SerializedStampedDoubles(imu_frame, 37)
        position, attitude, velocity, rate = odometry_variances
        gyroscope, accelerometer = imu_variances
        self._odometry_covariance = ((7, _diagonal(6, (position,) * 3 + (attitude,) * 3)),
                                     (49, _diagonal(6, (velocity,) * 3 + (rate,) * 3)))
        # No orientation from an IMU (REP-145: element 0 is -1), then the rate's and the force's diagonals.
        self._imu_covariance = ((4, (-1.0,) + (0.0,) * 8), (16, _diagonal(3, (gyroscope,) * 3)),
                                (28, _diagonal(3, (accelerometer,) * 3)))

    def fill(self, measurement: Measurement, stamp_ns: int) -> tuple[bytes, bytes, bytes]:
        """The measurement, stamped with the period it goes out in: (odom, pose, imu)."""
        frames, sample = self.frames, measurement.odometry
        position = frames.position_from_core(sample.position)
        orientation = quaternion_xyzw(frames.quaternion_from_core(sample.quaternion))
        body_velocity = frames.body_vector_from_core(
            rotate_transposed(quaternion_to_rotation_matrix(sample.quaternion), sample.velocity))
        pose = (*position, *orientation)
        self.odometry.pack(stamp_ns, (0, pose), *self._odometry_covariance,
                           (StateMessages.ODOMETRY_TWIST, (*body_velocity, *frames.body_vector_from_core(
                               sample.angular_velocity))))
        self.pose.pack(stamp_ns, (0, pose))
        self.imu.pack(stamp_ns, (0, (0.0, 0.0, 0.0, 1.0)), *self._imu_covariance,
                      (StateMessages.IMU_RATE, frames.body_vector_from_core(measurement.angular_velocity)),
                      (StateMessages.IMU_FORCE, frames.body_vector_from_core(measurement.specific_force)))
        return self.odometry.data, self.pose.data, self.imu.data


def _diagonal(size: int, values: Sequence[float]) -> tuple[float, ...]:
    """A row-major size x size matrix with `values` on its diagonal."""
    return tuple(values[i // size] if i % (size + 1) == 0 else 0.0 for i in range(size * size))
