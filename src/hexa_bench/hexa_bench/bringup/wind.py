"""A scenario's `wind:` key: the air of the world it flies in, checked before anything starts.

    wind:
      mean: [3.0, 0.0, 0.0]       # m/s, ENU (east, north, up)
      turbulence: light           # light | moderate | severe | W20 in m/s (MIL-F-8785C), 0 = none
      seed: 7                     # each vehicle's turbulence stream comes from it and its namespace
      gusts:                      # MIL-F-8785C 1-cosine gusts
        - {t: 5.0, amplitude: [0.0, 4.0, 0.0], length: 10.0, hold: 2.0}   # s, m/s ENU, m, s (omit: it stays)
      airspeed_floor: 1.0         # m/s, the least airspeed the turbulence and gust distances use

Any `wind:` (even `wind: {}`) models the air: the vehicles feel their aerodynamics (drag of body
and rotors); without the key the air is still and unmodelled, as in every scenario before it.
The result is the world node's parameters (`hexa_dynamics.physics.world_parameters`, `wind_*`),
which validate it once more, as they would a `ros2 param set`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from hexa_bench.bringup.values import number, vector
from hexa_dynamics.physics.wind import MAX_WIND, turbulence_level
from hexa_dynamics.physics.world_parameters import WorldParameters

WIND_KEYS = {'mean', 'turbulence', 'seed', 'gusts', 'airspeed_floor'}
GUST_KEYS = {'t', 'amplitude', 'length', 'hold'}


def parse_wind(value: Any, duration: float, fail: Callable[[str], Exception]) -> dict[str, Any]:
    """The world's wind parameters for a scenario's `wind:` value ({} when there is none)."""
    if value is None:
        return {}
    if not isinstance(value, dict) or set(value) - WIND_KEYS:
        unknown = sorted(set(value) - WIND_KEYS) if isinstance(value, dict) else []
        raise fail(f'wind must be a mapping of {sorted(WIND_KEYS)}' + (f'; unknown {unknown[0]!r}' if unknown else ''))
    mean = vector(value.get('mean', [0.0, 0.0, 0.0]), 'wind: mean', fail, MAX_WIND, ' m/s')
    parameters: dict[str, Any] = {'wind': True, 'wind_mean': list(mean)}
    turbulence = value.get('turbulence', 0.0)
    try:
        parameters['wind_turbulence'] = turbulence_level(turbulence) if not isinstance(turbulence, bool) else None
    except (TypeError, ValueError):
        parameters['wind_turbulence'] = None
    if parameters['wind_turbulence'] is None or not math.isfinite(parameters['wind_turbulence']):
        raise fail(f'wind: turbulence must be light, moderate, severe or W20 in m/s, got {turbulence!r}')
    seed = value.get('seed', 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed <= 2 ** 62:
        raise fail(f'wind: seed must be a whole number in [0, 2^62], got {seed!r}')
    parameters['wind_seed'] = seed
    if 'airspeed_floor' in value:
        parameters['wind_airspeed_floor'] = number(value['airspeed_floor'], 'wind: airspeed_floor', fail)
    gusts = value.get('gusts', [])
    if not isinstance(gusts, list):
        raise fail(f'wind: gusts must be a list of {sorted(GUST_KEYS)} mappings, got {gusts!r}')
    flat: list[float] = []
    for index, gust in enumerate(gusts):
        name = f'wind: gust {index + 1}'
        if not isinstance(gust, dict) or set(gust) - GUST_KEYS or not {'t', 'amplitude', 'length'} <= set(gust):
            raise fail(f'{name} must be a mapping with t, amplitude and length (and hold), got {gust!r}')
        start = number(gust['t'], f'{name}: t', fail)
        if not 0.0 <= start < duration:
            raise fail(f'{name}: t must be within the flight, [0, {duration:g}) s, got {start!r}')
        hold = number(gust.get('hold', 0.0), f'{name}: hold', fail)
        if hold < 0.0:
            raise fail(f'{name}: hold must be >= 0 s (0 or left out: the gust stays), got {hold!r}')
        flat += [start, *vector(gust['amplitude'], f'{name}: amplitude', fail, MAX_WIND, ' m/s'),
                 number(gust['length'], f'{name}: length', fail), hold]
    parameters['wind_gusts'] = flat
    try:
        WorldParameters(**parameters)
    except ValueError as error:
        raise fail(f'wind: {error}') from None
    return parameters
