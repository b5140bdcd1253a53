"""A rotor stops mid-hover over real topics: the dynamics node is told, the controller node is not.

The vehicle hovers at 2 m in lockstep; the probe, a lockstep recorder, holds the world at
t = 5 s while it sets `rotor_failed` on the dynamics node, then lets it go on to 11 s. The
controller must find the stopped rotor from `motor_speed` and mix around it. Firefly (PNPNPN)
rotors 1 and 2 (one of each spin) and every PPNNPN rotor the attainable-set analysis calls
survivable: altitude within 0.1 m from 3 s after the stop, horizontal error under 0.3 m, no
ground contact; PPNNPN keeps its heading within 10 degrees as well.
"""

import math
import pathlib

import numpy as np
import pytest
import yaml
from ament_index_python.packages import get_package_share_directory
from diagnostic_msgs.msg import DiagnosticArray
from scipy.spatial.transform import Rotation

from hexa_bench.study.authority import authority
from hexa_bench.testing.lockstep import LockstepRecorder
from hexa_common.core.vehicle import VehicleParameters
from hexa_common.ros.conversions import ns_from_time
from hexa_common.ros.diagnostics import diagnostic_values

STARTUP = 30.0
FAIL_NS, END_NS = 5_000_000_000, 11_000_000_000  # 3 s of it settled
CONFIG = pathlib.Path(get_package_share_directory('hexa_common')) / 'config'


def _vehicle(name):
    return VehicleParameters.from_mapping(yaml.safe_load((CONFIG / name).read_text())['/**']['ros__parameters'])


def _survivable(name):
    return [k for k in range(1, 7) if authority(_vehicle(name), failed=[k]).controllable]


CASES = [('firefly.yaml', 1), ('firefly.yaml', 2)] + [
    ('firefly_ppnnpn.yaml', k) for k in _survivable('firefly_ppnnpn.yaml')]


@pytest.mark.parametrize('vehicle_file, rotor', CASES)
def test_a_rotor_stopped_in_flight_is_found_and_flown_around(probe, start_node, vehicle_file, rotor):
    files = ['--params-file', str(CONFIG / vehicle_file)]
    diagnostics = probe.subscribe('/diagnostics', DiagnosticArray)
    controller = start_node('hexa_control', 'controller_node', ros_args=files, parameters={'use_sim_time': True})
    recorder = LockstepRecorder(probe)
    recorder.hold(FAIL_NS)
    world = start_node('hexa_dynamics', 'dynamics_node', ros_args=files, parameters={
        'lockstep': True, 'lockstep_recorders': [probe.node.get_fully_qualified_name()],
        'initial_position': [0.0, 0.0, 2.0]})
    nodes = [controller, world]
    probe.spin_until(lambda: recorder.holding, STARTUP + 60.0, 'the world at t = 5 s', watch=nodes)
    assert probe.set_parameter('/hexa_dynamics', 'rotor_failed', [k == rotor for k in range(1, 7)]).successful
    recorder.hold(None)
    probe.spin_until(lambda: ns_from_time(recorder.states[-1].header.stamp) >= END_NS, 120.0, '11 s of sim time',
                     watch=nodes)
    by_stamp = {ns_from_time(m.header.stamp): m for m in recorder.states}
    after = [by_stamp[s] for s in sorted(by_stamp) if s >= FAIL_NS]
    settled = [m for m in after if ns_from_time(m.header.stamp) >= FAIL_NS + 3_000_000_000]
    altitude_error = max(abs(m.pose.pose.position.z - 2.0) for m in settled)
    horizontal = max(math.hypot(m.pose.pose.position.x, m.pose.pose.position.y) for m in after)
    lowest = min(m.pose.pose.position.z for m in after)
    headings = np.degrees([Rotation.from_quat([m.pose.pose.orientation.x, m.pose.pose.orientation.y,
                                               m.pose.pose.orientation.z, m.pose.pose.orientation.w]).as_euler('ZYX')[0]
                           for m in after])
    yaw_rate = np.mean([m.twist.twist.angular.z for m in after])
    found = next(v for msg in reversed(diagnostics) if (v := diagnostic_values(msg, 'hexa_controller'))
                 and v.get('stopped_rotors') not in (None, 'none'))
    detected_at = float(found['first_failure_detected_s'])
    print(f'{vehicle_file} rotor {rotor}: detected after {detected_at - FAIL_NS * 1e-9:.3f} s, altitude loss '
          f'{2.0 - lowest:.3f} m, altitude error {altitude_error:.3f} m from 3 s on, horizontal {horizontal:.3f} m, '
          f'mean yaw rate {yaw_rate:+.3f} rad/s, largest heading change {np.abs(headings).max():.1f} deg')
    assert found['stopped_rotors'] == str(rotor) and 0.0 < detected_at - FAIL_NS * 1e-9 < 0.5
    # The Firefly gives up yaw after any stop; PPNNPN keeps it after the stops it survives.
    assert found['holds_yaw'] == str('ppnnpn' in vehicle_file)
    assert lowest > 1.5 and altitude_error < 0.1 and horizontal < 0.3
    if 'ppnnpn' in vehicle_file:
        assert np.abs(headings).max() < 10.0


def test_the_controller_gives_up_yaw_exactly_where_the_analysis_finds_control_lost():
    """The controller's own test (yaw torque of both signs at level hover) and the study's ACAI
    agree on every single and pair of stops, for both layouts."""
    import dataclasses

    from hexa_bench.study.authority import LAYOUTS, layout_tables
    from hexa_control.control.allocation import ControlAllocator

    firefly = _vehicle('firefly.yaml')
    for layout, table in layout_tables(firefly, 2).items():
        vehicle = dataclasses.replace(firefly, rotor_directions=LAYOUTS[layout])
        for analysed in table:
            allocator = ControlAllocator(vehicle, [k - 1 for k in analysed.failed])
            assert allocator.holds_yaw == analysed.controllable, (layout, analysed.failed)
    assert len(table) == 1 + 6 + 15  # none, every single stop and every pair


def _forged(stamp_ns, speed_of_rotor_1=0.0):
    from sensor_msgs.msg import JointState

    from hexa_common.ros.conversions import time_from_ns

    firefly = _vehicle('firefly.yaml')
    msg = JointState(name=list(firefly.rotor_names), velocity=[speed_of_rotor_1] + [firefly.hover_rotor_speed] * 5)
    msg.header.stamp = time_from_ns(stamp_ns)
    return msg


def test_forged_motor_speed_over_the_topic_cannot_make_a_healthy_vehicle_give_up_a_rotor(probe, start_node):
    """A stray publisher on motor_speed claims rotor 1 stopped: a burst of three messages 0.06 s apart
    (which made the controller give up a healthy rotor, and with it the Firefly's yaw, for good), the
    same in the past, and then one forgery racing the world's own reading at every state for a second,
    half of them a period ahead. The vehicle keeps its heading; every forgery outside the clock is counted."""
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState

    files = ['--params-file', str(CONFIG / 'firefly.yaml')]
    diagnostics = probe.subscribe('/diagnostics', DiagnosticArray)
    controller = start_node('hexa_control', 'controller_node', ros_args=files, parameters={'use_sim_time': True})
    recorder = LockstepRecorder(probe)
    recorder.hold(1_000_000_000)
    world = start_node('hexa_dynamics', 'dynamics_node', ros_args=files, parameters={
        'lockstep': True, 'lockstep_recorders': [probe.node.get_fully_qualified_name()],
        'initial_position': [0.0, 0.0, 2.0]})
    nodes = [controller, world]
    forger = probe.publisher('motor_speed', JointState, 100)
    probe.spin_until(lambda: recorder.holding and forger.get_subscription_count() >= 1, STARTUP + 30.0,
                     'the world held at t = 1 s, with the controller on motor_speed', watch=nodes)
    held = 1_000_000_000

    def refused(kind):  # the controller's newest count of one kind of refused reading
        return next((int(v[kind]) for msg in reversed(diagnostics)
                     if (v := diagnostic_values(msg, 'hexa_controller'))), 0)

    # The forger's publisher matched the controller, but the controller may not have matched it yet (DDS
    # discovery is two one-way handshakes) and drops what comes first: the burst goes again, a bounded
    # number of times, until the controller has counted it, at its steady 2 Hz report.
    for attempt in range(1, 11):
        for offset in (0, 60_000_000, 120_000_000, -120_000_000, -60_000_000):  # a burst ahead, then one behind
            forger.publish(_forged(held + offset))
        try:
            probe.spin_until(lambda: refused('rejected_motor_speed_future') >= 2
                             and refused('rejected_motor_speed_stale') >= 2, 2.0, 'the burst counted', watch=nodes)
            break
        except TimeoutError:
            assert attempt < 10, 'the controller never counted the forged burst'
    racing = {'left': 250}

    def race(clock):  # one forgery per state, for a second of sim time, every other one a period ahead
        if racing['left'] > 0:
            racing['left'] -= 1
            forger.publish(_forged(ns_from_time(clock.clock) + 4_000_000 * (racing['left'] % 2)))

    probe.subscribe('/clock', Clock, qos=1000, callback=race, keep=False)
    recorder.hold(5_000_000_000)
    probe.spin_until(lambda: recorder.holding and racing['left'] == 0, 120.0, '5 s of sim time', watch=nodes)
    probe.spin_until(lambda: len(diagnostics) > 4, 10.0, 'the controller to report')
    report = next(v for msg in reversed(diagnostics) if (v := diagnostic_values(msg, 'hexa_controller')))
    after = [m for m in recorder.states if ns_from_time(m.header.stamp) >= held]
    headings = np.degrees([Rotation.from_quat([m.pose.pose.orientation.x, m.pose.pose.orientation.y,
                                               m.pose.pose.orientation.z, m.pose.pose.orientation.w]).as_euler('ZYX')[0]
                           for m in after])
    print(f"forged: stopped_rotors {report['stopped_rotors']}, future {report['rejected_motor_speed_future']}, "
          f"stale {report['rejected_motor_speed_stale']}, largest heading {np.abs(headings).max():.3f} deg")
    assert report['stopped_rotors'] == 'none' and report['rotor_failures_detected'] == 'none'
    assert int(report['rejected_motor_speed_future']) >= 2 and int(report['rejected_motor_speed_stale']) >= 2
    assert np.abs(headings).max() < 1.0 and min(m.pose.pose.position.z for m in after) > 1.9
