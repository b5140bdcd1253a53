"""Setpoints and odometry in, the core's frames out; what is not a pose is refused, as the docs say."""

import math

import pytest
from geometry_msgs.msg import PoseStamped

from hexa_control.node.conversions import (
    UNIT_TOLERANCE,
    InputBounds,
    InputRefusal,
    RefusedInputError,
    WorldFrames,
    gyroscope_rate,
    setpoint_from_pose,
)

FRAMES = WorldFrames.with_prefix('')


def _setpoint(x, y, z, w):
    msg = PoseStamped()
    msg.header.frame_id = 'odom'
    msg.pose.orientation.x, msg.pose.orientation.y, msg.pose.orientation.z, msg.pose.orientation.w = x, y, z, w
    return msg


@pytest.mark.parametrize('quaternion', [(0.0, 0.0, 0.0, 0.0), (0.0, 0.0, 1.0, 1.0), (0.0, 0.0, 0.0, 1.0 + 2e-3),
                                        (0.0, 0.0, 0.0, 0.5)])
def test_an_orientation_that_is_no_unit_quaternion_is_refused(quaternion):
    """docs/controller_node.md: a norm off 1 by more than 0.001 is refused; 1.41 once passed."""
    with pytest.raises(RefusedInputError) as refused:
        setpoint_from_pose(_setpoint(*quaternion), FRAMES, None, attitude_mode=True)
    assert refused.value.counter is InputRefusal.SETPOINT_NON_FINITE and 'not a unit quaternion' in str(refused.value)


def test_an_orientation_within_the_tolerance_is_taken_and_made_unit():
    half = math.sqrt(0.5) * (1.0 + 0.5 * UNIT_TOLERANCE)  # a float32 source's norm is far closer than this
    setpoint, _stamp = setpoint_from_pose(_setpoint(0.0, 0.0, half, half), FRAMES, None, attitude_mode=True)
    assert math.fsum(c * c for c in setpoint.attitude) == pytest.approx(1.0, abs=1e-15)


def test_a_gyroscope_reading_is_taken_as_given_or_refused_with_its_counter():
    from sensor_msgs.msg import Imu

    msg = Imu()
    msg.header.stamp.sec, msg.header.stamp.nanosec = 2, 4_000_000
    msg.angular_velocity.x, msg.angular_velocity.y, msg.angular_velocity.z = 0.1, -0.2, 0.3
    assert gyroscope_rate(msg) == ((0.1, -0.2, 0.3), 2_004_000_000)
    for value, counter in ((math.nan, InputRefusal.IMU_NON_FINITE), (math.inf, InputRefusal.IMU_NON_FINITE),
                           (101.0, InputRefusal.IMU_OUT_OF_BOUNDS)):
        msg.angular_velocity.y = value
        with pytest.raises(RefusedInputError) as refused:
            gyroscope_rate(msg, InputBounds(body_rate=100.0))
        assert refused.value.counter is counter and str(refused.value).startswith('imu ')
