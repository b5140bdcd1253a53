"""`controller_host`: one process, a `/<ns>/hexa_controller` per vehicle, each as `controller_node` would be.

The host runs as a process on a private domain; the probe plays the dynamics node for two
vehicles over their real topics. Each vehicle answers its own odometry with its own stamp,
reads its own section of the parameter file, refuses its own bad input and takes its own
parameter changes, and the other vehicle does not notice.
"""

import math
import signal

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState

from hexa_common.core.vehicle import VehicleParameters
from hexa_common.ros.conversions import ns_from_time, time_from_ns
from hexa_common.ros.diagnostics import status_values

VEHICLES = ('/hexa1', '/hexa2')
PARAMETERS = """\
/hexa_controller_host:
  ros__parameters:
    vehicles: ['/hexa1', '/hexa2']
/**:
  ros__parameters:
    rate_kp: 20.0
    use_sim_time: true
/hexa1/hexa_controller:
  ros__parameters:
    frame_prefix: hexa1/
/hexa2/hexa_controller:
  ros__parameters:
    frame_prefix: hexa2/
    rate_kp: 30.0
"""
PERIOD_NS = 4_000_000


def _odometry(namespace, stamp_ns, z=3.0):
    msg = Odometry()
    msg.header.frame_id = f'{namespace.strip("/")}/odom'
    msg.child_frame_id = f'{namespace.strip("/")}/base_link'
    msg.header.stamp = time_from_ns(stamp_ns)
    msg.pose.pose.position.z = z
    return msg


def _host(start_node, tmp_path, environment=None):
    parameters = tmp_path / 'host.yaml'
    parameters.write_text(PARAMETERS)
    return start_node('hexa_control', 'controller_host', ros_args=['--params-file', str(parameters)],
                      environment=environment)


def test_each_hosted_controller_answers_its_own_vehicle_with_its_own_parameters(probe, start_node, tmp_path):
    host = _host(start_node, tmp_path)
    commands = {ns: probe.subscribe(f'{ns}/command/motor_speed', JointState, qos=1000) for ns in VEHICLES}
    diagnostics = probe.subscribe('/diagnostics', DiagnosticArray)
    odometry = {ns: probe.publisher(f'{ns}/odom', Odometry) for ns in VEHICLES}
    for ns in VEHICLES:
        probe.wait_for_subscribers(f'{ns}/odom')
    assert probe.get_parameter('/hexa1/hexa_controller', 'rate_kp') == 20.0  # '/**' of the file
    assert probe.get_parameter('/hexa2/hexa_controller', 'rate_kp') == 30.0  # its own section
    assert probe.get_parameter('/hexa2/hexa_controller', 'frame_prefix') == 'hexa2/'
    # One /clock subscription for the whole process, the host's: its hosted clocks follow it. (A
    # subscription's node shows as _NODE_NAME_UNKNOWN_ until discovery has matched it to its node.)
    def clock_subscribers():
        return sorted(f'{i.node_namespace.rstrip("/")}/{i.node_name}'
                      for i in probe.node.get_subscriptions_info_by_topic('/clock'))

    probe.spin_until(lambda: '_NODE_NAME_UNKNOWN_' not in str(clock_subscribers()), 20.0,
                     "every /clock subscription's node to be known", watch=[host])
    assert clock_subscribers() == ['/hexa_controller_host']

    periods = 30
    for k in range(1, periods + 1):
        odometry['/hexa1'].publish(_odometry('/hexa1', k * PERIOD_NS))
        # hexa2 gets a NaN state each period besides its good one: refused and counted, there only
        bad = _odometry('/hexa2', k * PERIOD_NS)
        bad.pose.pose.position.x = math.nan
        odometry['/hexa2'].publish(bad)
        odometry['/hexa2'].publish(_odometry('/hexa2', k * PERIOD_NS, z=5.0))
        probe.spin_until(lambda n=k: all(len(commands[ns]) >= n for ns in VEHICLES), 10.0,
                         f'both vehicles to answer period {k}', watch=[host])
    for ns in VEHICLES:
        stamps = [ns_from_time(m.header.stamp) for m in commands[ns]]
        print(f'{ns}: {len(stamps)} commands, last {list(commands[ns][-1].velocity)}')
        assert stamps == [k * PERIOD_NS for k in range(1, periods + 1)]  # each its own, in order, once
        assert all(math.isfinite(w) for m in commands[ns] for w in m.velocity)
    hover = VehicleParameters().hover_rotor_speed
    assert abs(np.mean(commands['/hexa1'][-1].velocity) - hover) < 0.2 * hover  # holds where it is

    def refused(namespace):  # the newest count of the controller's status (hardware_id: its namespace)
        counts = [int(status_values(status).get('rejected_odometry_non_finite', 0)) for m in diagnostics
                  for status in m.status if status.hardware_id == namespace and 'hexa_controller' in status.name]
        return counts[-1] if counts else -1

    probe.spin_until(lambda: refused('/hexa2') == periods and refused('/hexa1') == 0, 10.0,
                     'each controller to say what it refused', watch=[host])

    assert probe.set_parameter('/hexa1/hexa_controller', 'mode', 'attitude').successful
    assert probe.get_parameter('/hexa1/hexa_controller', 'mode') == 'attitude'
    assert probe.get_parameter('/hexa2/hexa_controller', 'mode') == 'position'
    assert not probe.set_parameter('/hexa2/hexa_controller', 'rate_kp', -3.0).successful

    host.process.send_signal(signal.SIGTERM)
    assert host.wait(timeout=20.0) == 0


def test_a_host_without_vehicles_or_with_a_bad_one_does_not_start(start_node, tmp_path):
    empty = start_node('hexa_control', 'controller_host')
    assert empty.wait(timeout=30.0) == 1
    assert 'vehicles must name at least one namespace' in empty.output
    (tmp_path / 'bad.yaml').write_text(PARAMETERS + '    max_tilt: 3.0\n')
    bad = start_node('hexa_control', 'controller_host', ros_args=['--params-file', str(tmp_path / 'bad.yaml')])
    assert bad.wait(timeout=30.0) == 1
    assert 'bad.yaml line 15' in bad.output and 'max_tilt' in bad.output  # where, in which file, and what
    (tmp_path / 'clock.yaml').write_text(PARAMETERS + '    use_sim_time: false\n')  # hexa2 alone off sim time
    apart = start_node('hexa_control', 'controller_host', ros_args=['--params-file', str(tmp_path / 'clock.yaml')])
    assert apart.wait(timeout=30.0) == 1
    assert "/hexa2/hexa_controller: use_sim_time must be the host's (True)" in apart.output


def test_on_stock_rclpy_each_hosted_controller_keeps_its_own_clock_and_still_answers(probe, start_node, tmp_path):
    """HEXA_RCLPY=stock: rclpy's public API only (rclpy_private): every hosted node subscribes to /clock
    itself, the host spins on rclpy's executor, and each vehicle is answered as before."""
    host = _host(start_node, tmp_path, environment={'HEXA_RCLPY': 'stock'})
    commands = {ns: probe.subscribe(f'{ns}/command/motor_speed', JointState, qos=1000) for ns in VEHICLES}
    odometry = {ns: probe.publisher(f'{ns}/odom', Odometry) for ns in VEHICLES}
    for ns in VEHICLES:
        probe.wait_for_subscribers(f'{ns}/odom')

    def clock_subscribers():
        return sorted(f'{i.node_namespace.rstrip("/")}/{i.node_name}'
                      for i in probe.node.get_subscriptions_info_by_topic('/clock'))

    probe.spin_until(lambda: len(clock_subscribers()) == 3 and '_NODE_NAME_UNKNOWN_' not in str(clock_subscribers()),
                     20.0, 'a /clock subscription per node', watch=[host])
    assert clock_subscribers() == ['/hexa1/hexa_controller', '/hexa2/hexa_controller', '/hexa_controller_host']
    for k in range(1, 11):
        for ns in VEHICLES:
            odometry[ns].publish(_odometry(ns, k * PERIOD_NS))
        probe.spin_until(lambda n=k: all(len(commands[ns]) >= n for ns in VEHICLES), 10.0,
                         f'both vehicles to answer period {k}', watch=[host])
    for ns in VEHICLES:
        assert [ns_from_time(m.header.stamp) for m in commands[ns]] == [k * PERIOD_NS for k in range(1, 11)]
    host.process.send_signal(signal.SIGTERM)
    assert host.wait(timeout=20.0) == 0
