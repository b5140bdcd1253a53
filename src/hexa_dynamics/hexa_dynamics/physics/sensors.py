"""Sensors that lie the way real ones do: an IMU with noise and drifting bias, an odometry source with
noise, a rate and a delay. Pure Python and numpy; each vehicle's own seeded stream.

IMU, per axis of the gyroscope and of the accelerometer, as RotorS's IMU plugin and Kalibr's IMU
noise model parameterise it (continuous-time densities, discretised exactly for the sample
interval dt):

    measured = true + b + b_0 + σ_d n,         σ_d = σ_noise / √dt,     n ~ N(0, 1)
    b' = e^{-dt/τ} b + σ_rw √(τ/2 (1 - e^{-2 dt/τ})) n'     (a random walk held by the correlation time τ)
    b_0 ~ N(0, σ_turn_on²), drawn once

`ImuNoise.adis16448()` is RotorS's default, the ADIS16448 (rotors_gazebo_plugins gazebo_imu_plugin.h):
gyroscope 2·35/3600 °/s/√Hz noise density, 2·4/3600 °/s²/√Hz random walk, τ = 1000 s, 0.5 °/s
turn-on bias; accelerometer 4e-3 m/s²/√Hz, 6e-3 m/s³/√Hz, τ = 300 s, 0.0196 g turn-on bias.
The accelerometer measures specific force (what `MultirotorModel.specific_force` gives: thrust,
drag and the wind's, not gravity). Frames are the core's (FRD body).

Odometry (a motion-capture or VIO source): white noise on position, velocity, attitude (a small
rotation about a random axis) and body rate, sampled every `period_steps` physics steps and
delivered `delay_steps` steps later, so a consumer sees at step k the measurement of step
k - delay.

`ImuNoise.none()` and `OdometryNoise()` (the defaults) draw nothing and return the truth, bit for
bit: a flight with them is the flight without sensors.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, fields

import numpy as np

from hexa_common.core.rotations import Quaternion, Vector3, quaternion_multiply, quaternion_normalize

_DEG = math.pi / 180.0


@dataclass(frozen=True)
class ImuNoise:
    """Continuous-time noise figures of a 3-axis gyroscope and accelerometer, per axis."""

    gyroscope_noise_density: float = 0.0  # rad/s/√Hz
    gyroscope_random_walk: float = 0.0  # rad/s²/√Hz
    gyroscope_bias_correlation_time: float = 1000.0  # s
    gyroscope_turn_on_bias_sigma: float = 0.0  # rad/s
    accelerometer_noise_density: float = 0.0  # m/s²/√Hz
    accelerometer_random_walk: float = 0.0  # m/s³/√Hz
    accelerometer_bias_correlation_time: float = 300.0  # s
    accelerometer_turn_on_bias_sigma: float = 0.0  # m/s²

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            limit = 1e6 if f.name.endswith('correlation_time') else 10.0
            positive = f.name.endswith('correlation_time')
            if not (math.isfinite(value) and (value > 0.0 if positive else value >= 0.0) and value <= limit):
                raise ValueError(f'{f.name} must be within {"(0" if positive else "[0"}, {limit:g}], got {value!r}')

    @classmethod
    def adis16448(cls) -> ImuNoise:
        """RotorS's default IMU, the Analog Devices ADIS16448."""
        return cls(gyroscope_noise_density=2.0 * 35.0 / 3600.0 * _DEG, gyroscope_random_walk=2.0 * 4.0 / 3600.0 * _DEG,
                   gyroscope_bias_correlation_time=1000.0, gyroscope_turn_on_bias_sigma=0.5 * _DEG,
                   accelerometer_noise_density=2.0 * 2.0e-3, accelerometer_random_walk=2.0 * 3.0e-3,
                   accelerometer_bias_correlation_time=300.0, accelerometer_turn_on_bias_sigma=20.0e-3 * 9.8)

    @classmethod
    def none(cls) -> ImuNoise:
        return cls()

    @property
    def silent(self) -> bool:
        return not (self.gyroscope_noise_density or self.gyroscope_random_walk or self.gyroscope_turn_on_bias_sigma
                    or self.accelerometer_noise_density or self.accelerometer_random_walk
                    or self.accelerometer_turn_on_bias_sigma)


class _NoisyAxes:
    """Three axes of one instrument: white noise, a drifting bias and a turn-on bias."""

    def __init__(self, density: float, random_walk: float, correlation_time: float, turn_on: float,
                 rng: np.random.Generator) -> None:
        self._density, self._random_walk, self._tau = density, random_walk, correlation_time
        self.turn_on = tuple(float(v) for v in rng.normal(0.0, turn_on, 3)) if turn_on else (0.0, 0.0, 0.0)
        self.bias = [0.0, 0.0, 0.0]  # the drifting part, starting at 0 (the turn-on bias is apart)
        self._rng = rng
        self._dt = -1.0
        self._white = self._decay = self._drive = 0.0

    def white_sigma(self, dt: float) -> float:
        """σ of one sample's white noise at interval dt."""
        return self._density / math.sqrt(dt)

    def measure(self, truth: Sequence[float], dt: float) -> Vector3:
        if dt != self._dt:
            self._dt = dt
            self._white = self.white_sigma(dt)
            self._decay = math.exp(-dt / self._tau)
            self._drive = self._random_walk * math.sqrt(-0.5 * self._tau * math.expm1(-2.0 * dt / self._tau))
        draws = self._rng.standard_normal(6).tolist()
        out = []
        for axis in range(3):
            self.bias[axis] = self._decay * self.bias[axis] + self._drive * draws[3 + axis]
            out.append(truth[axis] + self.bias[axis] + self.turn_on[axis] + self._white * draws[axis])
        return (out[0], out[1], out[2])


class ImuSensor:
    """One vehicle's IMU: `measure(rate, specific force, dt)` -> (gyroscope, accelerometer), body FRD."""

    def __init__(self, noise: ImuNoise, rng: np.random.Generator) -> None:
        self.noise = noise
        self._gyroscope = _NoisyAxes(noise.gyroscope_noise_density, noise.gyroscope_random_walk,
                                     noise.gyroscope_bias_correlation_time, noise.gyroscope_turn_on_bias_sigma, rng)
        self._accelerometer = _NoisyAxes(noise.accelerometer_noise_density, noise.accelerometer_random_walk,
                                         noise.accelerometer_bias_correlation_time,
                                         noise.accelerometer_turn_on_bias_sigma, rng)

    def measure(self, angular_velocity: Vector3, specific_force: Vector3, dt: float) -> tuple[Vector3, Vector3]:
        if self.noise.silent:
            return angular_velocity, specific_force
        return self._gyroscope.measure(angular_velocity, dt), self._accelerometer.measure(specific_force, dt)

    def covariances(self, dt: float) -> tuple[float, float]:
        """The white noise's variance per axis (gyroscope, accelerometer) at interval dt: REP-145's diagonal."""
        return self._gyroscope.white_sigma(dt) ** 2, self._accelerometer.white_sigma(dt) ** 2


@dataclass(frozen=True)
class OdometryNoise:
    """A pose-and-twist source: white noise per axis, a sample period and a delay, in physics steps."""

    position_sigma: float = 0.0  # m
    velocity_sigma: float = 0.0  # m/s
    attitude_sigma: float = 0.0  # rad, of a small rotation about a random axis
    rate_sigma: float = 0.0  # rad/s, body rate
    period_steps: int = 1  # physics steps between two measurements
    delay_steps: int = 0  # physics steps from a state to its measurement

    def __post_init__(self) -> None:
        for name in ('position_sigma', 'velocity_sigma', 'attitude_sigma', 'rate_sigma'):
            value = getattr(self, name)
            if not (math.isfinite(value) and 0.0 <= value <= 10.0):
                raise ValueError(f'{name} must be within [0, 10], got {value!r}')
        if not (isinstance(self.period_steps, int) and 1 <= self.period_steps <= 100_000):
            raise ValueError(f'period_steps must be a whole number in [1, 100000], got {self.period_steps!r}')
        if not (isinstance(self.delay_steps, int) and 0 <= self.delay_steps <= 100_000):
            raise ValueError(f'delay_steps must be a whole number in [0, 100000], got {self.delay_steps!r}')

    @property
    def silent(self) -> bool:
        return not (self.position_sigma or self.velocity_sigma or self.attitude_sigma or self.rate_sigma)


@dataclass(frozen=True)
class OdometrySample:
    """One measurement, stamped with the step of the state it measured."""

    step: int
    position: Vector3  # m, world NED
    velocity: Vector3  # m/s, world NED
    quaternion: Quaternion  # body FRD to world NED
    angular_velocity: Vector3  # rad/s, body FRD


class OdometrySensor:
    """Samples a vehicle's true state every `period_steps` and hands each sample out `delay_steps` later."""

    def __init__(self, noise: OdometryNoise, rng: np.random.Generator) -> None:
        self.noise = noise
        self._rng = rng
        self._pending: deque[tuple[int, OdometrySample]] = deque()  # (step it is due, sample)

    def observe(self, step: int, position: Vector3, velocity: Vector3, quaternion: Quaternion,
                angular_velocity: Vector3) -> OdometrySample | None:
        """The true state at `step`; measured (and the measurement returned) if the step is a sample step."""
        if step % self.noise.period_steps:
            return None
        n = self.noise
        if not n.silent:
            d = self._rng.standard_normal(12).tolist()
            position = tuple(p + n.position_sigma * e for p, e in zip(position, d[0:3]))
            velocity = tuple(v + n.velocity_sigma * e for v, e in zip(velocity, d[3:6]))
            angular_velocity = tuple(w + n.rate_sigma * e for w, e in zip(angular_velocity, d[9:12]))
            # A rotation by the small angle vector n.attitude_sigma * d[6:9], as a quaternion, applied in the body.
            half = [0.5 * n.attitude_sigma * e for e in d[6:9]]
            error = quaternion_normalize((1.0, *half))
            quaternion = quaternion_normalize(quaternion_multiply(quaternion, error))
        sample = OdometrySample(step, position, velocity, quaternion, angular_velocity)
        self._pending.append((step + n.delay_steps, sample))
        return sample

    def due(self, step: int) -> list[OdometrySample]:
        """The measurements to deliver at `step` (in the order taken)."""
        out = []
        while self._pending and self._pending[0][0] <= step:
            out.append(self._pending.popleft()[1])
        return out
