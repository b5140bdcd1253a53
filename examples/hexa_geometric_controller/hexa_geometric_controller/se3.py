"""The geometric tracking controller on SE(3) of Lee, Leok and McClamroch (CDC 2010), as RotorS flies it.

Frames: world ENU (z up), body FLU, as the suite's odometry gives them. With e_p = p - p_d,
e_v = v - v_d (world):

    F   = -K_p e_p - K_v e_v + m g e_3 + m a_d          the force the rotors must give (world)
    b3d = F / |F|,  b2d = b3d x b1c / |b3d x b1c|,  b1d = b2d x b3d,  b1c = (cos yaw, sin yaw, 0)
    T   = F . R e_3                                      thrust along the body z axis
    e_R = 1/2 vee(R_d^T R - R^T R_d),  e_w = w - R^T R_d w_d
    M   = -K_R e_R - K_w e_w + w x J w                   moment (body)

and the rotor speeds from (T, M) through the pseudo-inverse of the rotors' allocation matrix,
built from the vehicle's figures (rotor azimuths, spins, arm, thrust and moment coefficients).
Pure numpy, no ROS.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Vehicle:
    """The figures the controller needs, in the suite's vehicle-file names and SI units."""

    mass: float  # kg
    inertia: tuple[float, float, float]  # kg m^2, principal, body
    arm_length: float  # m
    rotor_angles: tuple[float, ...]  # rad from the nose, counter-clockwise seen from above
    rotor_directions: tuple[int, ...]  # +1 counter-clockwise seen from above
    thrust_coefficient: float  # N/(rad/s)^2
    moment_constant: float  # m: drag torque per unit thrust
    max_rotor_speed: float  # rad/s
    gravity: float = 9.81  # m/s^2

    def allocation(self) -> np.ndarray:
        """(T, M_x, M_y, M_z) per squared rotor speed, FLU: a rotor spinning counter-clockwise seen from
        above turns the body the other way (its drag torque is -z)."""
        k, c = self.thrust_coefficient, self.moment_constant
        x = self.arm_length * np.cos(self.rotor_angles)
        y = self.arm_length * np.sin(self.rotor_angles)
        d = np.asarray(self.rotor_directions, dtype=float)
        return np.vstack([np.full(len(x), k), k * y, -k * x, -k * c * d])


@dataclass(frozen=True)
class Gains:
    position: tuple[float, float, float] = (6.0, 6.0, 6.0)  # N/m
    velocity: tuple[float, float, float] = (4.7, 4.7, 4.7)  # N s/m
    attitude: tuple[float, float, float] = (3.0, 3.0, 0.035)  # N m
    angular_rate: tuple[float, float, float] = (0.52, 0.52, 0.025)  # N m s/rad


def rotation_from_quaternion(x: float, y: float, z: float, w: float) -> np.ndarray:
    """Body-to-world rotation of a unit quaternion given as ROS gives it (x, y, z, w)."""
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def _vee(matrix: np.ndarray) -> np.ndarray:
    return np.array([matrix[2, 1], matrix[0, 2], matrix[1, 0]])


class GeometricController:
    """Rotor speeds for a measured state and a position-and-yaw target."""

    def __init__(self, vehicle: Vehicle, gains: Gains) -> None:
        self.vehicle, self.gains = vehicle, gains
        self._inverse = np.linalg.pinv(vehicle.allocation())
        self._inertia = np.asarray(vehicle.inertia)

    def rotor_speeds(self, position: np.ndarray, velocity: np.ndarray, rotation: np.ndarray, body_rate: np.ndarray,
                     *, target: np.ndarray, yaw: float) -> np.ndarray:
        """position, velocity: world ENU; rotation: body-to-world; body_rate: body FLU; target: world ENU."""
        v, g = self.vehicle, self.gains
        force = (-np.asarray(g.position) * (position - target) - np.asarray(g.velocity) * velocity
                 + v.mass * v.gravity * np.array([0.0, 0.0, 1.0]))
        b3 = force / np.linalg.norm(force)
        heading = np.array([math.cos(yaw), math.sin(yaw), 0.0])
        b2 = np.cross(b3, heading)
        b2 /= np.linalg.norm(b2)
        desired = np.column_stack([np.cross(b2, b3), b2, b3])
        thrust = float(force @ rotation[:, 2])
        attitude_error = 0.5 * _vee(desired.T @ rotation - rotation.T @ desired)
        moment = (-np.asarray(g.attitude) * attitude_error - np.asarray(g.angular_rate) * body_rate
                  + np.cross(body_rate, self._inertia * body_rate))
        squared = self._inverse @ np.concatenate([[max(thrust, 0.0)], moment])
        return np.sqrt(np.clip(squared, 0.0, v.max_rotor_speed ** 2))
