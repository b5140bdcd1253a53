"""The one conversion that reads serialised bytes: a command's stamp, without deserialising it."""

import pytest
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState

from hexa_dynamics.ros.conversions import command_to_msg, serialized_stamp_ns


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
