"""A URDF of the vehicle, generated from its figures, so that the robot model follows the vehicle file.

Pure: no ROS. The links are the frames of `frame_tree`, named with their full frame ids
(prefix included), so a viewer draws the model on the published TF without a prefix
setting: the body (a hull, one arm per rotor, the vehicle's mass and inertia), a motor per
rotor hub (fixed joint), a two-bladed propeller on each motor (continuous joint about the
hub's z axis, coloured by spin direction), and the IMU (fixed joint).

Sizes that the vehicle file does not give (hull, motor, blade) are drawn in proportion to
the arm length; a blade is as long as the closest two hubs allow without touching.
"""

from __future__ import annotations

import math
from xml.etree import ElementTree

from hexa_common.core.vehicle import VehicleParameters
from hexa_dynamics.description.frame_tree import FixedFrame, FrameTree

# (rgba) of what the model draws
COLOURS = {'frame': '0.25 0.25 0.28 1', 'motor': '0.6 0.6 0.62 1',
           'propeller_ccw': '0.15 0.45 0.85 0.9', 'propeller_cw': '0.9 0.5 0.1 0.9', 'imu': '0.1 0.7 0.3 1'}
BLADE_SHARE = 0.9  # share of half the closest hub spacing a blade reaches


def _numbers(values: tuple[float, ...] | list[float]) -> str:
    return ' '.join(f'{v:.12g}' for v in values)


def _add_visual(link: ElementTree.Element, name: str, geometry: tuple[str, dict[str, str]], material: str, *,
                xyz: tuple[float, ...] = (0.0, 0.0, 0.0), rpy: tuple[float, ...] = (0.0, 0.0, 0.0)) -> None:
    visual = ElementTree.SubElement(link, 'visual', name=name)
    ElementTree.SubElement(visual, 'origin', xyz=_numbers(xyz), rpy=_numbers(rpy))
    shape = ElementTree.SubElement(visual, 'geometry')
    ElementTree.SubElement(shape, geometry[0], **geometry[1])
    ElementTree.SubElement(visual, 'material', name=material)


def _add_joint(robot: ElementTree.Element, frame: FixedFrame, kind: str = 'fixed') -> ElementTree.Element:
    joint = ElementTree.SubElement(robot, 'joint', name=f'{frame.child}_joint', type=kind)
    ElementTree.SubElement(joint, 'parent', link=frame.parent)
    ElementTree.SubElement(joint, 'child', link=frame.child)
    ElementTree.SubElement(joint, 'origin', xyz=_numbers(frame.translation), rpy='0 0 0')
    return joint


def blade_radius(vehicle: VehicleParameters) -> float:
    """Propeller radius drawn, m: short of the closest two hubs' half spacing."""
    angles = sorted(a % (2.0 * math.pi) for a in vehicle.rotor_angles)
    gaps = [b - a for a, b in zip(angles, angles[1:])] + [angles[0] + 2.0 * math.pi - angles[-1]]
    return BLADE_SHARE * vehicle.arm_length * math.sin(0.5 * min(gaps))


def robot_description(vehicle: VehicleParameters, tree: FrameTree, name: str = 'hexacopter') -> str:
    """The URDF (an XML string) of a vehicle on the frames of `tree`."""
    robot = ElementTree.Element('robot', name=name)
    for material, rgba in COLOURS.items():
        ElementTree.SubElement(ElementTree.SubElement(robot, 'material', name=material), 'color', rgba=rgba)
    up, arm = tree.up, vehicle.arm_length

    body = ElementTree.SubElement(robot, 'link', name=tree.body)
    inertial = ElementTree.SubElement(body, 'inertial')
    ElementTree.SubElement(inertial, 'origin', xyz='0 0 0', rpy='0 0 0')
    ElementTree.SubElement(inertial, 'mass', value=f'{vehicle.mass:.9g}')
    ixx, iyy, izz = vehicle.inertia
    ElementTree.SubElement(inertial, 'inertia', ixx=f'{ixx:.9g}', ixy='0', ixz='0', iyy=f'{iyy:.9g}', iyz='0',
                           izz=f'{izz:.9g}')
    _add_visual(body, 'hull', ('cylinder', {'radius': f'{0.3 * arm:.9g}', 'length': f'{0.2 * arm:.9g}'}), 'frame')
    for rotor in tree.rotors:
        x, y, _ = rotor.translation
        # A cylinder's axis is its z: pitch it onto x, then turn it towards the hub.
        _add_visual(body, f'arm_{rotor.child}', ('cylinder', {'radius': f'{0.04 * arm:.9g}', 'length': f'{arm:.9g}'}),
                    'frame', xyz=(0.5 * x, 0.5 * y, 0.0), rpy=(0.0, 0.5 * math.pi, math.atan2(y, x)))
    collision = ElementTree.SubElement(body, 'collision', name='envelope')
    ElementTree.SubElement(ElementTree.SubElement(collision, 'geometry'), 'cylinder',
                           radius=f'{arm + blade_radius(vehicle):.9g}', length=f'{0.3 * arm:.9g}')

    radius = blade_radius(vehicle)
    for rotor, propeller, direction in zip(tree.rotors, tree.propellers, vehicle.rotor_directions):
        motor = ElementTree.SubElement(robot, 'link', name=rotor.child)
        _add_visual(motor, 'motor', ('cylinder', {'radius': f'{0.07 * arm:.9g}', 'length': f'{0.14 * arm:.9g}'}),
                    'motor', xyz=(0.0, 0.0, up * 0.07 * arm))
        _add_joint(robot, rotor)
        blade = ElementTree.SubElement(robot, 'link', name=propeller.child)
        _add_visual(blade, 'blade', ('box', {'size': _numbers((2.0 * radius, 0.12 * radius, 0.01 * arm))}),
                    'propeller_ccw' if direction > 0 else 'propeller_cw')
        # TF carries the signed spin angle about the hub's z (frame_tree.PropellerAngles).
        joint = _add_joint(robot, propeller, 'continuous')
        ElementTree.SubElement(joint, 'axis', xyz='0 0 1')
    imu = ElementTree.SubElement(robot, 'link', name=tree.imu.child)
    _add_visual(imu, 'imu', ('box', {'size': _numbers((0.1 * arm,) * 3)}), 'imu')
    _add_joint(robot, tree.imu)
    ElementTree.indent(robot)
    return '<?xml version="1.0"?>\n' + ElementTree.tostring(robot, encoding='unicode') + '\n'
