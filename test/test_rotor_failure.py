"""A rotor stops mid-hover over real topics: the dynamics node is told, the controller node is not.

The vehicle hovers at 2 m in lockstep; the probe, a lockstep recorder, holds the world at
t = 5 s while it sets `rotor_failed` on the dynamics node, then lets it go on to 15 s. The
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
from hexa_dynamics.physics.params import VehicleParameters
from hexa_dynamics.ros.conversions import ns_from_time
from hexa_dynamics.ros.diagnostics import diagnostic_values

STARTUP = 30.0
FAIL_NS, END_NS = 5_000_000_000, 15_000_000_000
CONFIG = pathlib.Path(get_package_share_directory('hexa_dynamics')) / 'config'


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
    probe.spin_until(lambda: ns_from_time(recorder.states[-1].header.stamp) >= END_NS, 120.0, '15 s of sim time',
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
