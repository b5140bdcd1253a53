"""Conversions at the ROS boundary: a command's stamp read from its bytes, and published quaternions."""

import numpy as np
import pytest
from rclpy.serialization import serialize_message
from scipy.spatial.transform import Rotation
from sensor_msgs.msg import JointState

from hexa_common.ros.cdr.layout import serialized_stamp_ns
from hexa_common.ros.conversions import command_to_msg, quaternion_from_msg, quaternion_to_msg


@pytest.mark.parametrize('stamp_ns', [0, 1, 4_000_000, 1_999_999_999, 2**31 * 10**9 - 1, -(2**31) * 10**9])
@pytest.mark.parametrize('names', [(), ('rotor_1',) * 6, tuple(f'r{k}' for k in range(1000))])
def test_the_stamp_read_from_the_bytes_is_the_message_stamp(stamp_ns, names):
    message = command_to_msg([1.0] * 6, stamp_ns, names)
    message.header.frame_id = 'base_link' * (len(names) % 7)
    assert serialized_stamp_ns(serialize_message(message)) == stamp_ns


def test_big_endian_bytes_and_too_few_bytes():
    sec, nanosec = 7, 123_456_789
    big_endian = b'\x00\x00\x00\x00' + sec.to_bytes(4, 'big') + nanosec.to_bytes(4, 'big')
    assert serialized_stamp_ns(big_endian) == sec * 10**9 + nanosec
    assert serialized_stamp_ns(serialize_message(JointState())[:11]) is None


def test_a_published_quaternion_has_w_at_least_zero_and_the_same_rotation():
    assert quaternion_from_msg(quaternion_to_msg((-1.0, 0.0, 0.0, 0.0))) == (1.0, 0.0, 0.0, 0.0)  # level, at rest
    for q in Rotation.random(100, random_state=7).as_quat(scalar_first=True):
        for signed in (q, -q):
            published = quaternion_from_msg(quaternion_to_msg(signed))
            assert published[0] >= 0.0
            assert np.allclose(Rotation.from_quat(published, scalar_first=True).as_matrix(),
                               Rotation.from_quat(signed, scalar_first=True).as_matrix(), atol=1e-12)


def test_a_tf_message_stamp_is_read_from_its_bytes_and_an_empty_one_has_none():
    from geometry_msgs.msg import TransformStamped
    from rclpy.serialization import serialize_message
    from tf2_msgs.msg import TFMessage

    from hexa_common.ros.cdr.tf_message import serialized_tf_stamp_ns
    from hexa_common.ros.conversions import time_from_ns

    transform = TransformStamped()
    transform.header.stamp = time_from_ns(12_345_678_901)
    transform.header.frame_id = 'odom'
    assert serialized_tf_stamp_ns(serialize_message(TFMessage(transforms=[transform]))) == 12_345_678_901
    assert serialized_tf_stamp_ns(serialize_message(TFMessage())) is None
    assert serialized_tf_stamp_ns(b'\x00\x01') is None
