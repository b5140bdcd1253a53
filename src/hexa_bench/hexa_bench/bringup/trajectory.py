"""A scenario's `trajectory:` key: a smooth reference the controller flies, sent whole before t = 0.

    trajectory:
      figure_eight: {t: 3.0, half_width: 2.0, speed: 2.0, laps: 2, ramp: 2.0}
      feed_forward: true          # false: the points carry positions only (no velocity, acceleration)

The eight is flown about the setpoint in force at `t` (its position, ENU offset from the start,
and its heading); `t` is the sim time its time 0 is at. `hexa_suite` sends it to each controlled
vehicle as one trajectory_msgs/MultiDOFJointTrajectory on `command/trajectory`, the bench records it
beside the flight, and the summary measures the error against it (`tracking_rms_m`, over the
trajectory). The shape is `hexa_common.core.references.figure_eight`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from hexa_bench.bringup.values import number
from hexa_common.core.references import figure_eight, figure_eight_duration
from hexa_common.core.trajectory import Trajectory

TRAJECTORY_KEYS = {'figure_eight', 'feed_forward'}
FIGURE_EIGHT_KEYS = {'t': (0.0, 3600.0), 'half_width': (0.1, 100.0), 'speed': (0.1, 20.0), 'laps': (0.25, 100.0),
                     'ramp': (0.0, 30.0)}  # (smallest, largest): s, m, m/s, laps, s
FIGURE_EIGHT_DEFAULTS = {'laps': 1.0, 'ramp': 2.0}


@dataclass(frozen=True)
class ScenarioTrajectory:
    """The reference of a scenario: ENU offsets from the vehicle's start, its time 0 at `t`."""

    t: float  # s of sim time
    trajectory: Trajectory  # ENU, m offsets from the vehicle's start; yaw ENU, rad
    description: str  # what it is, for the summary and figures

    @property
    def end(self) -> float:
        """s of sim time: its last point."""
        return self.t + self.trajectory.duration


def parse_trajectory(value: Any, duration: float, held_at: Callable[[float], tuple[Sequence[float], float]],
                     fail: Callable[[str], Exception]) -> ScenarioTrajectory | None:
    """A scenario's trajectory (None without the key); held_at(t) is the setpoint's (position, yaw) at t."""
    if value is None:
        return None
    if not isinstance(value, dict) or set(value) - TRAJECTORY_KEYS or 'figure_eight' not in value:
        raise fail(f'trajectory must be a mapping with figure_eight and optionally feed_forward; known keys: '
                   f'{sorted(TRAJECTORY_KEYS)}')
    feed_forward = value.get('feed_forward', True)
    if not isinstance(feed_forward, bool):
        raise fail(f'trajectory: feed_forward must be true or false, got {feed_forward!r}')
    eight = value['figure_eight']
    if not isinstance(eight, dict) or set(eight) - set(FIGURE_EIGHT_KEYS) or not {'t', 'half_width', 'speed'} <= set(
            eight):
        raise fail(f'trajectory: figure_eight takes t, half_width, speed and optionally laps, ramp; got {eight!r}')
    settings = {**FIGURE_EIGHT_DEFAULTS}
    for key, (low, high) in FIGURE_EIGHT_KEYS.items():
        if key in eight:
            settings[key] = number(eight[key], f'trajectory: figure_eight: {key}', fail, high)
            if not low <= settings[key] <= high:
                raise fail(f'trajectory: figure_eight: {key} must be in [{low:g}, {high:g}], got {eight[key]!r}')
    t = settings.pop('t')
    length = figure_eight_duration(settings['half_width'], settings['speed'], settings['laps'], settings['ramp'])
    if t + length > duration:
        raise fail(f'trajectory: the figure-eight flies from {t:g} s for {length:.2f} s, past duration = '
                   f'{duration:g} s')
    if 2.0 * settings['ramp'] > length:
        raise fail(f'trajectory: figure_eight: ramps of {settings["ramp"]:g} s do not fit its {length:.2f} s')
    center, yaw = held_at(t)
    trajectory = figure_eight(settings['half_width'], settings['speed'], settings['laps'], settings['ramp'],
                              center=tuple(center), yaw=yaw, feed_forward=feed_forward)  # type: ignore[arg-type]
    return ScenarioTrajectory(t, trajectory, (
        f'figure-eight ±{settings["half_width"]:g} m at up to {settings["speed"]:g} m/s, {settings["laps"]:g} lap(s) '
        f'from {t:g} s, {"with" if feed_forward else "without"} feed-forward'))
