"""The suite's LeanExecutor serves every kind of entity a node has, as rclpy's executor does,
with and without a busy wait.

A node under test spins on LeanExecutor in a thread of this process, in an rclpy context of
its own on the test's private domain; a peer node talks to it over real topics and services.
"""

import threading
import time

import pytest
import rclpy
from rcl_interfaces.srv import GetParameters, SetParameters
from rclpy.context import Context
from rclpy.event_handler import EventHandler, SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.parameter import Parameter, parameter_value_to_python
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from std_msgs.msg import String
from std_srvs.srv import Trigger

from hexa_common.ros.lean_executor import EVENT_PASS_PERIOD, LeanExecutor
from hexa_common.ros.node_main import SpinParameters


@pytest.fixture(params=[0.0, 0.002], ids=['sleeping', 'busy_wait'])
def served(domain_id, request):
    """A node with a subscription, timers, a service, a guard condition and parameters, spinning."""
    context = Context()
    rclpy.init(context=context, domain_id=domain_id, signal_handler_options=SignalHandlerOptions.NO)
    node = Node('lean_subject', context=context)
    node.declare_parameter('gain', 1.0)
    seen = {'messages': [], 'ticks': 0, 'slow_ticks': 0, 'guard': 0, 'async': 0}
    echo = node.create_publisher(String, 'echo', 100)

    def on_message(msg):
        seen['messages'].append(msg.data)
        echo.publish(String(data=msg.data.upper()))

    async def on_tick():  # an async callback that awaits nothing pending still runs
        seen['async'] += 1

    node.create_subscription(String, 'chatter', on_message, 100)
    node.create_timer(0.01, lambda: seen.__setitem__('ticks', seen['ticks'] + 1))
    node.create_timer(0.05, on_tick)
    guard = node.create_guard_condition(lambda: seen.__setitem__('guard', seen['guard'] + 1))
    node.create_service(Trigger, 'ping', lambda _request, response: setattr(response, 'message', 'pong') or response)
    executor = LeanExecutor(busy_wait=request.param, context=context)  # s it polls before it sleeps
    executor.add_node(node)
    stop = threading.Event()

    def spin():
        while not stop.is_set() and context.ok():
            executor.spin_once(timeout_sec=0.05)

    thread = threading.Thread(target=spin, daemon=True)
    thread.start()
    yield node, seen, guard
    stop.set()
    thread.join(timeout=5.0)
    executor.shutdown()
    node.destroy_node()
    rclpy.try_shutdown(context=context)
    assert not thread.is_alive()


def test_subscriptions_timers_guards_and_async_callbacks_run(peer, served):
    node, seen, guard = served
    echoes = []
    peer.node.create_subscription(String, 'echo', echoes.append, 100)
    publisher = peer.node.create_publisher(String, 'chatter', 100)
    peer.until(lambda: publisher.get_subscription_count() > 0, 20.0, 'a subscriber on chatter')
    # Until the peer hears an echo, its echo subscription may not be matched yet.
    peer.until(lambda: publisher.publish(String(data='hello')) or echoes, 10.0, 'a first echo')
    for i in range(20):
        publisher.publish(String(data=f'm{i}'))

    def numbered():
        return [m.data for m in echoes if m.data != 'HELLO']

    peer.until(lambda: len(numbered()) == 20, 10.0, '20 echoes')
    assert numbered() == [f'M{i}' for i in range(20)]  # every message, in order
    guard.trigger()
    peer.until(lambda: seen['guard'] == 1 and seen['ticks'] > 20 and seen['async'] > 3, 10.0,
               'the guard callback and repeated timer ticks')


def test_services_and_parameters_are_answered(peer, served):
    node, _seen, _guard = served
    assert peer.call(Trigger, '/ping', Trigger.Request()).message == 'pong'
    change = SetParameters.Request(parameters=[Parameter('gain', value=2.5).to_parameter_msg()])
    assert peer.call(SetParameters, '/lean_subject/set_parameters', change).results[0].successful
    value = peer.call(GetParameters, '/lean_subject/get_parameters', GetParameters.Request(names=['gain'])).values[0]
    assert parameter_value_to_python(value) == 2.5
    assert node.get_parameter('gain').value == 2.5


def test_services_are_answered_while_messages_never_stop(peer, served):
    """Most waits leave services out (they join a full pass every FULL_PASS_PERIOD): a node
    that a stream of messages keeps busy must still answer, and go on hearing the stream."""
    _node, seen, _guard = served
    publisher = peer.node.create_publisher(String, 'chatter', 1000)
    peer.until(lambda: publisher.get_subscription_count() > 0, 20.0, 'a subscriber on chatter')
    stop, sent = threading.Event(), []

    def stream():
        while not stop.is_set():
            sent.append(f's{len(sent)}')
            publisher.publish(String(data=sent[-1]))
            time.sleep(0.0005)  # the stream's pace, not a synchronisation

    streaming = threading.Thread(target=stream, daemon=True)
    streaming.start()
    try:
        peer.until(lambda: len(seen['messages']) > 50, 10.0, 'the stream to arrive')
        for _ in range(5):
            assert peer.call(Trigger, '/ping', Trigger.Request()).message == 'pong'
            # and the stream goes on being heard after the answer (the answer can come before the
            # next message does: asking for one in the same instant made this flaky under load)
            heard = len(seen['messages'])
            peer.until(lambda heard=heard: len(seen['messages']) > heard, 10.0, 'the stream after the answer')
    finally:
        stop.set()
        streaming.join(timeout=5.0)


def test_a_new_entity_is_waited_on(peer, served):
    node, _seen, _guard = served
    late = []
    node.create_subscription(String, 'late', lambda msg: late.append(msg.data), 10)
    publisher = peer.node.create_publisher(String, 'late', 10)
    peer.until(lambda: publisher.get_subscription_count() > 0, 20.0, 'a subscriber on late')
    peer.until(lambda: publisher.publish(String(data='x')) or late, 10.0, 'the late subscription to hear')
    assert late[0] == 'x'


def test_a_qos_event_is_heard_while_messages_never_stop_and_looked_at_only_every_event_pass(
        peer, served, monkeypatch):
    """QoS event handlers join a full pass every EVENT_PASS_PERIOD only, and an event still reaches its
    callback: here a best-effort publisher offers what a reliable subscription cannot take."""
    node, seen, _guard = served
    incompatible = []
    added = [0]
    add_to_wait_set = EventHandler.add_to_wait_set

    reliable = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    node.create_subscription(String, 'strict', lambda _msg: None, reliable,
                             event_callbacks=SubscriptionEventCallbacks(incompatible_qos=incompatible.append))
    handlers = [w for w in node.waitables if isinstance(w, EventHandler)]  # the subject's, not the peer's

    def counted(handler, wait_set):
        added[0] += handler in handlers
        return add_to_wait_set(handler, wait_set)

    monkeypatch.setattr(EventHandler, 'add_to_wait_set', counted)
    publisher = peer.node.create_publisher(String, 'chatter', 1000)
    peer.until(lambda: publisher.get_subscription_count() > 0, 20.0, 'a subscriber on chatter')
    stop = threading.Event()

    def stream():
        while not stop.is_set():
            publisher.publish(String(data='s'))
            time.sleep(0.0005)  # the stream's pace, not a synchronisation

    streaming = threading.Thread(target=stream, daemon=True)
    streaming.start()
    try:
        peer.until(lambda: len(seen['messages']) > 50, 10.0, 'the stream to arrive')
        best_effort = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
        peer.node.create_publisher(String, 'strict', best_effort)
        peer.until(lambda: incompatible, 20.0, 'the incompatible QoS event')
        added[0], started = 0, time.monotonic()
        peer.until(lambda: time.monotonic() - started > 1.0, 5.0, 'a second of the stream')
        passes = added[0] / len(handlers)
    finally:
        stop.set()
        streaming.join(timeout=5.0)
    assert incompatible[0].total_count >= 1
    # At most one pass per EVENT_PASS_PERIOD, and some: a full pass every FULL_PASS_PERIOD would be 100.
    assert 1 <= passes <= (time.monotonic() - started) / EVENT_PASS_PERIOD + 2


@pytest.mark.parametrize('value', [-0.001, 0.5, float('nan')])
def test_busy_wait_out_of_its_range_is_refused_naming_it(value):
    with pytest.raises(ValueError, match='busy_wait'):
        SpinParameters(busy_wait=value)
