"""Messages packed from a layout laid out once read back, through rclpy, as the messages they stand for.

Not rclpy's bytes: Fast CDR leaves its alignment padding uninitialised, and the length it
gives a message counts alignment after empty sequences and at the end, which no field uses."""

import random

import pytest
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import JointState

from hexa_common.ros.cdr.joint_state import SerializedJointState, command_from_cdr, serialized_command
from hexa_common.ros.conversions import time_from_ns


@pytest.mark.parametrize('seed', range(30))
def test_a_serialized_joint_state_reads_back_as_the_joint_state(seed):
    rng = random.Random(seed)
    names = ['r' * rng.randrange(0, 9) + str(k) for k in range(rng.randrange(0, 8))]
    velocity_count, effort_count = rng.randrange(0, 9), rng.choice((0, 0, 3, 6))
    frame_id = 'f' * rng.randrange(5)
    serialized = SerializedJointState(names, velocity_count, effort_count, frame_id)
    for _ in range(3):  # refilled in place: each message is only its own numbers
        stamp_ns = rng.randrange(0, 2**40)
        velocity = [rng.uniform(-1200, 1200) for _ in range(velocity_count)]
        effort = [rng.uniform(0, 9) for _ in range(effort_count)]
        msg = JointState(name=names, velocity=velocity, effort=effort)
        msg.header.stamp, msg.header.frame_id = time_from_ns(stamp_ns), frame_id
        data = serialized.data(stamp_ns, velocity, effort)
        assert deserialize_message(data, JointState) == msg
        assert len(serialize_message(msg)) - 12 <= len(data) <= len(serialize_message(msg))
        assert command_from_cdr(data) == (names, velocity)


def test_a_serialized_joint_state_refuses_the_wrong_number_of_values():
    serialized = SerializedJointState(['rotor_1', 'rotor_2'], 2)
    with pytest.raises(Exception, match='pack'):
        serialized.data(0, [1.0, 2.0, 3.0])


@pytest.mark.parametrize('seed', range(10))
def test_a_layout_reads_its_own_bytes_at_once_and_nothing_else_differently(seed):
    rng = random.Random(seed)
    names = [f'rotor_{k + 1}' for k in range(6)]
    layout = SerializedJointState(names, 6, 6)
    ours = layout.data(rng.randrange(2**40), [rng.uniform(0, 838) for _ in range(6)], [rng.uniform(0, 9)] * 6)
    assert layout.read(ours) == command_from_cdr(ours)[1]
    others = [ours[:-1], ours[:30] + b'x' + ours[31:],
              SerializedJointState(names[:5], 5, 5).data(0, [1.0] * 5, [1.0] * 5),
              SerializedJointState(names, 6).data(0, [1.0] * 6),
              SerializedJointState([], 6, 6).data(0, [1.0] * 6, [1.0] * 6)]
    for _ in range(20):  # rclpy's bytes of the same layout (its padding is whatever its buffer held)
        msg = JointState(name=names, velocity=[rng.uniform(0, 838) for _ in range(6)], effort=[2.0] * 6)
        others.append(serialize_message(msg))
    for _ in range(30):  # and ours with any one byte changed
        garbled = bytearray(ours)
        garbled[rng.randrange(len(ours))] = rng.randrange(256)
        others.append(bytes(garbled))
    for data in others:
        read = layout.read(data)
        assert read is None or read == command_from_cdr(data)[1]
        try:
            expected = serialized_command(data)
        except RuntimeError:  # rclpy: not a JointState; the layout must not have read it either
            assert read is None
            continue
        assert serialized_command(data, layout) == expected
