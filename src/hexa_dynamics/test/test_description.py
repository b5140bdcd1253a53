"""The vehicle's frames and URDF follow its figures, checked against scipy's Rotation and the geometry."""

import math
from xml.etree import ElementTree

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from hexa_common.core.frames import frame_convention
from hexa_common.core.vehicle import VehicleParameters, allocation_matrix, rotor_hub_positions
from hexa_dynamics.description.frame_tree import PROPELLER_LIFT, PropellerAngles, frame_tree, rotation_about_z
from hexa_dynamics.description.urdf import blade_radius, robot_description

FIREFLY = VehicleParameters()
QUAD = VehicleParameters(rotor_angles=[math.radians(a) for a in (45, 135, 225, 315)],
                         rotor_directions=[1, -1, 1, -1], arm_length=0.17)


def _numbers(text):
    return np.array([float(v) for v in text.split()])


def test_hubs_give_the_allocation_torques_as_r_cross_f():
    k = FIREFLY.thrust_coefficient
    for column, hub in zip(allocation_matrix(FIREFLY).T, rotor_hub_positions(FIREFLY)):
        torque = np.cross(hub, [0.0, 0.0, -k])  # unit squared speed: thrust k along -z_B
        np.testing.assert_allclose(column[1:3], torque[:2], rtol=1e-15, atol=1e-20)


@pytest.mark.parametrize('vehicle', [FIREFLY, QUAD], ids=['firefly', 'quad'])
def test_flu_hubs_are_the_frd_hubs_turned_half_a_turn_about_x(vehicle):
    tree = frame_tree(vehicle, frame_convention('enu'))
    flu = np.array([rotor.translation for rotor in tree.rotors])
    np.testing.assert_allclose(flu, Rotation.from_rotvec([math.pi, 0.0, 0.0]).apply(rotor_hub_positions(vehicle)),
                               atol=1e-15)
    # Seen from above (FLU z up), rotor k sits at its azimuth, counter-clockwise from the nose.
    np.testing.assert_allclose(np.hypot(flu[:, 0], flu[:, 1]), vehicle.arm_length)
    np.testing.assert_allclose(np.unwrap(np.arctan2(flu[:, 1], flu[:, 0])), vehicle.rotor_angles)
    assert len(tree.propellers) == vehicle.rotor_count


def test_frame_ids_carry_the_prefix_and_the_convention():
    tree = frame_tree(FIREFLY, frame_convention('ned', 'hexa2/'), 'hexa2/')
    assert tree.body == 'hexa2/base_link_frd'
    assert [r.child for r in tree.rotors] == [f'hexa2/rotor_{k}' for k in range(1, 7)]
    assert [(p.parent, p.child) for p in tree.propellers] == [(f'hexa2/rotor_{k}', f'hexa2/propeller_{k}')
                                                              for k in range(1, 7)]
    assert tree.imu.child == 'hexa2/imu_link'
    # FRD's z points down: the propellers sit at negative z, and rotor 1 (CCW from above) turns negatively.
    assert tree.propellers[0].translation[2] == pytest.approx(-PROPELLER_LIFT * FIREFLY.arm_length)
    assert tree.spin_signs == (-1.0, 1.0, -1.0, 1.0, -1.0, 1.0)


def test_propeller_angle_integrates_the_speed_exactly_for_a_linear_ramp():
    angles = PropellerAngles([1.0, -1.0])
    angles.update([0.0, 0.0], 0)
    angles.update([100.0, 100.0], 500_000_000)  # linear ramp 0 -> 100 rad/s over 0.5 s: 25 rad
    assert angles.angles[0] == pytest.approx(25.0 % (2 * math.pi), abs=1e-12)
    assert angles.angles[1] == pytest.approx(-25.0 % (2 * math.pi), abs=1e-12)
    held = list(angles.update([999.0, 999.0], 500_000_000))  # a republish of the same stamp: no turn
    assert held == angles.angles and angles.update([0.0, 0.0], 400_000_000) == held  # nor for an older one
    assert all(0.0 <= a < 2 * math.pi for a in angles.angles)


def test_rotation_about_z_is_scipys():
    w, x, y, z = rotation_about_z(1.2)
    np.testing.assert_allclose(Rotation.from_quat([x, y, z, w]).as_rotvec(), [0.0, 0.0, 1.2], atol=1e-15)


def _urdf(vehicle, convention='enu', prefix=''):
    tree = frame_tree(vehicle, frame_convention(convention, prefix), prefix)
    return tree, ElementTree.fromstring(robot_description(vehicle, tree))


@pytest.mark.parametrize('vehicle', [FIREFLY, QUAD], ids=['firefly', 'quad'])
def test_urdf_is_one_tree_on_the_published_frames(vehicle):
    tree, robot = _urdf(vehicle, prefix='hexa1/')
    links = {link.get('name') for link in robot.iter('link')}
    frames = {tree.body, tree.imu.child, *(r.child for r in tree.rotors), *(p.child for p in tree.propellers)}
    assert links == frames
    children = [joint.find('child').get('link') for joint in robot.iter('joint')]
    assert sorted(children) == sorted(frames - {tree.body})  # every link but the root has one parent
    fixed = {f.child: f for f in (*tree.fixed, *tree.propellers)}
    for joint in robot.iter('joint'):
        frame = fixed[joint.find('child').get('link')]
        assert joint.find('parent').get('link') == frame.parent
        np.testing.assert_allclose(_numbers(joint.find('origin').get('xyz')), frame.translation, atol=1e-12)
        spins = frame in tree.propellers
        assert joint.get('type') == ('continuous' if spins else 'fixed')
    inertia = robot.find('link/inertial/inertia')
    assert [float(inertia.get(k)) for k in ('ixx', 'iyy', 'izz')] == pytest.approx(vehicle.inertia)
    assert float(robot.find('link/inertial/mass').get('value')) == pytest.approx(vehicle.mass)


def test_urdf_arms_point_at_their_hubs_and_blades_do_not_touch():
    tree, robot = _urdf(FIREFLY)
    body = robot.find('link')
    arms = [v for v in body.iter('visual') if v.get('name').startswith('arm_')]
    assert len(arms) == FIREFLY.rotor_count
    for arm, rotor in zip(arms, tree.rotors):
        origin = arm.find('origin')
        axis = Rotation.from_euler('xyz', _numbers(origin.get('rpy'))).apply([0.0, 0.0, 1.0])  # URDF rpy: fixed axes
        hub = np.array(rotor.translation)
        np.testing.assert_allclose(axis, hub / np.linalg.norm(hub), atol=1e-10)
        np.testing.assert_allclose(_numbers(origin.get('xyz')), hub / 2, atol=1e-12)
    closest = min(np.linalg.norm(np.subtract(a.translation, b.translation))
                  for i, a in enumerate(tree.rotors) for b in tree.rotors[i + 1:])
    assert 2 * blade_radius(FIREFLY) < closest


def test_urdf_follows_the_vehicle_file():
    _, longer = _urdf(VehicleParameters(arm_length=0.3))
    first = next(j for j in longer.iter('joint') if j.get('type') == 'fixed')
    assert np.linalg.norm(_numbers(first.find('origin').get('xyz'))) == pytest.approx(0.3)
