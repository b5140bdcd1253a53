"""A trajectory in the setpoint schedule: queued by its stamp, sampled at each state's time, replaced by
what comes later, and converted from a MultiDOFJointTrajectory in ENU to the core's NED."""

import math

import pytest
from builtin_interfaces.msg import Duration
from geometry_msgs.msg import Transform, Twist
from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint

from hexa_common.core.rotations import yaw_quaternion
from hexa_common.core.trajectory import Trajectory, TrajectoryPoint
from hexa_common.ros.conversions import quaternion_to_msg, time_from_ns
from hexa_control.control.interfaces import Setpoint
from hexa_control.control.setpoints import SetpointSchedule
from hexa_control.node.conversions import InputRefusal, RefusedInputError, WorldFrames, trajectory_from_msg

S = 1_000_000_000
LINE = Trajectory((TrajectoryPoint(0.0, (0.0, 0.0, -1.0), 0.0, (1.0, 0.0, 0.0), (0.0, 0.0, 0.0), 0.0),
                   TrajectoryPoint(2.0, (2.0, 0.0, -1.0), 0.0, (1.0, 0.0, 0.0), (0.0, 0.0, 0.0), 0.0)))


def test_a_trajectory_is_sampled_from_its_stamp_and_gives_way_to_a_later_setpoint():
    schedule = SetpointSchedule()
    schedule.push(0, Setpoint((0.0, 0.0, -1.0)))
    schedule.push(3 * S, LINE)
    schedule.push(6 * S, Setpoint((5.0, 5.0, -1.0)))
    assert schedule.take_due(2 * S).velocity is None  # the hover before it
    middle = schedule.take_due(4 * S)
    assert middle.position == pytest.approx((1.0, 0.0, -1.0)) and middle.velocity == pytest.approx((1.0, 0, 0))
    held = schedule.take_due(5_500_000_000)  # past its end: its last point, at rest
    assert held.position == pytest.approx((2.0, 0.0, -1.0)) and held.velocity == (0.0, 0.0, 0.0)
    assert schedule.take_due(6 * S) == Setpoint((5.0, 5.0, -1.0))


def test_a_trajectory_stamped_zero_starts_at_the_next_state():
    schedule = SetpointSchedule()
    schedule.push(0, LINE)
    assert schedule.take_due(10 * S).position == pytest.approx((0.0, 0.0, -1.0))
    assert schedule.take_due(11 * S).position == pytest.approx((1.0, 0.0, -1.0))


def _message(points, frame='odom', stamp=3 * S):
    msg = MultiDOFJointTrajectory()
    msg.header.frame_id, msg.header.stamp = frame, time_from_ns(stamp)
    msg.joint_names = ['base_link']
    for t, position, velocity, acceleration, yaw in points:
        point = MultiDOFJointTrajectoryPoint()
        transform = Transform()
        transform.translation.x, transform.translation.y, transform.translation.z = position
        quaternion_to_msg(yaw_quaternion(yaw), transform.rotation)
        point.transforms = [transform]
        for twists, vector in ((point.velocities, velocity), (point.accelerations, acceleration)):
            if vector is not None:
                twist = Twist()
                twist.linear.x, twist.linear.y, twist.linear.z = vector
                twists.append(twist)
        whole, nanoseconds = divmod(round(t * S), S)
        point.time_from_start = Duration(sec=whole, nanosec=nanoseconds)
        msg.points.append(point)
    return msg


def test_a_multidof_trajectory_in_enu_becomes_the_cores_ned():
    msg = _message([(0.0, (1.0, 2.0, 3.0), (0.5, 0.0, 0.25), (0.0, 0.1, 0.0), 0.0),
                    (1.5, (1.5, 2.0, 3.25), (0.5, 0.0, 0.25), (0.0, 0.1, 0.0), math.pi / 2)])
    trajectory, stamp = trajectory_from_msg(msg, WorldFrames.with_prefix(''), None)
    assert stamp == 3 * S and trajectory.duration == 1.5
    first, last = trajectory.points
    assert first.position == (2.0, 1.0, -3.0) and first.velocity == (0.0, 0.5, -0.25)
    assert first.acceleration == (0.1, 0.0, 0.0)
    assert first.yaw == pytest.approx(math.pi / 2) and last.yaw == pytest.approx(0.0, abs=1e-12)  # east, north


@pytest.mark.parametrize('points, frame, refusal', [
    ([(0.0, (0, 0, 1), None, None, 0.0), (0.0, (1, 0, 1), None, None, 0.0)], 'odom', InputRefusal.TRAJECTORY_MALFORMED),
    ([(0.0, (0, 0, math.inf), None, None, 0.0)], 'odom', InputRefusal.TRAJECTORY_NON_FINITE),
    ([(0.0, (0, 0, 1e9), None, None, 0.0)], 'odom', InputRefusal.TRAJECTORY_OUT_OF_BOUNDS),
    ([(0.0, (0, 0, 1), (0, 0, 0), (0, 0, 5e3), 0.0)], 'odom', InputRefusal.TRAJECTORY_OUT_OF_BOUNDS),
    ([(0.0, (0, 0, 1), None, None, 0.0)], 'map', InputRefusal.TRAJECTORY_FRAME),
    ([], 'odom', InputRefusal.TRAJECTORY_MALFORMED),
])
def test_a_trajectory_that_cannot_be_flown_is_refused_with_its_counter(points, frame, refusal):
    with pytest.raises(RefusedInputError) as refused:
        trajectory_from_msg(_message(points, frame), WorldFrames.with_prefix(''), None)
    assert refused.value.counter is refusal


def test_a_point_with_two_transforms_is_refused():
    msg = _message([(0.0, (0, 0, 1), None, None, 0.0)])
    msg.points[0].transforms.append(Transform())
    with pytest.raises(RefusedInputError, match='2 transforms'):
        trajectory_from_msg(msg, WorldFrames.with_prefix(''), None)
