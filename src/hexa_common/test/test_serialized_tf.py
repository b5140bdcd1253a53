"""The /tf message packed in place is what rclpy serialises: the same length, the same message.

Not the same bytes: Fast CDR leaves its alignment padding uninitialised."""

import random

import pytest
from geometry_msgs.msg import TransformStamped
from rclpy.serialization import deserialize_message, serialize_message
from tf2_msgs.msg import TFMessage

from hexa_common.ros.cdr.tf_message import SerializedTFMessage
from hexa_common.ros.conversions import ns_from_time, time_from_ns


def _message(frames, values):
    transforms = []
    for (parent, child), (stamp_ns, translation, rotation) in zip(frames, values):
        t = TransformStamped()
        t.header.stamp, t.header.frame_id, t.child_frame_id = time_from_ns(stamp_ns), parent, child
        t.transform.translation.x, t.transform.translation.y, t.transform.translation.z = translation
        r = t.transform.rotation
        r.x, r.y, r.z, r.w = rotation
        transforms.append(t)
    return TFMessage(transforms=transforms)


@pytest.mark.parametrize('seed', range(6))
def test_the_packed_message_is_rclpys(seed):
    rng = random.Random(seed)
    # Names of every length modulo 8, so the doubles land on every alignment.
    frames = [(f'hexa{rng.randrange(99)}/' + 'p' * rng.randrange(9), 'c' * rng.randrange(1, 17)) for _ in range(7)]
    message = SerializedTFMessage(frames)
    for _ in range(3):  # packed again in place, as each period does
        values = [(rng.randrange(0, 2**42), tuple(rng.uniform(-50, 50) for _ in range(3)),
                   tuple(rng.uniform(-1, 1) for _ in range(4))) for _ in frames]
        for index, (stamp_ns, translation, rotation) in enumerate(values):
            message.pack(index, stamp_ns, translation, rotation)
        expected = _message(frames, values)
        assert len(message.data) == len(serialize_message(expected))
        assert deserialize_message(message.data, TFMessage) == expected
    back = deserialize_message(message.data, TFMessage)
    assert [(t.header.frame_id, t.child_frame_id) for t in back.transforms] == frames
    assert ns_from_time(back.transforms[-1].header.stamp) == values[-1][0]


def test_no_transforms_is_an_empty_message():
    assert SerializedTFMessage([]).data == serialize_message(TFMessage())
