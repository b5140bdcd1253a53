"""The air a vehicle flies in: a mean wind, discrete gusts and Dryden turbulence, world NED.

    wind(t) = mean + Σ gusts + R_turbulence→NED (u, v, w)

One `WindField` per vehicle, advanced once a physics step (the wind it returns is held over
that RK4 step). Frames: the core's world NED, m/s; ROS gives and shows ENU at the boundary.

Gusts are MIL-F-8785C's discrete 1-cosine gust: with x the distance the vehicle has flown
through the air since the gust's start time (the airspeed integrated, at least the airspeed
floor, so that a hovering vehicle meets it too),

    v(x) = 0 (x < 0),  A/2 (1 - cos(π x / d)) (0 <= x <= d),  A (x > d)

and, if `hold` is finite, the mirror image back to 0, beginning `hold` seconds after its start
(or once it is at full amplitude, if that is later).

Turbulence (`turbulence`) is along the turbulence axes of MIL-F-8785C's low-altitude form: u
along the mean wind's horizontal direction (north when there is none), v to its right, w down.
Each vehicle's stream is its own: seeded from the world's seed and the vehicle's namespace
(`vehicle_stream`), so a vehicle added, removed or renamed changes no other vehicle's air (the
world gives an Euler shadow the stream of the vehicle whose commands it flies).
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from hexa_common.core.rotations import Vector3
from hexa_dynamics.physics.compiled_turbulence import CompiledDrydenTurbulence
from hexa_dynamics.physics.turbulence import TURBULENCE_LEVELS

_ZERO3: Vector3 = (0.0, 0.0, 0.0)
MAX_WIND = 60.0  # m/s, per component of the mean and of a gust amplitude: beyond a hurricane's
# The air a compiled kernel can fly itself (`WindField.kernel_figures`), in the order of rk4_kernels.h's
# HEXA_AIR_FIGURES, which compiled_model holds this against at import.
KERNEL_FIGURES = ('mean_north', 'mean_east', 'mean_down', 'axis_cos', 'axis_sin', 'wind_at_20ft', 'airspeed_floor')


@dataclass(frozen=True)
class Gust:
    """One 1-cosine gust."""

    start: float  # s of sim time
    amplitude: Vector3  # m/s, world NED
    length: float  # m, the gradient distance d
    hold: float = math.inf  # s at full amplitude before it goes back down (inf: it stays)

    def __post_init__(self) -> None:
        if not (self.start >= 0.0 and math.isfinite(self.start)):
            raise ValueError(f'a gust starts at a finite time >= 0 s, got {self.start!r}')
        if len(self.amplitude) != 3 or not all(math.isfinite(a) and abs(a) <= MAX_WIND for a in self.amplitude):
            raise ValueError(f'a gust amplitude is 3 components within ±{MAX_WIND:g} m/s, got {self.amplitude!r}')
        if not (self.length > 0.0 and math.isfinite(self.length)):
            raise ValueError(f'a gust length is a finite distance > 0 m, got {self.length!r}')
        if not self.hold > 0.0:
            raise ValueError(f'a gust holds for a time > 0 s (or inf), got {self.hold!r}')


@dataclass(frozen=True)
class WindSettings:
    """The wind of a world: every vehicle in it gets the same mean and gusts, and its own turbulence."""

    mean: Vector3 = _ZERO3  # m/s, world NED
    turbulence: float = 0.0  # m/s, W20 (the wind at 20 ft); 0 = none; see TURBULENCE_LEVELS
    airspeed_floor: float = 1.0  # m/s: the least airspeed the frozen-turbulence and gust distances use
    seed: int = 0
    gusts: tuple[Gust, ...] = field(default=())

    def __post_init__(self) -> None:
        if len(self.mean) != 3 or not all(math.isfinite(m) and abs(m) <= MAX_WIND for m in self.mean):
            raise ValueError(f'the mean wind is 3 components within ±{MAX_WIND:g} m/s, got {self.mean!r}')
        if not (0.0 <= self.turbulence <= 2.0 * TURBULENCE_LEVELS['severe']):
            raise ValueError(f'turbulence (W20) must be within [0, {2.0 * TURBULENCE_LEVELS["severe"]:.1f}] m/s, '
                             f'got {self.turbulence!r}')
        if not (0.1 <= self.airspeed_floor <= 100.0):
            raise ValueError(f'the airspeed floor must be within [0.1, 100] m/s, got {self.airspeed_floor!r}')
        if not 0 <= self.seed < 2 ** 63:
            raise ValueError(f'the seed must be an integer in [0, 2^63), got {self.seed!r}')

    @property
    def still(self) -> bool:
        """No wind at all: the world skips the field, and states are those of a world without one."""
        return self.mean == _ZERO3 and self.turbulence == 0.0 and not self.gusts


def turbulence_level(value: str | float) -> float:
    """W20 in m/s for 'light', 'moderate', 'severe' or a number of m/s."""
    if isinstance(value, str):
        if value not in TURBULENCE_LEVELS:
            raise ValueError(f'turbulence must be one of {sorted(TURBULENCE_LEVELS)} or W20 in m/s, got {value!r}')
        return TURBULENCE_LEVELS[value]
    return float(value)


def vehicle_stream(seed: int, namespace: str) -> np.random.Generator:
    """The random stream of one vehicle: from the seed and its namespace only."""
    key = int.from_bytes(hashlib.sha256(namespace.encode()).digest()[:8], 'little')
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed, spawn_key=(key,))))


def gust_profile(distance: float, length: float) -> float:
    """The 1-cosine rise, 0 to 1, over `distance` m into a gust of gradient distance `length` m."""
    if distance <= 0.0:
        return 0.0
    if distance >= length:
        return 1.0
    return 0.5 * (1.0 - math.cos(math.pi * distance / length))


class WindField:
    """The wind one vehicle feels, a step at a time."""

    def __init__(self, settings: WindSettings, namespace: str, height: float = 0.0) -> None:
        self.settings = settings
        # Stepped in C: the reference DrydenTurbulence's numbers bit for bit, a tenth of its time.
        self._turbulence = (CompiledDrydenTurbulence(settings.turbulence, settings.airspeed_floor,
                                                     vehicle_stream(settings.seed, namespace), height)
                            if settings.turbulence > 0.0 else None)
        north, east, _ = settings.mean
        heading = math.atan2(east, north) if (north or east) else 0.0
        self._axes = (math.cos(heading), math.sin(heading))  # u along the mean wind, horizontally
        self._distance = [0.0] * len(settings.gusts)  # flown through the air since each gust began, m
        self._fall = [0.0] * len(settings.gusts)  # since each gust began to fall back, m
        # The wind of the current step, m/s NED; before the first, the mean and the turbulence where it starts.
        self.wind: Vector3 = settings.mean if self._turbulence is None else self._with_turbulence(
            list(settings.mean), self._turbulence.current(height))
        # A mean wind and compiled turbulence without gusts, as KERNEL_FIGURES, for a kernel that steps both this
        # air and the vehicle (`cores.advance_in_air`); None for other air (a gust's distance is Python's, step by
        # step, and so is the reference turbulence.py's, which tests fly in place of the compiled one).
        batchable = hasattr(self._turbulence, 'kernel_draws') and not settings.gusts
        self.kernel_figures: np.ndarray | None = np.array(
            [*settings.mean, *self._axes, settings.turbulence, settings.airspeed_floor]) if batchable else None

    @property
    def steady(self) -> bool:
        """The mean wind alone, no turbulence and no gust: the same wind at every step."""
        return self._turbulence is None and not self.settings.gusts

    @property
    def turbulence(self) -> CompiledDrydenTurbulence | None:
        return self._turbulence

    def step(self, time: float, height: float, velocity: Sequence[float], dt: float) -> Vector3:
        """The wind (m/s, NED) over the step from `time` to `time + dt`, for a vehicle at `height` m above
        ground moving at `velocity` (m/s, NED) at its start."""
        settings = self.settings
        (vx, vy, vz), (wx, wy, wz) = velocity, self.wind
        airspeed = math.sqrt((vx - wx) ** 2 + (vy - wy) ** 2 + (vz - wz) ** 2)  # sum()'s terms, in its order
        speed = max(airspeed, settings.airspeed_floor)
        wind = list(settings.mean)
        for k, gust in enumerate(settings.gusts):
            if time < gust.start:
                continue
            rise = gust_profile(self._distance[k], gust.length)
            if time >= gust.start + gust.hold and rise == 1.0:
                rise = 1.0 - gust_profile(self._fall[k], gust.length)
                self._fall[k] += speed * dt
            self._distance[k] += speed * dt
            for axis in range(3):
                wind[axis] += rise * gust.amplitude[axis]
        self.wind = (wind[0], wind[1], wind[2]) if self._turbulence is None else self._with_turbulence(
            wind, self._turbulence.step(height, airspeed, dt))
        return self.wind

    def _with_turbulence(self, wind: list[float], turbulence: tuple[float, float, float]) -> Vector3:
        """wind (NED) plus the turbulence velocities (u, v, w), turned from the turbulence axes."""
        u, v, w = turbulence
        c, s = self._axes
        return (wind[0] + (c * u - s * v), wind[1] + (s * u + c * v), wind[2] + w)
