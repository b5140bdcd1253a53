"""The IMU and odometry models against the statistics they promise, written out here, and their seeds."""

import math

import numpy as np
import pytest

from hexa_dynamics.physics.sensors import ImuNoise, ImuSensor, OdometryNoise, OdometrySensor


def test_the_adis16448_figures_are_rotors_defaults():
    """RotorS's gazebo_imu_plugin.h, in its own units: °/s/√Hz, °/s²/√Hz, s, °/s; m/s²/√Hz, m/s³/√Hz, s, g."""
    adis = ImuNoise.adis16448()
    assert math.degrees(adis.gyroscope_noise_density) * 3600.0 == pytest.approx(70.0)
    assert math.degrees(adis.gyroscope_random_walk) * 3600.0 == pytest.approx(8.0)
    assert math.degrees(adis.gyroscope_turn_on_bias_sigma) == pytest.approx(0.5)
    assert (adis.accelerometer_noise_density, adis.accelerometer_random_walk) == (0.004, 0.006)
    assert adis.accelerometer_turn_on_bias_sigma == pytest.approx(0.196)
    assert (adis.gyroscope_bias_correlation_time, adis.accelerometer_bias_correlation_time) == (1000.0, 300.0)
    assert not adis.silent and ImuNoise.none().silent


def test_white_noise_has_the_density_over_root_dt_and_the_bias_its_random_walk():
    """With τ long against the record, σ of one sample is σ_noise / √dt, and the bias after t has
    σ_rw √(τ/2 (1 - e^{-2t/τ})) (≈ σ_rw √t): over 300 independent IMUs of 1 s each at 1 kHz, three axes."""
    noise = ImuNoise(gyroscope_noise_density=0.01, gyroscope_random_walk=0.02, gyroscope_bias_correlation_time=50.0)
    dt, steps, units = 1e-3, 1000, 300
    finals, whites = [], []
    for unit in range(units):
        imu = ImuSensor(noise, np.random.default_rng(unit))
        for k in range(steps):
            gyro, accel = imu.measure((0.0, 0.0, 0.0), (0.0, 0.0, -9.81), dt)
            if k == 0:
                whites.append(gyro[0])
        finals.extend(imu._gyroscope.bias)
        assert accel == (0.0, 0.0, -9.81)  # a silent accelerometer returns the truth, bit for bit
    expected_bias = 0.02 * math.sqrt(0.5 * 50.0 * -math.expm1(-2.0 * steps * dt / 50.0))
    assert np.std(finals) == pytest.approx(expected_bias, rel=0.1)
    assert np.std(whites) == pytest.approx(0.01 / math.sqrt(dt), rel=0.15)
    assert abs(np.mean(finals)) < 3.0 * expected_bias / math.sqrt(len(finals))


def test_the_turn_on_bias_is_drawn_once_and_the_same_seed_gives_the_same_readings():
    noise = ImuNoise(gyroscope_turn_on_bias_sigma=0.1, accelerometer_turn_on_bias_sigma=0.2)
    first = ImuSensor(noise, np.random.default_rng(4))
    readings = [first.measure((0.1, 0.2, 0.3), (0.0, 0.0, -9.81), 1e-3) for _ in range(50)]
    assert len(set(readings)) == 1  # no white noise, no walk: the turn-on bias alone, the same every sample
    again = ImuSensor(noise, np.random.default_rng(4))
    assert again.measure((0.1, 0.2, 0.3), (0.0, 0.0, -9.81), 1e-3) == readings[0]
    assert ImuSensor(noise, np.random.default_rng(5)).measure((0.1, 0.2, 0.3), (0.0, 0.0, -9.81), 1e-3) != readings[0]
    gyro_cov, accel_cov = ImuSensor(ImuNoise.adis16448(), np.random.default_rng(0)).covariances(4e-3)
    assert gyro_cov == pytest.approx(ImuNoise.adis16448().gyroscope_noise_density ** 2 / 4e-3)
    assert accel_cov == pytest.approx(0.004 ** 2 / 4e-3)


def test_odometry_comes_every_period_steps_and_delay_steps_late_with_its_noise():
    sensor = OdometrySensor(OdometryNoise(position_sigma=0.01, attitude_sigma=0.02, period_steps=4, delay_steps=10),
                            np.random.default_rng(1))
    delivered = {}
    for step in range(4000):
        sensor.observe(step, (1.0, 2.0, -3.0), (0.5, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.1))
        for sample in sensor.due(step):
            delivered[step] = sample
    assert sorted(delivered) == list(range(10, 4000, 4))  # every 4th step, each 10 steps late
    assert all(sample.step == step - 10 for step, sample in delivered.items())
    north = np.array([s.position[0] for s in delivered.values()])
    assert np.std(north) == pytest.approx(0.01, rel=0.1) and abs(np.mean(north) - 1.0) < 3 * 0.01 / math.sqrt(999)
    angles = np.array([2.0 * math.acos(min(1.0, abs(s.quaternion[0]))) for s in delivered.values()])
    # The attitude error's angle is |σ n| for n ~ N(0, I3): a Maxwell distribution, mean 2 σ √(2/π).
    assert np.mean(angles) == pytest.approx(2.0 * 0.02 * math.sqrt(2.0 / math.pi), rel=0.1)
    assert all(s.velocity == (0.5, 0.0, 0.0) for s in delivered.values())  # no velocity noise asked, none given


def test_silent_sensors_return_the_truth_and_absurd_figures_are_refused():
    sensor = OdometrySensor(OdometryNoise(), np.random.default_rng(0))
    sensor.observe(0, (1.0, 2.0, 3.0), (0.1, 0.2, 0.3), (0.5, 0.5, 0.5, 0.5), (0.0, 0.1, 0.0))
    (sample,) = sensor.due(0)
    assert (sample.position, sample.quaternion) == ((1.0, 2.0, 3.0), (0.5, 0.5, 0.5, 0.5))
    imu = ImuSensor(ImuNoise.none(), np.random.default_rng(0))
    assert imu.measure((0.1, 0.2, 0.3), (1.0, 2.0, 3.0), 1e-3) == ((0.1, 0.2, 0.3), (1.0, 2.0, 3.0))
    for bad in ({'gyroscope_noise_density': -1.0}, {'accelerometer_random_walk': math.nan},
                {'gyroscope_bias_correlation_time': 0.0}, {'accelerometer_turn_on_bias_sigma': 1e3}):
        with pytest.raises(ValueError):
            ImuNoise(**bad)
    for bad in ({'position_sigma': -0.1}, {'period_steps': 0}, {'delay_steps': -1}, {'delay_steps': 1.5}):
        with pytest.raises(ValueError):
            OdometryNoise(**bad)
