"""The workspace's tf2_msgs is Jazzy's on the wire: same type names, same RIHS01 type hashes.

tf2, RViz and Foxglove on a full ROS install match a topic by its DDS type name and, since
Iron, check its type hash; both include the package name and every field. rosbags' Jazzy
typestore carries Jazzy's tf2_msgs definitions and computes their hashes independently of
rosidl, so it is the reference here.
"""

import json
import pathlib

import pytest
from rosbags.typesys import Stores, get_typestore

SHARE = pathlib.Path(__file__).resolve().parents[1] / 'install' / 'tf2_msgs' / 'share' / 'tf2_msgs'
JAZZY = get_typestore(Stores.ROS2_JAZZY)
MESSAGES = ('TFMessage', 'TF2Error')


@pytest.mark.parametrize('name', MESSAGES)
def test_message_hash_equals_jazzys(name):
    description = json.loads((SHARE / 'msg' / f'{name}.json').read_text())
    own = description['type_hashes'][0]
    assert own['type_name'] == f'tf2_msgs/msg/{name}'
    assert own['hash_string'] == JAZZY.hash_rihs01(f'tf2_msgs/msg/{name}')


def test_a_live_publisher_offers_jazzys_type_name_and_hash(probe):
    from tf2_msgs.msg import TFMessage

    probe.publisher('/tf', TFMessage)
    endpoints = probe.node.get_publishers_info_by_topic('/tf')
    assert [e.topic_type for e in endpoints] == ['tf2_msgs/msg/TFMessage']
    assert str(endpoints[0].topic_type_hash) == JAZZY.hash_rihs01('tf2_msgs/msg/TFMessage')


def test_the_service_and_the_action_build_with_jazzys_fields():
    from tf2_msgs.action import LookupTransform
    from tf2_msgs.msg import TF2Error
    from tf2_msgs.srv import FrameGraph

    assert list(FrameGraph.Response.get_fields_and_field_types()) == ['frame_yaml']
    assert list(LookupTransform.Goal.get_fields_and_field_types()) == [
        'target_frame', 'source_frame', 'source_time', 'timeout', 'target_time', 'fixed_frame', 'advanced']
    assert list(LookupTransform.Result.get_fields_and_field_types()) == ['transform', 'error']
    assert TF2Error.TRANSFORM_ERROR == 6
    for kind, name in (('srv', 'FrameGraph'), ('action', 'LookupTransform')):
        assert (SHARE / kind / f'{name}.json').is_file()
