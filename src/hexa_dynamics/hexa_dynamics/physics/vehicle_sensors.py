"""One vehicle's sensors in the world: what its `odom`, `pose` and `imu` say when the world measures.

Pure Python. The world publishes once a period, so a measurement goes out with the period it is
due in: the odometry is sampled every `period_steps` physics steps and delivered `delay_steps`
later (both whole periods, `WorldParameters` checks), and between samples the newest is sent
again; before the first is due the odometry carries the state at t = 0 (the vehicle stood there
before the clock started). The IMU is sampled every period, its noise discretised for the period.
Each instrument draws from its own stream of the world's `sensor_seed` and the vehicle's namespace,
so the same seed gives the same readings, and no vehicle's readings depend on another's.
"""

from __future__ import annotations

from dataclasses import dataclass

from hexa_common.core.rotations import Vector3
from hexa_dynamics.physics.rigid_body import MultirotorModel
from hexa_dynamics.physics.sensors import ImuNoise, ImuSensor, OdometryNoise, OdometrySample, OdometrySensor
from hexa_dynamics.physics.state import VehicleState
from hexa_dynamics.physics.wind import vehicle_stream


@dataclass(frozen=True)
class Measurement:
    """What the sensors say at one publish: the odometry delivered then, and the IMU's reading."""

    odometry: OdometrySample  # core frames: world NED, body FRD; `step` is the state it measured
    angular_velocity: Vector3  # rad/s, body FRD: the gyroscope
    specific_force: Vector3  # m/s², body FRD: the accelerometer
    true_specific_force: Vector3  # m/s², body FRD: what it measured, for the truth's imu (computed once)


class VehicleSensors:
    """The IMU and the odometry source of one vehicle."""

    def __init__(self, imu: ImuNoise, odometry: OdometryNoise, seed: int, namespace: str, period: float) -> None:
        """period: s between two publishes, the IMU's sample interval."""
        self.imu = ImuSensor(imu, vehicle_stream(seed, f'{namespace}#imu'))
        self.odometry = OdometrySensor(odometry, vehicle_stream(seed, f'{namespace}#odometry'))
        self.period = period
        self._newest: OdometrySample | None = None

    def measure(self, step: int, model: MultirotorModel, state: VehicleState,
                wind: Vector3 | None) -> Measurement:
        """The measurement of the state at `step` (once per publish, in step order)."""
        quaternion = model.quaternion(state)
        taken = self.odometry.observe(step, state.position, state.velocity, quaternion, state.angular_velocity)
        due = self.odometry.due(step)
        if due:
            self._newest = due[-1]
        elif self._newest is None:  # delayed, nothing due yet: the measurement of where it stood at t = 0
            self._newest = taken
        force = model.specific_force(state, wind)
        gyroscope, accelerometer = self.imu.measure(state.angular_velocity, force, self.period)
        return Measurement(self._newest, gyroscope, accelerometer, force)

    def variances(self) -> tuple[tuple[float, float, float, float], tuple[float, float]]:
        """REP-145's diagonals, per axis: the odometry's (position, attitude, velocity, body rate) and the
        IMU's white noise (gyroscope, accelerometer) at the publish period."""
        n = self.odometry.noise
        return ((n.position_sigma ** 2, n.attitude_sigma ** 2, n.velocity_sigma ** 2, n.rate_sigma ** 2),
                self.imu.covariances(self.period))
