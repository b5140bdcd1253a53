"""The private rclpy API the suite relies on, each by name: an rclpy upgrade that moves one fails here.

`rclpy_private` holds the uses outside the lean executor; the lean executor's own are named here
too. `HEXA_RCLPY=stock` turns every use off."""

import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from hexa_common.ros import rclpy_private


@pytest.fixture
def context(domain_id):
    context = Context()
    rclpy.init(context=context, domain_id=domain_id, signal_handler_options=SignalHandlerOptions.NO,
               args=['--ros-args', '-p', 'mass:=1.6'])
    yield context
    rclpy.try_shutdown(context=context)


def test_node_parameter_overrides_are_what_rcl_matched(context):
    node = Node('subject', context=context)
    try:
        assert hasattr(node, '_parameter_overrides'), 'rclpy moved Node._parameter_overrides'
        overrides = rclpy_private.parameter_overrides(node)
        assert set(overrides) == {'mass'} and overrides['mass'].value == 1.6
    finally:
        node.destroy_node()


def test_a_hosted_nodes_clock_follows_the_hosts_time_source(context):
    host = Node('host', context=context, parameter_overrides=[rclpy.parameter.Parameter('use_sim_time', value=True)])
    hosted = Node('hosted', context=context,
                  parameter_overrides=[rclpy.parameter.Parameter('use_sim_time', value=True)])
    try:
        for node in (host, hosted):
            assert hasattr(node, '_time_source'), 'rclpy moved Node._time_source'
            for name in ('detach_node', 'attach_clock'):
                assert callable(getattr(node._time_source, name, None)), f'rclpy TimeSource lost {name}'
        assert rclpy_private.drive_clock_from(host, hosted)
        assert [s.topic_name for s in hosted.subscriptions] == [] and \
            '/clock' in [s.topic_name for s in host.subscriptions]
        assert hosted.get_clock() in host._time_source._associated_clocks
    finally:
        hosted.destroy_node()
        host.destroy_node()


def test_the_lean_executors_private_needs_are_there(context):
    from rclpy.impl.implementation_singleton import rclpy_implementation

    assert hasattr(rclpy_implementation, 'WaitSet'), 'rclpy moved its WaitSet'
    executor = SingleThreadedExecutor(context=context)
    try:
        for name in ('_guard', '_sigint_gc', '_context', '_is_shutdown'):
            assert hasattr(executor, name), f'rclpy Executor lost {name}'
    finally:
        executor.shutdown()


def test_an_rcl_error_is_a_runtime_error():
    """node_main catches rclpy.init's RCLError as RuntimeError, so it needs no private import."""
    from rclpy._rclpy_pybind11 import RCLError

    assert issubclass(RCLError, RuntimeError)


def test_stock_rclpy_turns_every_private_use_off(context, monkeypatch):
    monkeypatch.setenv(rclpy_private.STOCK_SWITCH, 'stock')
    host, hosted = Node('host', context=context), Node('hosted', context=context)
    try:
        assert rclpy_private.parameter_overrides(hosted) is None
        assert not rclpy_private.drive_clock_from(host, hosted)
    finally:
        hosted.destroy_node()
        host.destroy_node()
    monkeypatch.setenv(rclpy_private.STOCK_SWITCH, 'yes')
    with pytest.raises(ValueError, match="must be 'stock' or unset"):
        rclpy_private.stock_rclpy()
