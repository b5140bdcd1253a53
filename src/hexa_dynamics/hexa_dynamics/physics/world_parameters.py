"""What every vehicle of one simulated world shares: rates, time, lockstep, pause, its vehicles.

No rclpy here: the dynamics node declares one ROS parameter per field (`described`), and
`__post_init__` is the one validator at start-up and at run time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from hexa_common.core.parameter_spec import check_described, described
from hexa_dynamics.physics.sensors import ImuNoise, OdometryNoise
from hexa_dynamics.physics.turbulence import TURBULENCE_LEVELS
from hexa_dynamics.physics.wind import MAX_WIND, Gust, WindSettings

_RATE_TOLERANCE = 1e-9
MAX_RECORDER_LAG = 8  # publish periods; below the state topics' KEEP_LAST depth (hexa_common.ros.interface)
GUST_FIELDS = 6  # per gust in wind_gusts: start, east, north, up, length, hold
CORES = ('compiled', 'python')  # how vehicles are stepped: the C kernels, or the readable reference models
ADIS16448 = ImuNoise.adis16448()  # the IMU figures' defaults


@dataclass(frozen=True)
class WorldParameters:
    """World-wide settings: one clock, one lockstep loop, one pause for every vehicle."""

    vehicles: tuple[str, ...] = described(
        (), "Namespaces of the vehicles this process simulates on one clock, e.g. ['/hexa1', '/hexa2']; each is "
        "a node /<ns>/hexa_dynamics with its own vehicle parameters. Empty: this node is the one, un-namespaced "
        'vehicle.', read_only=True,
    )
    physics_rate: float = described(
        1000.0, 'Physics steps per second of sim time, Hz.', minimum=1.0, maximum=100000.0, read_only=True
    )  # Hz
    publish_rate: float = described(
        250.0, 'State messages per second of sim time, Hz; must divide physics_rate.', minimum=0.1,
        maximum=100000.0, read_only=True,
    )  # Hz
    physics_core: str = described(
        'compiled', 'How the vehicles are stepped: compiled (C kernels of the RK4 step) or python (the readable '
        'reference models: the same numbers, twenty times slower per vehicle-step).', choices=CORES, read_only=True,
    )
    lockstep: bool = described(
        False, 'Own /clock and wait, after each publish period, for the command stamped with that state '
        '(from every vehicle) and for every lockstep recorder.', read_only=True,
    )
    lockstep_recorders: tuple[str, ...] = described(
        (), "Lockstep: nodes (e.g. ['/hexa_bench']) whose <node>/recorded stamp must reach each state before "
        'the world steps past it, so a recorder never loses a state.', read_only=True,
    )
    lockstep_recorder_lag: int = described(
        0, 'Lockstep: publish periods a lockstep recorder may trail the world before the world waits for it, '
        'so the recorder works alongside the loop instead of inside it; at end_time the world still waits for '
        'every state to be recorded. At most 8: the state topics keep 10, so what a recorder has not yet '
        'said it holds is still in the publishers\' history.', minimum=0, maximum=MAX_RECORDER_LAG, read_only=True,
    )  # publish periods
    end_time: float = described(
        0.0, 'Sim time at which the world stops stepping and holds, s; 0 = never.', minimum=0.0, maximum=1e6,
    )  # s
    real_time_factor: float = described(
        1.0, 'Free-running pace: sim seconds per wall-clock second.', minimum=0.01, maximum=1000.0
    )
    command_timeout: float = described(
        0.5, 'Free-running failsafe: sim seconds without a valid command before the motors spin down; 0 = never.',
        minimum=0.0, maximum=3600.0,
    )  # s
    publish_clock: bool = described(
        True, 'Publish /clock; turn off when another node owns the clock.', read_only=True
    )
    publish_tf: bool = described(
        True, "Publish /tf (each vehicle's odom -> base_link and propeller spin) and /tf_static (rotor hubs, IMU, "
        'and with vehicles world_frame -> each odom); turn off when another node broadcasts them.', read_only=True
    )
    world_frame: str = described(
        'world', 'With vehicles: the frame on /tf_static that every vehicle\'s odometry frame hangs from.',
        read_only=True,
    )
    lockstep_republish_period: float = described(
        0.05, 'Wall-clock interval at which the awaited state is sent again in lockstep, and the current one '
        'while paused, s.', minimum=0.001,
        maximum=10.0,
    )  # s
    paused: bool = described(
        False, 'Hold sim time: no steps, commands kept for when it resumes; in lockstep the awaited state is '
        'still republished. Start paused to let every subscriber join before t = 0 moves.',
    )
    lockstep_warn_after: float = described(
        1.0, 'Lockstep: wall-clock wait after which a (throttled) warning is logged and /diagnostics says WARN '
        'with what the loop waits for, s.', minimum=0.01, maximum=3600.0,
    )  # s

    wind: bool = described(
        False, "Model the air: the wind below, and each vehicle's aerodynamics (body and rotor drag, rolling "
        'moments, rate damping); false: still air, unmodelled (the paper\'s model).',
    )
    wind_mean: tuple[float, float, float] = described(
        (0.0, 0.0, 0.0), 'Mean wind [east, north, up] (ENU, as every vector at the ROS boundary), m/s.',
    )  # m/s
    wind_turbulence: float = described(
        0.0, 'Dryden turbulence (MIL-F-8785C low altitude): W20, the wind at 20 ft, m/s; light 7.7, moderate 15.4, '
        'severe 23.2; 0 = none.', minimum=0.0, maximum=2.0 * TURBULENCE_LEVELS['severe'],
    )  # m/s
    wind_seed: int = described(
        0, "Seed of the turbulence: each vehicle's stream comes from it and the vehicle's namespace.",
        minimum=0, maximum=2 ** 62,
    )
    wind_gusts: tuple[float, ...] = described(
        (), '1-cosine gusts (MIL-F-8785C), six numbers each: start s, amplitude east, north, up m/s, length m, '
        'hold s (0: it stays).',
    )
    wind_airspeed_floor: float = described(
        1.0, 'Least airspeed the frozen-turbulence assumption and the gust distances use (a hovering vehicle has '
        'none), m/s.', minimum=0.1, maximum=100.0,
    )  # m/s

    sensors: bool = described(
        False, 'Measure instead of telling the truth: odom, pose and imu carry the noisy measurements below, and '
        'ground_truth/odom, ground_truth/pose and ground_truth/imu the truth; false: odom, pose and imu are the '
        'truth, as before.',
    )
    sensor_seed: int = described(
        0, "Seed of the sensor noise: each vehicle's IMU and odometry streams come from it and its namespace.",
        minimum=0, maximum=2 ** 62,
    )
    # The IMU: RotorS's default, the ADIS16448 (`sensors.ImuNoise.adis16448`), per axis.
    imu_gyroscope_noise_density: float = described(
        ADIS16448.gyroscope_noise_density, 'Gyroscope white noise density, rad/s/sqrt(Hz).', minimum=0.0,
        maximum=10.0)  # rad/s/√Hz
    imu_gyroscope_random_walk: float = described(
        ADIS16448.gyroscope_random_walk, 'Gyroscope bias random walk, rad/s^2/sqrt(Hz).', minimum=0.0, maximum=10.0)
    imu_gyroscope_bias_correlation_time: float = described(
        ADIS16448.gyroscope_bias_correlation_time, 'Gyroscope bias correlation time, s.', minimum=1e-3,
        maximum=1e6)  # s
    imu_gyroscope_turn_on_bias_sigma: float = described(
        ADIS16448.gyroscope_turn_on_bias_sigma, 'Gyroscope turn-on bias (drawn once a run), sigma, rad/s.',
        minimum=0.0, maximum=10.0)  # rad/s
    imu_accelerometer_noise_density: float = described(
        ADIS16448.accelerometer_noise_density, 'Accelerometer white noise density, m/s^2/sqrt(Hz).', minimum=0.0,
        maximum=10.0)  # m/s²/√Hz
    imu_accelerometer_random_walk: float = described(
        ADIS16448.accelerometer_random_walk, 'Accelerometer bias random walk, m/s^3/sqrt(Hz).', minimum=0.0,
        maximum=10.0)  # m/s³/√Hz
    imu_accelerometer_bias_correlation_time: float = described(
        ADIS16448.accelerometer_bias_correlation_time, 'Accelerometer bias correlation time, s.', minimum=1e-3,
        maximum=1e6)  # s
    imu_accelerometer_turn_on_bias_sigma: float = described(
        ADIS16448.accelerometer_turn_on_bias_sigma, 'Accelerometer turn-on bias (drawn once a run), sigma, m/s^2.',
        minimum=0.0, maximum=10.0)  # m/s²
    # The odometry source (a motion-capture system): white noise per axis, a rate and a delay.
    odometry_position_sigma: float = described(0.01, 'Odometry position noise, sigma per axis, m.', minimum=0.0,
                                               maximum=10.0)  # m
    odometry_velocity_sigma: float = described(0.001, 'Odometry velocity noise, sigma per axis, m/s.', minimum=0.0,
                                               maximum=10.0)  # m/s
    odometry_attitude_sigma: float = described(0.001, 'Odometry attitude noise, sigma of each axis of a small '
                                               'rotation, rad.', minimum=0.0, maximum=10.0)  # rad
    odometry_rate_sigma: float = described(0.0001, 'Odometry body-rate noise, sigma per axis, rad/s.', minimum=0.0,
                                           maximum=10.0)  # rad/s
    odometry_period_steps: int = described(
        0, 'Physics steps between two odometry measurements, a whole number of publish periods (between two, '
        'odom repeats the newest); 0 = every publish period.', minimum=0, maximum=100000)
    odometry_delay_steps: int = described(
        0, 'Physics steps from a state to the odom that carries its measurement; a whole number of publish '
        'periods (before the first is due, odom carries the state at t = 0).', minimum=0, maximum=100000)

    def __post_init__(self) -> None:
        object.__setattr__(self, 'wind_mean', tuple(float(v) for v in self.wind_mean))
        object.__setattr__(self, 'wind_gusts', tuple(float(v) for v in self.wind_gusts or ()))
        # An empty list in a parameters file arrives untyped, as None.
        object.__setattr__(self, 'vehicles', tuple(self.vehicles or ()))
        object.__setattr__(self, 'lockstep_recorders', tuple(self.lockstep_recorders or ()))
        for name in ('vehicles', 'lockstep_recorders'):
            names = getattr(self, name)
            absolute = all(isinstance(n, str) and n.startswith('/') and n != '/' for n in names)
            if not absolute or len(set(names)) != len(names):
                raise ValueError(f"{name} must be distinct absolute names such as '/hexa1', got {list(names)!r}")
        check_described(self)
        if not self.world_frame:
            raise ValueError('world_frame must not be empty')
        if self.publish_rate > self.physics_rate:
            raise ValueError(f'publish_rate ({self.publish_rate}) must not exceed physics_rate ({self.physics_rate})')
        ratio = self.physics_rate / self.publish_rate
        if abs(ratio - round(ratio)) > _RATE_TOLERANCE * ratio:
            raise ValueError(
                f'publish_rate ({self.publish_rate} Hz) must divide physics_rate ({self.physics_rate} Hz) '
                f'into a whole number of steps'
            )

        if len(self.wind_mean) != 3 or len(self.wind_gusts) % GUST_FIELDS:
            raise ValueError(f'wind_mean takes 3 numbers and wind_gusts {GUST_FIELDS} per gust, got '
                             f'{len(self.wind_mean)} and {len(self.wind_gusts)}')
        amplitudes = [self.wind_mean] + [self.wind_gusts[k + 1:k + 4] for k in range(0, len(self.wind_gusts),
                                                                                GUST_FIELDS)]
        if not all(math.isfinite(v) and abs(v) <= MAX_WIND for vector in amplitudes for v in vector):
            raise ValueError(f'wind_mean and the gust amplitudes must be finite within ±{MAX_WIND:g} m/s per '
                             f'component (ENU), got {list(self.wind_mean)} and {list(self.wind_gusts)}')
        self.wind_settings  # noqa: B018 - built once here, so that absurd wind is refused with its reason
        steps = self.steps_per_publish
        for name in ('odometry_period_steps', 'odometry_delay_steps'):
            if self.sensors and getattr(self, name) % steps:
                raise ValueError(f'{name} ({getattr(self, name)}) must be a whole number of publish periods '
                                 f'({steps} physics steps each): odometry goes out only when the world publishes')

    @property
    def wind_settings(self) -> WindSettings | None:
        """The air in the core's frame (NED), or None in still air unmodelled."""
        if not self.wind:
            return None
        east, north, up = self.wind_mean
        gusts = tuple(Gust(start=g[0], amplitude=(g[2], g[1], -g[3]), length=g[4], hold=g[5] or math.inf)
                      for g in (self.wind_gusts[k:k + GUST_FIELDS] for k in range(0, len(self.wind_gusts),
                                                                                   GUST_FIELDS)))
        return WindSettings(mean=(north, east, -up), turbulence=self.wind_turbulence,
                            airspeed_floor=self.wind_airspeed_floor, seed=self.wind_seed, gusts=gusts)

    @property
    def sensor_settings(self) -> tuple[ImuNoise, OdometryNoise] | None:
        """The IMU's and the odometry's noise, or None while the sensors tell the truth."""
        if not self.sensors:
            return None
        imu = ImuNoise(**{f.name: getattr(self, f'imu_{f.name}') for f in fields(ImuNoise)})
        odometry = {f.name: getattr(self, f'odometry_{f.name}') for f in fields(OdometryNoise)}
        odometry['period_steps'] = odometry['period_steps'] or self.steps_per_publish
        return imu, OdometryNoise(**odometry)

    @property
    def steps_per_publish(self) -> int:
        return round(self.physics_rate / self.publish_rate)

    @property
    def dt(self) -> float:
        """Physics step, s."""
        return 1.0 / self.physics_rate
