"""Trajectories against closed forms: each interpolant reproduces the polynomials of its degree exactly,
and the figure-eight's velocity and acceleration are the derivatives of its positions."""

import math

import numpy as np
import pytest

from hexa_common.core.references import figure_eight, figure_eight_duration
from hexa_common.core.trajectory import Trajectory, TrajectoryError, TrajectoryPoint


def _polynomial(coefficients):
    p = np.polynomial.Polynomial(coefficients)
    return p, p.deriv(), p.deriv(2)


@pytest.mark.parametrize('degree, carries', [(1, ()), (3, ('velocity',)), (5, ('velocity', 'acceleration'))])
def test_each_interpolant_reproduces_a_polynomial_of_its_degree(degree, carries):
    rng = np.random.default_rng(degree)
    axes = [_polynomial(rng.normal(size=degree + 1)) for _ in range(3)]
    times = [0.0, 0.3, 1.1, 1.5]
    points = tuple(TrajectoryPoint(
        t, tuple(p(t) for p, _, _ in axes), 0.0,
        tuple(v(t) for _, v, _ in axes) if 'velocity' in carries else None,
        tuple(a(t) for _, _, a in axes) if 'acceleration' in carries else None) for t in times)
    trajectory = Trajectory(points)
    for t in np.linspace(0.0, 1.5, 97)[:-1]:
        sample = trajectory.sample(t)
        np.testing.assert_allclose(sample.position, [p(t) for p, _, _ in axes], rtol=0, atol=1e-12)
        if 'velocity' in carries:
            np.testing.assert_allclose(sample.velocity, [v(t) for _, v, _ in axes], rtol=0, atol=1e-11)
        else:
            assert sample.velocity is None  # no feed-forward made up from positions
        if 'acceleration' in carries:
            np.testing.assert_allclose(sample.acceleration, [a(t) for _, _, a in axes], rtol=0, atol=1e-10)


def test_outside_its_points_a_trajectory_holds_the_end_at_rest_and_yaw_turns_the_short_way():
    trajectory = Trajectory((TrajectoryPoint(1.0, (0.0, 0.0, 1.0), math.radians(170), (1.0, 0.0, 0.0),
                                             (0.0, 0.0, 0.0), 0.5),
                             TrajectoryPoint(2.0, (1.0, 0.0, 1.0), math.radians(-170), (1.0, 0.0, 0.0),
                                             (0.0, 0.0, 0.0), 0.5)))
    before, after = trajectory.sample(0.2), trajectory.sample(9.0)
    assert before.position == (0.0, 0.0, 1.0) and before.velocity == (0.0, 0.0, 0.0) and before.yaw_rate == 0.0
    assert after.position == (1.0, 0.0, 1.0) and after.acceleration == (0.0, 0.0, 0.0)
    assert math.degrees(trajectory.sample(1.5).yaw) == pytest.approx(180.0)  # through 180, not through 0


@pytest.mark.parametrize('points, says', [
    ((), 'at least one point'),
    ((TrajectoryPoint(0.0, (0, 0, 0)), TrajectoryPoint(0.0, (1, 0, 0))), 'not after'),
    ((TrajectoryPoint(0.0, (0, 0, math.nan)),), 'not finite'),
    ((TrajectoryPoint(0.0, (0, 0, 0), velocity=(0, 0, 0)), TrajectoryPoint(1.0, (1, 0, 0))), 'same values'),
    ((TrajectoryPoint(0.0, (0, 0, 0), acceleration=(0, 0, 0)),), 'without a velocity'),
])
def test_a_trajectory_that_cannot_be_flown_is_refused_with_a_reason(points, says):
    with pytest.raises(TrajectoryError, match=says):
        Trajectory(points)


def test_the_figure_eight_starts_and_ends_at_rest_and_its_feed_forward_is_its_own_derivative():
    half_width, speed, laps, ramp = 2.0, 2.0, 2.0, 2.0
    eight = figure_eight(half_width, speed, laps, ramp, center=(0.0, 0.0, 0.5))
    assert eight.duration == pytest.approx(figure_eight_duration(half_width, speed, laps, ramp))
    first, last = eight.points[0], eight.points[-1]
    for point in (first, last):
        np.testing.assert_allclose(point.position, (0.0, 0.0, 0.5), atol=1e-12)  # two whole laps: back home
        np.testing.assert_allclose(point.velocity, 0.0, atol=1e-12)
        np.testing.assert_allclose(point.acceleration, 0.0, atol=1e-12)
    times = np.array([p.time for p in eight.points])
    positions = np.array([p.position for p in eight.points])
    velocities = np.array([p.velocity for p in eight.points])
    accelerations = np.array([p.acceleration for p in eight.points])
    # Central differences of the positions: O(h²) off the exact derivatives, h = 0.02 s.
    h = np.diff(times)[1:-1]
    assert np.allclose(h, 0.02)
    np.testing.assert_allclose((positions[2:] - positions[:-2]) / 0.04, velocities[1:-1], atol=2e-3)
    np.testing.assert_allclose((velocities[2:] - velocities[:-2]) / 0.04, accelerations[1:-1], atol=3e-3)
    speeds = np.linalg.norm(velocities, axis=1)
    assert speeds.max() == pytest.approx(speed, rel=1e-4)  # at the crossing, once cruising
    assert np.abs(positions[:, 0]).max() == pytest.approx(half_width, rel=1e-6)
    assert np.abs(positions[:, 1]).max() == pytest.approx(half_width / 2, rel=1e-6)
    plain = figure_eight(half_width, speed, laps, ramp, center=(0.0, 0.0, 0.5), feed_forward=False)
    assert not plain.feeds_forward and [p.position for p in plain.points] == [tuple(p) for p in positions]
