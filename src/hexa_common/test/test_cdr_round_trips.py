"""Every hand-packed CDR message against rclpy's serialisation, round trip, with hypothesis-generated messages.

Writers: what they write, rclpy reads back field for field. Readers: what rclpy writes, of the
suite's layouts and of any other (frame ids, names, positions and efforts of any length), they
read as rclpy's deserialiser does.
"""

from hypothesis import given, settings
from hypothesis import strategies as st
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import JointState
from tf2_msgs.msg import TFMessage

from hexa_common.ros.cdr.joint_state import SerializedJointState, command_from_cdr, serialized_command
from hexa_common.ros.cdr.layout import serialized_stamp_ns
from hexa_common.ros.cdr.stamped import SerializedStampedDoubles, odometry_fields, serialized_odometry
from hexa_common.ros.cdr.tf_message import SerializedTFMessage, serialized_tf_stamp_ns
from hexa_common.ros.conversions import ns_from_time, time_from_ns

TEXT = st.text(st.characters(blacklist_characters='\x00', blacklist_categories=('Cs',)), max_size=24)
VALUE = st.floats(allow_nan=False, width=64)  # NaN is no value to compare; every other double is
STAMP = st.integers(min_value=0, max_value=2**31 * 10**9 - 1)
EXAMPLES = settings(max_examples=60, deadline=None)


@EXAMPLES
@given(STAMP, st.lists(TEXT, max_size=8), st.data())
def test_the_joint_state_writer_is_read_back_by_rclpy(stamp, names, data):
    velocity = data.draw(st.lists(VALUE, min_size=len(names), max_size=len(names)))
    effort = data.draw(st.lists(VALUE, max_size=8))
    writer = SerializedJointState(names, len(velocity), len(effort))
    msg = deserialize_message(writer.data(stamp, velocity, effort), JointState)
    assert ns_from_time(msg.header.stamp) == stamp and list(msg.name) == names and list(msg.position) == []
    assert list(msg.velocity) == velocity and list(msg.effort) == effort
    assert writer.read(writer.data(stamp, velocity, effort)) == velocity  # its own layout, read at once
    # rclpy leaves CDR padding uninitialised, so its bytes may not match the layout's: then the walk reads them.
    assert serialized_command(serialize_message(msg), writer) == (names, velocity)


JOINT_STATES = st.builds(JointState, name=st.lists(TEXT, max_size=8), position=st.lists(VALUE, max_size=4),
                         velocity=st.lists(VALUE, max_size=8), effort=st.lists(VALUE, max_size=4))


@EXAMPLES
@given(STAMP, TEXT, JOINT_STATES)
def test_any_joint_state_reads_as_rclpy_reads_it(stamp, frame, msg):
    msg.header.stamp, msg.header.frame_id = time_from_ns(stamp), frame
    names, velocity = list(msg.name), list(msg.velocity)
    data = serialize_message(msg)
    assert command_from_cdr(data) == (names, velocity)
    # A layout of other names cannot take it at once; the walk still reads it whole.
    assert serialized_command(data, SerializedJointState(['rotor_1'], 1)) == (names, velocity)
    assert serialized_stamp_ns(data) == stamp


@EXAMPLES
@given(STAMP, TEXT, TEXT, st.lists(VALUE, min_size=85, max_size=85))
def test_the_odometry_writer_and_reader_match_rclpy(stamp, frame, child, values):
    writer = SerializedStampedDoubles(frame, 85, strings=(child,))
    writer.pack(stamp, (0, values))
    msg = deserialize_message(writer.data, Odometry)
    pose, twist = msg.pose, msg.twist
    written = [pose.pose.position.x, pose.pose.position.y, pose.pose.position.z, pose.pose.orientation.x,
               pose.pose.orientation.y, pose.pose.orientation.z, pose.pose.orientation.w, *pose.covariance,
               twist.twist.linear.x, twist.twist.linear.y, twist.twist.linear.z, twist.twist.angular.x,
               twist.twist.angular.y, twist.twist.angular.z, *twist.covariance]
    assert (ns_from_time(msg.header.stamp), msg.header.frame_id, msg.child_frame_id) == (stamp, frame, child)
    assert written == values
    assert serialized_odometry(writer.data) == odometry_fields(msg)
    assert serialized_odometry(serialize_message(msg)) == odometry_fields(msg)  # rclpy's bytes too


@EXAMPLES
@given(st.lists(st.tuples(TEXT, TEXT), min_size=1, max_size=6), st.data())
def test_the_tf_writer_is_read_back_by_rclpy_and_its_stamp_reader_reads_it(frames, data):
    writer = SerializedTFMessage(frames)
    packed = []
    for index in range(len(frames)):
        stamp = data.draw(STAMP)
        translation = data.draw(st.lists(VALUE, min_size=3, max_size=3))
        rotation = data.draw(st.lists(VALUE, min_size=4, max_size=4))
        writer.pack(index, stamp, translation, rotation)
        packed.append((stamp, translation, rotation))
    msg = deserialize_message(writer.data, TFMessage)
    for (parent, child), (stamp, translation, rotation), transform in zip(frames, packed, msg.transforms, strict=True):
        t, r = transform.transform.translation, transform.transform.rotation
        assert (transform.header.frame_id, transform.child_frame_id) == (parent, child)
        assert ns_from_time(transform.header.stamp) == stamp
        assert [t.x, t.y, t.z] == translation and [r.x, r.y, r.z, r.w] == rotation
    assert serialized_tf_stamp_ns(writer.data) == packed[0][0] == serialized_tf_stamp_ns(serialize_message(msg))
