"""A reference trajectory: timed points of position, velocity, acceleration and yaw, sampled at any time.

Pure Python, no rclpy, and frame-agnostic: whoever holds one says which frame its vectors are in
(the controller's core holds NED, the suite ENU). It is what a `trajectory_msgs/MultiDOFJointTrajectory`
carries, and the controller and the flight summary sample the same one, so "where the vehicle should
be at t" has one answer.

Between two points the position is the one polynomial that meets both points' position, velocity and
acceleration (a quintic Hermite) when the points carry all three, their position and velocity (a cubic)
when they carry velocities only, and a straight line when they carry positions only. The velocity and
acceleration of a sample are that polynomial's derivatives, and are given only as far as the points
carried them: from positions alone no feed-forward is made up. Yaw turns the short way between points,
its rate is the points' own where given. Before the first point the first is held, after the last the
last, at rest (velocity and acceleration zero, as the trajectory ends).
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass, field

from hexa_common.core.rotations import Vector3

MAX_POINTS = 100_000  # a trajectory longer than this is refused: at 50 Hz, more than half an hour


@dataclass(frozen=True)
class TrajectoryPoint:
    """One point of a trajectory, `time` after its start."""

    time: float  # s from the trajectory's start
    position: Vector3  # m
    yaw: float = 0.0  # rad, heading in the holder's world frame
    velocity: Vector3 | None = None  # m/s, world frame; None: not given
    acceleration: Vector3 | None = None  # m/s^2, world frame; None: not given
    yaw_rate: float | None = None  # rad/s about the world's vertical axis; None: not given


@dataclass(frozen=True)
class ReferenceSample:
    """Where to be at one time, and how fast it moves (None: the trajectory does not say)."""

    position: Vector3  # m
    yaw: float  # rad
    velocity: Vector3 | None  # m/s
    acceleration: Vector3 | None  # m/s^2
    yaw_rate: float | None  # rad/s


class TrajectoryError(ValueError):
    """A trajectory that cannot be flown; the message says which point and why."""


@dataclass(frozen=True)
class Trajectory:
    """Points in strictly increasing time, all carrying the same kinds of value."""

    points: tuple[TrajectoryPoint, ...]
    _times: tuple[float, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        points = self.points
        if not points:
            raise TrajectoryError('a trajectory needs at least one point')
        if len(points) > MAX_POINTS:
            raise TrajectoryError(f'{len(points)} points: more than {MAX_POINTS}')
        first = points[0]
        kinds = (first.velocity is not None, first.acceleration is not None, first.yaw_rate is not None)
        if kinds[1] and not kinds[0]:
            raise TrajectoryError('point 0 gives an acceleration without a velocity')
        previous = -math.inf
        for index, point in enumerate(points):
            if (point.velocity is not None, point.acceleration is not None, point.yaw_rate is not None) != kinds:
                raise TrajectoryError(f'point {index} does not carry the same values as point 0 (velocity, '
                                      'acceleration, yaw rate: all points or none)')
            values = (point.time, *point.position, point.yaw, *(point.velocity or ()), *(point.acceleration or ()),
                      *((point.yaw_rate,) if point.yaw_rate is not None else ()))
            if not all(math.isfinite(v) for v in values):
                raise TrajectoryError(f'point {index} has a value that is not finite: {values!r}')
            if point.time <= previous or point.time < 0.0:
                raise TrajectoryError(f'point {index}: time {point.time!r} s is not after the point before '
                                      f'({previous!r} s) and at or after 0')
            previous = point.time
        object.__setattr__(self, '_times', tuple(p.time for p in points))

    @property
    def duration(self) -> float:
        """s, from the trajectory's start to its last point."""
        return self.points[-1].time

    @property
    def feeds_forward(self) -> bool:
        """Whether the points carry velocities (and so a sample's velocity is given)."""
        return self.points[0].velocity is not None

    def sample(self, t: float) -> ReferenceSample:
        """The reference t seconds after the trajectory's start."""
        points = self.points
        index = bisect.bisect_right(self._times, t)
        if index == 0 or index == len(points):
            held = points[0] if index == 0 else points[-1]
            at_rest = (0.0, 0.0, 0.0)
            return ReferenceSample(held.position, held.yaw, at_rest if held.velocity is not None else None,
                                   at_rest if held.acceleration is not None else None,
                                   0.0 if held.yaw_rate is not None else None)
        start, end = points[index - 1], points[index]
        h = end.time - start.time
        s = (t - start.time) / h
        axes = [_segment(start, end, axis, h, s) for axis in range(3)]
        position = (axes[0][0], axes[1][0], axes[2][0])
        velocity = (axes[0][1], axes[1][1], axes[2][1]) if start.velocity is not None else None
        acceleration = (axes[0][2], axes[1][2], axes[2][2]) if start.acceleration is not None else None
        turn = _wrap(end.yaw - start.yaw)
        yaw = _wrap(start.yaw + s * turn)
        yaw_rate = None if start.yaw_rate is None else start.yaw_rate + s * (end.yaw_rate - start.yaw_rate)
        return ReferenceSample(position, yaw, velocity, acceleration, yaw_rate)


def _segment(start: TrajectoryPoint, end: TrajectoryPoint, axis: int, h: float,
             s: float) -> tuple[float, float, float]:
    """Position, velocity and acceleration along one axis at s in [0, 1) of a segment h seconds long."""
    p0, p1 = start.position[axis], end.position[axis]
    if start.velocity is None or end.velocity is None:
        return p0 + s * (p1 - p0), (p1 - p0) / h, 0.0
    c0, c1 = p0, h * start.velocity[axis]
    v1 = h * end.velocity[axis]
    if start.acceleration is None or end.acceleration is None:
        c2 = 3.0 * (p1 - p0) - 2.0 * c1 - v1
        c3 = 2.0 * (p0 - p1) + c1 + v1
        c4 = c5 = 0.0
    else:
        # The quintic with p, p', p'' of both ends, in s = (t - t0) / h: c0..c2 from the start, and
        # c3..c5 from what the end still needs of position (gap), slope (bend) and curvature (curl).
        c2 = 0.5 * h * h * start.acceleration[axis]
        gap, bend, curl = p1 - c0 - c1 - c2, v1 - c1 - 2.0 * c2, h * h * end.acceleration[axis] - 2.0 * c2
        c3 = 10.0 * gap - 4.0 * bend + 0.5 * curl
        c4 = -15.0 * gap + 7.0 * bend - curl
        c5 = 6.0 * gap - 3.0 * bend + 0.5 * curl
    position = c0 + s * (c1 + s * (c2 + s * (c3 + s * (c4 + s * c5))))
    slope = c1 + s * (2.0 * c2 + s * (3.0 * c3 + s * (4.0 * c4 + s * 5.0 * c5)))
    curvature = 2.0 * c2 + s * (6.0 * c3 + s * (12.0 * c4 + s * 20.0 * c5))
    return position, slope / h, curvature / (h * h)


def _wrap(angle: float) -> float:
    """The angle in (-π, π]."""
    wrapped = math.remainder(angle, 2.0 * math.pi)
    return math.pi if wrapped == -math.pi else wrapped
