"""The node's descriptors carry the ranges the parameter dataclasses enforce."""

import rclpy
from rclpy.context import Context
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from hexa_dynamics.physics.world_parameters import MAX_RECORDER_LAG, WorldParameters
from hexa_dynamics.ros.ros_parameters import DataclassParameters


def test_an_integer_field_gets_an_integer_range_and_a_float_field_a_float_range(domain_id):
    context = Context()
    rclpy.init(context=context, domain_id=domain_id, signal_handler_options=SignalHandlerOptions.NO)
    try:
        node = Node('parameter_subject', context=context)
        DataclassParameters(node, (WorldParameters,), lambda _values: None)
        lag, rate = node.describe_parameters(['lockstep_recorder_lag', 'physics_rate'])
        assert (lag.integer_range[0].from_value, lag.integer_range[0].to_value) == (0, MAX_RECORDER_LAG)
        assert lag.read_only and not lag.floating_point_range
        assert rate.floating_point_range[0].to_value == 100000.0 and not rate.integer_range
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)
