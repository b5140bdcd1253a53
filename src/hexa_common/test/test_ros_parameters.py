"""The node's descriptors carry the ranges the parameter dataclasses enforce."""

from dataclasses import dataclass

import rclpy
from rclpy.context import Context
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from hexa_common.core.parameter_spec import check_described, described
from hexa_common.ros.ros_parameters import DataclassParameters

MAX_LAG = 8


@dataclass(frozen=True)
class Settings:
    """A group shaped like the world's: an integer range and a read-only float range."""

    recorder_lag: int = described(0, 'Periods a recorder may trail, 1.', minimum=0, maximum=MAX_LAG,
                                  read_only=True)  # periods
    physics_rate: float = described(1000.0, 'Steps per second, Hz.', minimum=1.0, maximum=100000.0,
                                    read_only=True)  # Hz

    def __post_init__(self) -> None:
        check_described(self)


def test_an_integer_field_gets_an_integer_range_and_a_float_field_a_float_range(domain_id):
    context = Context()
    rclpy.init(context=context, domain_id=domain_id, signal_handler_options=SignalHandlerOptions.NO)
    try:
        node = Node('parameter_subject', context=context)
        DataclassParameters(node, (Settings,), lambda _values: None)
        lag, rate = node.describe_parameters(['recorder_lag', 'physics_rate'])
        assert (lag.integer_range[0].from_value, lag.integer_range[0].to_value) == (0, MAX_LAG)
        assert lag.read_only and not lag.floating_point_range
        assert rate.floating_point_range[0].to_value == 100000.0 and not rate.integer_range
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)
