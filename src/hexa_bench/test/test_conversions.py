"""The bench reads an odometry's pose straight from its CDR bytes: it must read what rclpy reads."""

import random

import pytest
from nav_msgs.msg import Odometry
from rclpy.serialization import serialize_message

from hexa_bench.conversions import pose_sample
from hexa_common.ros.conversions import time_from_ns


@pytest.mark.parametrize('frame_length', range(9))  # every alignment of the fields after the two names
def test_the_pose_read_from_cdr_is_the_deserialised_one(frame_length):
    rng = random.Random(frame_length)
    for child_length in range(9):
        msg = Odometry()
        stamp_ns = rng.randrange(0, 2**40)
        msg.header.stamp = time_from_ns(stamp_ns)
        msg.header.frame_id = 'w' * frame_length
        msg.child_frame_id = 'b' * child_length
        p, q = msg.pose.pose.position, msg.pose.pose.orientation
        p.x, p.y, p.z = (rng.uniform(-1e3, 1e3) for _ in range(3))
        q.x, q.y, q.z, q.w = (rng.uniform(-1.0, 1.0) for _ in range(4))
        msg.pose.covariance = [rng.random() for _ in range(36)]
        assert pose_sample(serialize_message(msg)) == (stamp_ns, (p.x, p.y, p.z), (q.w, q.x, q.y, q.z))


def test_bytes_that_are_no_odometry_are_refused():
    msg = Odometry()
    msg.header.frame_id = 'odom'
    data = serialize_message(msg)
    with pytest.raises(RuntimeError):  # rclpy's RMWError, as when it deserialises
        pose_sample(data[:30])
