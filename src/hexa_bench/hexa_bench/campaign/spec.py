"""Campaign files: the axes of many seeded flights, checked before anything runs.

A campaign is YAML::

    description: Each layout loses each rotor in a 2 m hover, in three winds.
    seed: 1                       # every sample's draws come from it and the sample's index
    duration: 20.0                # s of sim time per flight
    altitude: 2.0                 # m: the hover it holds
    axes:                         # a list is a grid axis; {uniform: [low, high]} is drawn per sample
      vehicle: [firefly.yaml, firefly_ppnnpn.yaml]     # hexa_common's share/config
      rotor: [1, 2, 3, 4, 5, 6]   # the rotor that fails (1-based; 0: none)
      efficiency: [0.0]           # what it keeps of its thrust (0: it stops)
      failure_time: [8.0]         # s (default: half the flight)
      wind_speed: [3.0]           # m/s, the mean wind, blowing towards wind_direction
      wind_direction: [0.0]       # deg, ENU: 0 towards east, 90 towards north
      turbulence: [none, light, moderate]   # MIL-F-8785C, or W20 in m/s
      offset: {uniform: [-0.3, 0.3]}        # m: the start, off the hover point on each horizontal axis
      repeats: 20                 # samples per grid cell, each drawn and seeded on its own
    metrics: [held, altitude_loss_m, recovery_time_s]  # the report's columns (the table has them all)

Samples are the grid in row-major order of the axes as written, `repeats` each; sample i's random
draws and its turbulence seed come from (seed, i) alone, so a sample is the same flight whichever
worker flies it, in whatever order. Errors name the file and the key.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from hexa_bench.bringup.values import number
from hexa_bench.campaign.flight import METRIC_COLUMNS
from hexa_dynamics.physics.turbulence import TURBULENCE_LEVELS
from hexa_dynamics.physics.wind import turbulence_level

KEYS = {'description', 'seed', 'duration', 'altitude', 'axes', 'metrics', 'crash_tilt_deg'}
AXES = {  # name: (default, smallest, largest); a string axis has no range
    'vehicle': ('firefly.yaml', None, None),
    'rotor': (0, 0, 12),
    'efficiency': (0.0, 0.0, 1.0),
    'failure_time': (8.0, 0.0, 3600.0),
    'wind_speed': (0.0, 0.0, 30.0),
    'wind_direction': (0.0, -360.0, 360.0),
    'turbulence': ('none', 0.0, 2.0 * TURBULENCE_LEVELS['severe']),
    'offset': (0.0, -10.0, 10.0),
}
METRICS = METRIC_COLUMNS
MAX_SAMPLES = 1_000_000


class CampaignError(ValueError):
    """A campaign that cannot be flown; the message names the file and the key."""


@dataclass(frozen=True)
class Sample:
    """One flight of a campaign: its index and every axis value, drawn."""

    index: int
    values: Mapping[str, Any]  # axis name -> value (vehicle: a file name; turbulence: W20 in m/s)
    seed: int  # the flight's turbulence seed, from the campaign's seed and the index


@dataclass(frozen=True)
class Campaign:
    name: str
    description: str
    seed: int
    duration: float  # s
    altitude: float  # m
    crash_tilt_deg: float
    grid: Mapping[str, tuple[Any, ...]]  # axis -> values, in file order
    draws: Mapping[str, tuple[float, float]]  # axis -> (low, high), drawn uniformly per sample
    repeats: int
    metrics: tuple[str, ...]
    source: Path | None = None
    vehicles: tuple[str, ...] = field(default=())

    @property
    def size(self) -> int:
        return math.prod(len(v) for v in self.grid.values()) * self.repeats

    def samples(self) -> Iterator[Sample]:
        """Every sample, in index order."""
        names = list(self.grid)
        cells = itertools.product(*(self.grid[n] for n in names))
        index = 0
        for cell in cells:
            for _ in range(self.repeats):
                yield self.sample(index, dict(zip(names, cell)))
                index += 1

    def sample(self, index: int, cell: Mapping[str, Any]) -> Sample:
        rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence(self.seed, spawn_key=(index,))))
        values = dict(cell)
        for name, (low, high) in self.draws.items():
            values[name] = float(rng.uniform(low, high))
        return Sample(index, values, int(rng.integers(0, 2 ** 62)))


def load(path: Path) -> Campaign:
    """Parse and check one campaign file."""
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as error:
        raise CampaignError(f'{path}: cannot read: {error}') from None
    except yaml.YAMLError as error:
        raise CampaignError(f'{path}: not valid YAML: {getattr(error, "problem", error)}') from None

    def fail(message: str) -> CampaignError:
        return CampaignError(f'{path}: {message}')

    if not isinstance(data, dict) or set(data) - KEYS or 'axes' not in data:
        unknown = sorted(set(data) - KEYS) if isinstance(data, dict) else []
        raise fail(f'a campaign is a mapping of {sorted(KEYS)} with axes' + (f'; unknown {unknown[0]!r}' if unknown
                                                                               else ''))
    seed = data.get('seed', 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed <= 2 ** 62:
        raise fail(f'seed must be a whole number in [0, 2^62], got {seed!r}')
    duration = number(data.get('duration', 20.0), 'duration', fail, 3600.0)
    altitude = number(data.get('altitude', 2.0), 'altitude', fail, 1000.0)
    crash_tilt = number(data.get('crash_tilt_deg', 80.0), 'crash_tilt_deg', fail, 180.0)
    if duration <= 0.0 or altitude <= 0.5 or crash_tilt <= 0.0:
        raise fail(f'duration must be > 0 s, altitude > 0.5 m and crash_tilt_deg > 0, got {duration}, {altitude}, '
                   f'{crash_tilt}')
    axes = data['axes']
    if not isinstance(axes, dict) or set(axes) - set(AXES) - {'repeats'}:
        unknown = sorted(set(axes) - set(AXES) - {'repeats'}) if isinstance(axes, dict) else []
        raise fail(f'axes must be a mapping of {sorted(AXES)} and repeats' + (f'; unknown {unknown[0]!r}' if unknown
                                                                                else ''))
    repeats = axes.get('repeats', 1)
    if isinstance(repeats, bool) or not isinstance(repeats, int) or not 1 <= repeats <= 100_000:
        raise fail(f'axes: repeats must be a whole number in [1, 100000], got {repeats!r}')
    grid: dict[str, tuple[Any, ...]] = {}
    draws: dict[str, tuple[float, float]] = {}
    for name, (default, low, high) in AXES.items():
        given = axes.get(name, [duration / 2.0 if name == 'failure_time' else default])
        if isinstance(given, dict):
            if set(given) != {'uniform'} or name in ('vehicle', 'rotor', 'turbulence'):
                raise fail(f'axes: {name} takes a list of values' + ('' if name in ('vehicle', 'rotor', 'turbulence')
                                                                      else ' or {uniform: [low, high]}'))
            bounds = given['uniform']
            if not isinstance(bounds, list) or len(bounds) != 2:
                raise fail(f'axes: {name}: uniform takes [low, high], got {bounds!r}')
            lo, hi = (_value(name, v, low, high, fail) for v in bounds)
            if not lo <= hi:
                raise fail(f'axes: {name}: uniform [low, high] needs low <= high, got {bounds!r}')
            draws[name] = (lo, hi)
            continue
        if not isinstance(given, list) or not given:
            raise fail(f'axes: {name} must be a non-empty list, got {given!r}')
        grid[name] = tuple(_value(name, v, low, high, fail) for v in given)
    metrics = data.get('metrics', list(METRICS))
    if not isinstance(metrics, list) or not metrics or set(metrics) - set(METRICS):
        raise fail(f'metrics must be a list of {list(METRICS)}, got {metrics!r}')
    campaign = Campaign(path.stem, str(data.get('description', '')), seed, duration, altitude, crash_tilt, grid,
                        draws, repeats, tuple(metrics), path, tuple(grid['vehicle']))
    if campaign.size > MAX_SAMPLES:
        raise fail(f'{campaign.size} samples: more than {MAX_SAMPLES}')
    for t in (*grid.get('failure_time', ()), *draws.get('failure_time', ())):
        if t >= duration:
            raise fail(f'axes: failure_time {t:g} s is not within the {duration:g} s flight')
    return campaign


def _value(name: str, value: Any, low: float | None, high: float | None, fail: Any) -> Any:
    if name == 'vehicle':
        if not isinstance(value, str) or not value.endswith('.yaml') or '/' in value:
            raise fail(f"axes: vehicle takes file names of hexa_common's config, such as 'firefly.yaml', got {value!r}")
        return value
    if name == 'turbulence':  # a level's name as the scenario's wind: reads it, none for still air, else W20 in m/s
        try:
            if isinstance(value, bool) or not isinstance(value, (str, int, float)):
                raise TypeError
            value = 0.0 if value == 'none' else turbulence_level(value)
        except (TypeError, ValueError):
            raise fail(f'axes: turbulence takes none, light, moderate, severe or W20 in m/s, got {value!r}') from None
    if name == 'rotor':
        if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
            raise fail(f'axes: rotor takes rotor numbers from 1 (0: none fails), got {value!r}')
        return value
    result = number(value, f'axes: {name}', fail)
    if not low <= result <= high:
        raise fail(f'axes: {name} must be in [{low:g}, {high:g}], got {value!r}')
    return result
