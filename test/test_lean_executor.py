"""The suite's LeanExecutor serves every kind of entity a node has, as rclpy's executor does,
with and without a busy wait.

A node under test spins on LeanExecutor in a thread of this process, in an rclpy context of
its own on the test's private domain; the probe talks to it over real topics and services.
"""

import threading

import pytest
import rclpy
from rclpy.context import Context
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from std_msgs.msg import String
from std_srvs.srv import Trigger

from hexa_dynamics.lean_executor import LeanExecutor


@pytest.fixture(params=[0.0, 0.002], ids=['sleeping', 'busy_wait'])
def served(domain_id, request):
    """A node with a subscription, timers, a service, a guard condition and parameters, spinning."""
    context = Context()
    rclpy.init(context=context, domain_id=domain_id, signal_handler_options=SignalHandlerOptions.NO)
    node = Node('lean_subject', context=context)
    node.busy_wait = request.param  # s the executor polls subscriptions before it sleeps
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
    executor = LeanExecutor(context=context)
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


def test_subscriptions_timers_guards_and_async_callbacks_run(probe, served):
    node, seen, guard = served
    echoes = probe.subscribe('echo', String)
    publisher = probe.publisher('chatter', String, qos=100)
    probe.wait_for_subscribers('chatter')
    # Until the probe hears an echo, its echo subscription may not be matched yet.
    probe.spin_until(lambda: publisher.publish(String(data='hello')) or echoes, 10.0, 'a first echo')
    for i in range(20):
        publisher.publish(String(data=f'm{i}'))

    def numbered():
        return [m.data for m in echoes if m.data != 'HELLO']

    probe.spin_until(lambda: len(numbered()) == 20, 10.0, '20 echoes')
    assert numbered() == [f'M{i}' for i in range(20)]  # every message, in order
    guard.trigger()
    probe.spin_until(lambda: seen['guard'] == 1 and seen['ticks'] > 20 and seen['async'] > 3, 10.0,
                     'the guard callback and repeated timer ticks')


def test_services_and_parameters_are_answered(probe, served):
    node, _seen, _guard = served
    assert probe.call(Trigger, '/ping', Trigger.Request(), timeout=10.0).message == 'pong'
    assert probe.set_parameter('/lean_subject', 'gain', 2.5).successful
    assert probe.get_parameter('/lean_subject', 'gain') == 2.5
    assert node.get_parameter('gain').value == 2.5


def test_a_new_entity_is_waited_on(probe, served):
    node, _seen, _guard = served
    late = []
    node.create_subscription(String, 'late', lambda msg: late.append(msg.data), 10)
    publisher = probe.publisher('late', String)
    probe.wait_for_subscribers('late')
    probe.spin_until(lambda: publisher.publish(String(data='x')) or late, 10.0, 'the late subscription to hear')
    assert late[0] == 'x'
