"""Commands (the world) and odometry (the controller, the bench) are read straight from their CDR
bytes: what rclpy reads, or nothing (and then rclpy decides), never something else."""

import random

import pytest
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import JointState

from hexa_common.ros.cdr.joint_state import command_from_cdr, serialized_command
from hexa_common.ros.cdr.stamped import odometry_fields, serialized_odometry
from hexa_common.ros.conversions import time_from_ns


def _command(rng):
    msg = JointState()
    msg.header.stamp = time_from_ns(rng.randrange(0, 2**40))
    msg.header.frame_id = 'f' * rng.randrange(6)
    msg.name = ['r' * rng.randrange(0, 9) + str(k) for k in range(rng.randrange(0, 8))]
    msg.position = [rng.uniform(-9, 9) for _ in range(rng.choice((0, 0, 1, 3)))]
    msg.velocity = [rng.uniform(0, 1200) for _ in range(rng.randrange(0, 9))]
    msg.effort = [rng.uniform(0, 9) for _ in range(rng.choice((0, 2)))]
    return msg


def _damaged(rng, data: bytes, garble_before: int) -> list[bytes]:
    """The bytes cut short at 20 places, and with one of their first garble_before bytes changed, 20 times."""
    cases = [data[:rng.randrange(len(data))] for _ in range(20)]
    for _ in range(20):
        garbled = bytearray(data)
        garbled[rng.randrange(4, garble_before)] = rng.randrange(256)
        cases.append(bytes(garbled))
    return cases


@pytest.mark.parametrize('seed', range(40))
def test_the_names_and_speeds_are_rclpys(seed):
    msg = _command(random.Random(seed))
    assert command_from_cdr(serialize_message(msg)) == (list(msg.name), list(msg.velocity))


@pytest.mark.parametrize('seed', range(10))
def test_bytes_cut_short_or_garbled_read_as_rclpy_reads_them_or_not_at_all(seed):
    rng = random.Random(seed)
    data = serialize_message(_command(rng))
    for case in _damaged(rng, data, len(data)):
        ours = command_from_cdr(case)
        if ours is None:
            continue  # rclpy decides, as for any command
        theirs = deserialize_message(case, JointState)
        assert ours == (list(theirs.name), list(theirs.velocity))


def test_non_utf8_names_are_left_to_rclpy():
    msg = JointState(name=['rotor_1'], velocity=[1.0])
    data = serialize_message(msg).replace(b'rotor_1', b'rotor_\xff')
    assert command_from_cdr(data) is None


def test_a_command_that_does_not_read_goes_to_rclpy_which_refuses_it():
    msg = JointState(name=['rotor_1'], velocity=[1.0])
    assert serialized_command(serialize_message(msg)) == (['rotor_1'], [1.0])
    with pytest.raises(RuntimeError):  # rclpy's RMWError: the world counts and logs it as malformed
        serialized_command(serialize_message(msg)[:9])


def _odometry(rng):
    msg = Odometry()
    msg.header.stamp = time_from_ns(rng.randrange(0, 2**40))
    msg.header.frame_id = 'o' * rng.randrange(9)
    msg.child_frame_id = 'b' * rng.randrange(9)
    p, q = msg.pose.pose.position, msg.pose.pose.orientation
    p.x, p.y, p.z = (rng.uniform(-1e3, 1e3) for _ in range(3))
    q.x, q.y, q.z, q.w = (rng.uniform(-1, 1) for _ in range(4))
    t = msg.twist.twist
    t.linear.x, t.linear.y, t.linear.z, t.angular.x, t.angular.y, t.angular.z = (rng.uniform(-9, 9) for _ in range(6))
    msg.pose.covariance = [rng.random() for _ in range(36)]
    msg.twist.covariance = [rng.random() for _ in range(36)]
    return msg


@pytest.mark.parametrize('seed', range(30))
def test_odometry_fields_are_rclpys(seed):
    msg = _odometry(random.Random(seed))
    assert serialized_odometry(serialize_message(msg)) == odometry_fields(msg)


@pytest.mark.parametrize('seed', range(5))
def test_odometry_bytes_cut_short_or_garbled_read_as_rclpy_reads_them_or_are_refused(seed):
    rng = random.Random(seed)
    for case in _damaged(rng, serialize_message(_odometry(rng)), 40):  # the header and names: the layout
        try:
            theirs = odometry_fields(deserialize_message(case, Odometry))
        except RuntimeError:
            with pytest.raises(RuntimeError):
                serialized_odometry(case)
            continue
        assert serialized_odometry(case) == theirs
