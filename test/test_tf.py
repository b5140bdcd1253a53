"""TF and the robot model as RViz, tf2 and Foxglove read them, from the real dynamics node.

Lockstep runs, answered by the probe, so every state is seen. The truth is the node's own
odometry and rotor speeds, and the vehicle figures: /tf must agree with the first, the
spin angles must integrate the second, the hubs and the URDF must follow the third.
"""

import math
from xml.etree import ElementTree

import numpy as np
import pytest
import yaml
from scipy.spatial.transform import Rotation
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import String
from tf2_msgs.msg import TFMessage

from hexa_bench.testing.lockstep import LockstepResponder
from hexa_common.core.vehicle import VehicleParameters
from hexa_common.ros.conversions import ns_from_time
from hexa_common.ros.interface import LATCHED_QOS

VEHICLE = VehicleParameters()
STATES = 60
STARTUP = 30.0
PROPELLERS = [f'propeller_{k}' for k in range(1, 7)]


def _spin_up(odometry):
    """Rotor speeds that change with time, so the spin angles are not a plain multiple of one speed."""
    t = ns_from_time(odometry.header.stamp) * 1e-9
    return [VEHICLE.hover_rotor_speed * (1.0 + 0.2 * math.sin(7.0 * t + k)) for k in range(6)]


def _by_stamp(messages, stamp_of=lambda m: ns_from_time(m.header.stamp)):
    found = {}
    for msg in messages:
        found.setdefault(stamp_of(msg), msg)
    return found


def _tf_stamp(msg):
    return ns_from_time(msg.transforms[0].header.stamp)


def _spin_angle(rotation):
    return (2.0 * math.atan2(rotation.z, rotation.w)) % (2.0 * math.pi)


def test_tf_follows_the_odometry_and_the_propellers_turn_with_the_rotors(probe, start_node):
    tf = probe.subscribe('/tf', TFMessage)
    static = probe.subscribe('/tf_static', TFMessage, LATCHED_QOS)
    description = probe.subscribe('robot_description', String, LATCHED_QOS)
    speeds = probe.subscribe('motor_speed', JointState)
    imu = probe.subscribe('imu', Imu)
    node = start_node('hexa_dynamics', 'dynamics_node', parameters={'lockstep': True})
    responder = LockstepResponder(probe, _spin_up)

    def common_stamps():
        return sorted(set(_by_stamp(tf, _tf_stamp)) & set(_by_stamp(speeds)) & set(_by_stamp(responder.states)))

    probe.spin_until(lambda: len(common_stamps()) >= STATES and static and description, STARTUP,
                     f'{STATES} periods of /tf', watch=[node])
    odometry, rotor_speeds, transforms = _by_stamp(responder.states), _by_stamp(speeds), _by_stamp(tf, _tf_stamp)
    stamps = common_stamps()[:STATES]
    assert stamps == [k * 4_000_000 for k in range(STATES)]  # every period, from t = 0
    for stamp in stamps:
        body, *propellers = transforms[stamp].transforms
        assert (body.header.frame_id, body.child_frame_id) == ('odom', 'base_link')
        assert [(p.header.frame_id, p.child_frame_id) for p in propellers] == [
            (f'rotor_{k}', f'propeller_{k}') for k in range(1, 7)]
        pose = odometry[stamp].pose.pose
        assert body.transform.translation.z == pose.position.z and body.transform.rotation == pose.orientation
        assert all(p.transform.rotation.w >= 0.0 for p in propellers)
    # Each angle advances by the trapezoid of the published speeds; rotor 1 (counter-clockwise from above)
    # turns positively about FLU's up z.
    for before, after in zip(stamps, stamps[1:]):
        dt = (after - before) * 1e-9
        for k in range(6):
            sign = VEHICLE.rotor_directions[k]
            turn = sign * 0.5 * (rotor_speeds[before].velocity[k] + rotor_speeds[after].velocity[k]) * dt
            expected = (_spin_angle(transforms[before].transforms[k + 1].transform.rotation) + turn) % (2 * math.pi)
            got = _spin_angle(transforms[after].transforms[k + 1].transform.rotation)
            assert abs((got - expected + math.pi) % (2 * math.pi) - math.pi) < 1e-9, (after, k)

    fixed = {t.child_frame_id: t for msg in static for t in msg.transforms}
    assert set(fixed) == {f'rotor_{k}' for k in range(1, 7)} | {'imu_link'}
    for k, angle in enumerate(VEHICLE.rotor_angles):
        hub = fixed[f'rotor_{k + 1}'].transform.translation
        assert fixed[f'rotor_{k + 1}'].header.frame_id == 'base_link'
        np.testing.assert_allclose([hub.x, hub.y, hub.z],
                                   [VEHICLE.arm_length * math.cos(angle), VEHICLE.arm_length * math.sin(angle), 0.0],
                                   atol=1e-12)
    assert imu[-1].header.frame_id == 'imu_link'

    robot = ElementTree.fromstring(description[-1].data)
    links = {link.get('name') for link in robot.iter('link')}
    assert links == {'base_link', 'imu_link', *fixed, *PROPELLERS}  # every link a frame that TF carries
    node.stop()


def test_a_world_hangs_every_vehicle_from_one_frame(probe, start_node, tmp_path):
    parameters = tmp_path / 'world.yaml'
    parameters.write_text(yaml.safe_dump({
        '/hexa_dynamics': {'ros__parameters': {'vehicles': ['/hexa1', '/hexa2'], 'lockstep': True}},
        '/hexa1/hexa_dynamics': {'ros__parameters': {'frame_prefix': 'hexa1/', 'initial_position': [2.0, 0.0, 0.0]}},
        '/hexa2/hexa_dynamics': {'ros__parameters': {'frame_prefix': 'hexa2/', 'frame_convention': 'ned',
                                                     'arm_length': 0.3}},
    }))
    static = probe.subscribe('/tf_static', TFMessage, LATCHED_QOS)
    descriptions = {ns: probe.subscribe(f'/{ns}/robot_description', String, LATCHED_QOS) for ns in ('hexa1', 'hexa2')}
    tf = probe.subscribe('/tf', TFMessage)
    node = start_node('hexa_dynamics', 'dynamics_node', ros_args=['--params-file', str(parameters)])
    for ns in ('hexa1', 'hexa2'):
        LockstepResponder(probe, lambda _odometry: [0.0] * 6, f'/{ns}')
    probe.spin_until(lambda: static and len(tf) >= 3 and all(descriptions.values()), STARTUP, 'a world on /tf',
                     watch=[node])

    fixed = {t.child_frame_id: t for t in static[-1].transforms}
    enu, ned = fixed['hexa1/odom'], fixed['hexa2/odom_ned']
    assert enu.header.frame_id == ned.header.frame_id == 'world'
    assert (enu.transform.rotation.w, enu.transform.translation.x) == (1.0, 0.0)  # odom shares the world's origin
    r = ned.transform.rotation
    # NED's north, east and down are ENU's y, x and -z.
    np.testing.assert_allclose(Rotation.from_quat([r.x, r.y, r.z, r.w]).as_matrix(),
                               [[0, 1, 0], [1, 0, 0], [0, 0, -1]], atol=1e-15)
    assert fixed['hexa2/rotor_1'].header.frame_id == 'hexa2/base_link_frd'
    hub = fixed['hexa2/rotor_1'].transform.translation
    assert math.hypot(hub.x, hub.y) == pytest.approx(0.3)  # the vehicle's own figures
    bodies = {t.child_frame_id: t.header.frame_id for msg in tf for t in msg.transforms}
    assert bodies['hexa1/base_link'] == 'hexa1/odom' and bodies['hexa2/base_link_frd'] == 'hexa2/odom_ned'
    for ns, body in (('hexa1', 'hexa1/base_link'), ('hexa2', 'hexa2/base_link_frd')):
        robot = ElementTree.fromstring(descriptions[ns][-1].data)
        assert robot.get('name') == ns and robot.find('link').get('name') == body
    node.stop()


def test_a_rotor_fault_keeps_the_robot_model_and_a_new_arm_rebuilds_it(probe, start_node):
    """A motor fault changes no frame: the URDF and /tf_static stay as they were (they were rebuilt and sent
    again on every fault); a new arm length moves the hubs, and both follow at once."""
    from diagnostic_msgs.msg import DiagnosticArray

    from hexa_common.ros.diagnostics import diagnostic_values

    static = probe.subscribe('/tf_static', TFMessage, LATCHED_QOS)
    description = probe.subscribe('robot_description', String, LATCHED_QOS)
    diagnostics = probe.subscribe('/diagnostics', DiagnosticArray)
    node = start_node('hexa_dynamics', 'dynamics_node', parameters={'lockstep': True})
    probe.spin_until(lambda: description and static, STARTUP, 'the robot model', watch=[node])
    assert probe.set_parameter('/hexa_dynamics', 'rotor_failed', [False, False, True, False, False, False]).successful

    def reported(fault):
        return any(diagnostic_values(m, 'hexa_dynamics').get('active_faults') == fault for m in diagnostics)

    probe.spin_until(lambda: reported('rotor 3 stopped'), 10.0, 'the fault in /diagnostics', watch=[node])
    assert (len(description), len(static)) == (1, 1)
    assert probe.set_parameter('/hexa_dynamics', 'arm_length', 0.3).successful
    probe.spin_until(lambda: len(description) == 2 and len(static) == 2, 10.0, 'the new robot model', watch=[node])
    hub = next(t for t in static[-1].transforms if t.child_frame_id == 'rotor_1')
    assert math.hypot(hub.transform.translation.x, hub.transform.translation.y) == pytest.approx(0.3)
    assert description[0].data != description[1].data
