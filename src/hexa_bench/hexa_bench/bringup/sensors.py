"""A scenario's `sensors:` key: the world measures, and the controllers fly on what it measures.

    sensors:
      imu: default                # default (RotorS's ADIS16448) | none (the truth) | {gyroscope_noise_density: ...}
      odometry: default           # default (1 cm, 1 mrad, ... every period, no delay) | none | {delay_steps: 8, ...}
      seed: 3                     # each vehicle's IMU and odometry streams come from it and its namespace

Any `sensors:` (even `sensors: {}`) turns the world's `sensors` on: `odom`, `pose` and `imu` carry the
measurements and `ground_truth/odom`, `/pose` and `/imu` the truth, which the bench records beside
them and the summary measures the flight by. Without the key the outputs are the truth, as before.
The keys of a mapping are the world node's `imu_*` and `odometry_*` parameters without the prefix
(`hexa_dynamics.physics.world_parameters`), which validate them once more.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import fields
from typing import Any

from hexa_dynamics.physics.sensors import ImuNoise, OdometryNoise
from hexa_dynamics.physics.world_parameters import WorldParameters

SENSOR_KEYS = {'imu', 'odometry', 'seed'}
INSTRUMENTS = {'imu': ImuNoise, 'odometry': OdometryNoise}
NOISELESS = {'imu': {f.name: 0.0 for f in fields(ImuNoise) if not f.name.endswith('correlation_time')},
             'odometry': {name: 0.0 for name in ('position_sigma', 'velocity_sigma', 'attitude_sigma', 'rate_sigma')}}


def parse_sensors(value: Any, fail: Callable[[str], Exception]) -> dict[str, Any]:
    """The world's sensor parameters for a scenario's `sensors:` value ({} when there is none)."""
    if value is None:
        return {}
    if not isinstance(value, dict) or set(value) - SENSOR_KEYS:
        unknown = sorted(set(value) - SENSOR_KEYS) if isinstance(value, dict) else []
        raise fail(f'sensors must be a mapping of {sorted(SENSOR_KEYS)}' + (f'; unknown {unknown[0]!r}' if unknown
                                                                           else ''))
    parameters: dict[str, Any] = {'sensors': True}
    for instrument, noise in INSTRUMENTS.items():
        given = value.get(instrument, 'default')
        known = {f.name for f in fields(noise)}
        if given == 'none':
            given = NOISELESS[instrument]
        elif given == 'default':
            given = {}
        elif not isinstance(given, dict) or set(given) - known:
            raise fail(f'sensors: {instrument} must be default, none or a mapping of {sorted(known)}, got {given!r}')
        parameters.update({f'{instrument}_{name}': figure for name, figure in given.items()})
    seed = value.get('seed', 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed <= 2 ** 62:
        raise fail(f'sensors: seed must be a whole number in [0, 2^62], got {seed!r}')
    parameters['sensor_seed'] = seed
    try:
        WorldParameters(**parameters)
    except (TypeError, ValueError) as error:
        raise fail(f'sensors: {error}') from None
    return parameters
