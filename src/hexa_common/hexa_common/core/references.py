"""Smooth references to fly: a figure-eight that starts and ends at rest, as a `Trajectory`.

Pure Python. The eight is Gerono's lemniscate, x = a sin φ, y = (a / 2) sin 2φ, about the
start point (where φ = 0, the crossing), so a vehicle hovering there flies it without a jump.
Its phase rate φ' rises from 0 to its cruise value along a quintic smoothstep over `ramp`
seconds and falls again before the end, so the reference's velocity, acceleration and jerk are
continuous and zero at both ends; the fastest point is the crossing, at a φ'√2 = `speed`.
Velocity and acceleration are exact derivatives (chain rule through φ), sampled every
`interval` seconds; `Trajectory` interpolates between samples with quintics that meet them.
"""

from __future__ import annotations

import math

from hexa_common.core.trajectory import Trajectory, TrajectoryPoint

FIGURE_EIGHT_INTERVAL = 0.02  # s between samples: 50 Hz, as trajectory generators send them


def figure_eight_duration(half_width: float, speed: float, laps: float, ramp: float) -> float:
    """s from rest to rest: the ramps cover half their time at cruise phase rate each."""
    cruise = speed / (half_width * math.sqrt(2.0))  # rad/s of φ
    return 2.0 * math.pi * laps / cruise + ramp


def figure_eight(half_width: float, speed: float, laps: float = 1.0, ramp: float = 2.0, *,
                 center: tuple[float, float, float] = (0.0, 0.0, 0.0), yaw: float = 0.0,
                 interval: float = FIGURE_EIGHT_INTERVAL, feed_forward: bool = True) -> Trajectory:
    """A figure-eight `half_width` m either side of `center` along x, `half_width` / 2 along y,
    fastest `speed` m/s, `laps` times round, in the plane z = center's; heading held at `yaw`.

    Without feed_forward the points carry positions only (what a position-only sender gives)."""
    if not (half_width > 0.0 and speed > 0.0 and laps > 0.0 and ramp >= 0.0 and interval > 0.0):
        raise ValueError('figure_eight needs half_width, speed, laps and interval > 0 and ramp >= 0, got '
                         f'{half_width}, {speed}, {laps}, {interval}, {ramp}')
    cruise = speed / (half_width * math.sqrt(2.0))
    duration = figure_eight_duration(half_width, speed, laps, ramp)
    if 2.0 * ramp > duration:
        raise ValueError(f'figure_eight: ramps of {ramp} s each do not fit {laps} laps at {speed} m/s')
    samples = max(1, math.ceil(duration / interval - 1e-9))
    points = []
    for k in range(samples + 1):
        t = min(k * interval, duration)
        phase, rate, rate_dot = _phase(t, cruise, ramp, duration)
        a = half_width
        sin1, cos1, sin2, cos2 = math.sin(phase), math.cos(phase), math.sin(2.0 * phase), math.cos(2.0 * phase)
        position = (center[0] + a * sin1, center[1] + 0.5 * a * sin2, center[2])
        if not feed_forward:
            points.append(TrajectoryPoint(t, position, yaw))
            continue
        d1 = (a * cos1, a * cos2, 0.0)  # dp/dφ
        d2 = (-a * sin1, -2.0 * a * sin2, 0.0)  # d²p/dφ²
        velocity = tuple(d * rate for d in d1)
        acceleration = tuple(dd * rate * rate + d * rate_dot for d, dd in zip(d1, d2))
        points.append(TrajectoryPoint(t, position, yaw, velocity, acceleration, 0.0))  # type: ignore[arg-type]
    return Trajectory(tuple(points))


def _phase(t: float, cruise: float, ramp: float, duration: float) -> tuple[float, float, float]:
    """φ, φ' and φ'' at t: a smoothstep up over [0, ramp], cruise, a smoothstep down over the last ramp."""
    if ramp == 0.0:
        return cruise * t, cruise, 0.0
    up = min(t, ramp) / ramp
    phase = cruise * ramp * _smoothstep_integral(up)
    if t < ramp:
        return phase, cruise * _smoothstep(up), cruise * _smoothstep_slope(up) / ramp
    cruise_end = duration - ramp
    phase += cruise * (min(t, cruise_end) - ramp)
    if t <= cruise_end:
        return phase, cruise, 0.0
    down = (t - cruise_end) / ramp
    # Falling: φ' = cruise (1 - S(down)); its integral is down - ∫S.
    phase += cruise * ramp * (down - _smoothstep_integral(down))
    return phase, cruise * (1.0 - _smoothstep(down)), -cruise * _smoothstep_slope(down) / ramp


def _smoothstep(x: float) -> float:
    return x * x * x * (10.0 + x * (-15.0 + 6.0 * x))


def _smoothstep_slope(x: float) -> float:
    return 30.0 * x * x * (1.0 - x) * (1.0 - x)


def _smoothstep_integral(x: float) -> float:
    """∫_0^x S: 10/4 x⁴ - 15/5 x⁵ + 6/6 x⁶."""
    return x**4 * (2.5 + x * (-3.0 + x))
