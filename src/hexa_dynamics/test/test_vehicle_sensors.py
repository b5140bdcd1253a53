"""The sensors against truth: an Allan deviation of a long static IMU record gives back its noise density
and random walk, the accelerometer feels the air, the odometry is exactly its delay late, and the
covariance fields are the configured variances."""

import math
from dataclasses import replace

import numpy as np
import pytest
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import Imu

from hexa_common.core.frames import frame_convention
from hexa_common.core.rotations import yaw_quaternion
from hexa_common.core.vehicle import VehicleParameters
from hexa_dynamics.physics.model import QuaternionModel
from hexa_dynamics.physics.sensors import ImuNoise, ImuSensor
from hexa_dynamics.physics.vehicle_sensors import VehicleSensors
from hexa_dynamics.physics.world_parameters import WorldParameters
from hexa_dynamics.ros.state_messages import MeasuredMessages

VEHICLE = VehicleParameters()


def _allan_variance(samples, dt, clusters):
    """Overlapping Allan variance of a rate record at cluster sizes `clusters` (samples), averaged over its axes."""
    out = np.zeros(len(clusters))
    for axis in range(samples.shape[1]):
        angle = np.concatenate(([0.0], np.cumsum(samples[:, axis]))) * dt
        for j, m in enumerate(clusters):
            d = angle[2 * m:] - 2.0 * angle[m:-m] + angle[:-2 * m]
            out[j] += np.mean(d * d) / (2.0 * (m * dt) ** 2) / samples.shape[1]
    return out


def test_the_allan_deviation_of_a_static_imu_gives_back_its_noise_density_and_random_walk():
    """10^6 samples at 1 kHz (1000 s) of a still IMU with RotorS's ADIS16448 figures, the bias a pure random
    walk (correlation time 10^6 s) and no turn-on bias: σ_A(1 s) is the noise density, and a fit of
    σ_A² = N²/τ + K²τ/3 over τ = 1 ms .. 100 s gives N and K, each within 10 %. (The gyroscope's walk is
    negligible at 1 s, so there σ_A is its noise density; the accelerometer's is not: its figures cross at
    1.15 s.)"""
    noise = replace(ImuNoise.adis16448(), gyroscope_bias_correlation_time=1e6, accelerometer_bias_correlation_time=1e6,
                    gyroscope_turn_on_bias_sigma=0.0, accelerometer_turn_on_bias_sigma=0.0)
    sensor, dt, still = ImuSensor(noise, np.random.default_rng(1)), 1e-3, (0.0, 0.0, 0.0)
    readings = [sensor.measure(still, still, dt) for _ in range(1_000_000)]
    clusters = np.unique(np.concatenate((np.logspace(0, 5, 26).astype(int), [1000])))
    taus = clusters * dt
    for index, (density, walk) in enumerate(((noise.gyroscope_noise_density, noise.gyroscope_random_walk),
                                             (noise.accelerometer_noise_density, noise.accelerometer_random_walk))):
        variance = _allan_variance(np.array([r[index] for r in readings]), dt, clusters)
        at_one_second = math.sqrt(variance[list(clusters).index(1000)])
        weights = 1.0 / variance
        (white, random_walk), *_ = np.linalg.lstsq(np.vstack([1.0 / taus, taus / 3.0]).T * weights[:, None],
                                                   variance * weights, rcond=None)
        # At 1 s the white noise is N; the walk adds K²/3, which the accelerometer's figures make a third of it.
        expected = math.sqrt(density ** 2 + walk ** 2 / 3.0)
        print(f'instrument {index}: σ_A(1 s) {at_one_second / expected:.3f} of sqrt(N² + K²/3), fitted N '
              f'{math.sqrt(white) / density:.3f}, K {math.sqrt(random_walk) / walk:.3f} of the configured')
        assert at_one_second == pytest.approx(expected, rel=0.1)
        assert math.sqrt(white) == pytest.approx(density, rel=0.1)
        assert math.sqrt(random_walk) == pytest.approx(walk, rel=0.1)


def test_in_moving_air_the_accelerometer_feels_the_drag_of_body_and_rotors():
    """Hovering level and still in a 5 m/s wind from the north (NED): the airspeed is 5 m/s south, so the body
    drag c_x 25 and each rotor's H-force k_d ω 5 push north, divided by the mass; along z it reads the thrust."""
    model = QuaternionModel(VEHICLE)
    hover = VEHICLE.hover_rotor_speed
    state = model.initial_state(position=(0.0, 0.0, -5.0), quaternion=yaw_quaternion(0.0), rotor_speeds=[hover] * 6)
    still = model.specific_force(state)
    fx, fy, fz = model.specific_force(state, (5.0, 0.0, 0.0))
    expected = (VEHICLE.body_drag[0] * 25.0 + 6 * VEHICLE.rotor_drag_coefficient * hover * 5.0) / VEHICLE.mass
    assert fx == pytest.approx(expected, rel=1e-12) and fx > 0.0
    assert fy == pytest.approx(0.0, abs=1e-12) and fz == pytest.approx(still[2], rel=1e-12)
    assert model.specific_force(state, (0.0, 0.0, 0.0)) == pytest.approx(still, abs=1e-12)


def test_the_odometry_is_exactly_its_delay_late_and_before_that_the_state_at_t0():
    settings = WorldParameters(sensors=True, odometry_delay_steps=8, odometry_position_sigma=0.0,
                               odometry_velocity_sigma=0.0, odometry_attitude_sigma=0.0, odometry_rate_sigma=0.0)
    imu, odometry = settings.sensor_settings
    sensors = VehicleSensors(imu, odometry, 3, '/hexa1', 1.0 / settings.publish_rate)
    model = QuaternionModel(VEHICLE)
    for step in range(0, 80, settings.steps_per_publish):
        state = model.initial_state(position=(0.0, 0.0, -float(step)))  # where it is tells which step it was
        measured = sensors.measure(step, model, state, None).odometry
        assert measured.step == max(0, step - 8) and measured.position == (0.0, 0.0, -float(max(0, step - 8)))
    with pytest.raises(ValueError, match='whole number of publish periods'):
        WorldParameters(sensors=True, odometry_delay_steps=6)
    assert WorldParameters(odometry_delay_steps=6).sensor_settings is None  # off: not checked, not used


def test_the_same_seed_reads_the_same_and_another_seed_otherwise():
    settings = WorldParameters(sensors=True)
    model = QuaternionModel(VEHICLE)
    state = model.initial_state(position=(0.0, 0.0, -2.0), rotor_speeds=[VEHICLE.hover_rotor_speed] * 6)

    def readings(seed, namespace='/hexa1'):
        sensors = VehicleSensors(*settings.sensor_settings, seed, namespace, 0.004)
        return [sensors.measure(step, model, state, None) for step in range(0, 400, 4)]

    assert readings(7) == readings(7)
    assert readings(7) != readings(8) and readings(7) != readings(7, '/hexa2')
    assert readings(7)[0].odometry.position != state.position  # noisy, not the truth


def test_the_covariance_fields_are_the_configured_variances():
    settings = WorldParameters(sensors=True)
    imu, odometry = settings.sensor_settings
    sensors = VehicleSensors(imu, odometry, 0, '/hexa1', 0.004)
    model = QuaternionModel(VEHICLE)
    state = model.initial_state(position=(0.0, 0.0, -2.0))
    frames = frame_convention('enu', 'hexa1/')
    messages = MeasuredMessages(frames, 'hexa1/imu_link', *sensors.variances())
    odom_bytes, _pose, imu_bytes = messages.fill(sensors.measure(0, model, state, None), 0)
    odom, reading = deserialize_message(odom_bytes, Odometry), deserialize_message(imu_bytes, Imu)
    pose_covariance = np.reshape(odom.pose.covariance, (6, 6))
    twist_covariance = np.reshape(odom.twist.covariance, (6, 6))
    assert list(np.diag(pose_covariance)) == [odometry.position_sigma ** 2] * 3 + [odometry.attitude_sigma ** 2] * 3
    assert list(np.diag(twist_covariance)) == [odometry.velocity_sigma ** 2] * 3 + [odometry.rate_sigma ** 2] * 3
    assert np.count_nonzero(pose_covariance) == 6 and np.count_nonzero(twist_covariance) == 6
    assert reading.orientation_covariance[0] == -1.0  # REP-145: no orientation from an IMU
    gyroscope, accelerometer = (imu.gyroscope_noise_density ** 2 / 0.004, imu.accelerometer_noise_density ** 2 / 0.004)
    assert np.diag(np.reshape(reading.angular_velocity_covariance, (3, 3))) == pytest.approx([gyroscope] * 3, rel=1e-12)
    assert np.diag(np.reshape(reading.linear_acceleration_covariance, (3, 3))) == pytest.approx([accelerometer] * 3,
                                                                                                 rel=1e-12)
