"""Baselines the core benchmark times against: RotorPy's multirotor, and an inline plain-float RK4.

Both fly the project's hexacopter, and the benchmark checks that each computes what the
project's step computes before it times anything (a baseline of something else means nothing).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path
from unittest import mock

import numpy as np

from hexa_common.core.vehicle import VehicleParameters, allocation_matrix, rotor_hub_positions

ROTORPY_PACKAGES = Path(__file__).resolve().parents[1] / '.venv-benchmark'


def rotorpy_hexacopter(params: VehicleParameters, hover_altitude: float = 10.0):
    """(RotorPy Multirotor of these figures, aero off, its start state, its rotor-speed control), or None.

    RotorPy's frames are ENU/FLU: the hubs are the FRD hubs with y and z flipped, a
    counter-clockwise rotor (seen from above) has rotor_directions -1 there (its drag torque
    yaws the body clockwise, -z in FLU). Multirotor's constructor inverts its 4 x n
    allocation matrix, which only a quadrotor has; the benchmark gives it the pseudo-inverse
    instead (used only by the thrust-and-moment control abstractions, not by rotor speeds).
    """
    if not (ROTORPY_PACKAGES / 'rotorpy').is_dir():
        return None
    sys.path.insert(0, str(ROTORPY_PACKAGES))
    import rotorpy.vehicles.multirotor as rotorpy_multirotor

    hubs = {f'r{i + 1}': np.array([x, -y, -z]) for i, (x, y, z) in enumerate(rotor_hub_positions(params))}
    ixx, iyy, izz = params.inertia
    figures = {
        'mass': params.mass, 'Ixx': ixx, 'Iyy': iyy, 'Izz': izz, 'Ixy': 0.0, 'Ixz': 0.0, 'Iyz': 0.0,
        'num_rotors': params.rotor_count, 'rotor_pos': hubs,
        'rotor_directions': -np.array(params.rotor_directions, dtype=float),
        'rotor_speed_min': 0.0, 'rotor_speed_max': params.max_rotor_speed,
        'k_eta': params.thrust_coefficient, 'k_m': params.moment_constant * params.thrust_coefficient,
        'tau_m': params.motor_time_constant, 'motor_noise_std': 0.0,
        'c_Dx': 0.0, 'c_Dy': 0.0, 'c_Dz': 0.0, 'k_d': 0.0, 'k_z': 0.0, 'k_h': 0.0, 'k_flap': 0.0,
    }
    hover = params.hover_rotor_speed
    state = {'x': np.array([0.0, 0.0, hover_altitude]), 'v': np.zeros(3), 'q': np.array([0.0, 0.0, 0.0, 1.0]),
             'w': np.zeros(3), 'wind': np.zeros(3), 'rotor_speeds': np.full(params.rotor_count, hover)}
    multirotor = rotorpy_multirotor.Multirotor
    multirotor._pack_state = classmethod(_pack_any_rotor_count)
    with mock.patch.object(rotorpy_multirotor.np.linalg, 'inv', np.linalg.pinv):
        vehicle = multirotor(figures, initial_state=state, aero=False)
    return vehicle, state, {'cmd_motor_speeds': np.full(params.rotor_count, hover)}


def _pack_any_rotor_count(_cls, state: dict) -> np.ndarray:
    """RotorPy's Multirotor._pack_state, sized by the rotor count instead of four."""
    return np.concatenate((state['x'], state['v'], state['q'], state['w'], state['wind'], state['rotor_speeds']))


def inline_rk4(params: VehicleParameters):
    """The quaternion model's RK4 step (motor lag, gyroscopic and reaction torques, drag), written as one
    plain-float function on flat lists with every constant bound locally: what CPython can do at best."""
    wrench = allocation_matrix(params).tolist()
    rotors = tuple(zip(wrench[1], wrench[2], wrench[3], (-float(d) for d in params.rotor_directions)))
    k_m, drag_m, g = params.thrust_coefficient / params.mass, params.linear_drag / params.mass, params.gravity
    j_r, (ixx, iyy, izz), inv_tau = params.rotor_inertia, params.inertia, 1.0 / params.motor_time_constant
    top = params.max_rotor_speed

    def derivative(y, u):
        q0, q1, q2, q3, p, q, r = y[6], y[7], y[8], y[9], y[10], y[11], y[12]
        thrust = roll = pitch = yaw = spin = spin_up = 0.0
        rates = []
        for (c_roll, c_pitch, c_yaw, sign), w, c in zip(rotors, y[13:], u):
            w2 = w * w
            thrust += w2
            roll += c_roll * w2
            pitch += c_pitch * w2
            yaw += c_yaw * w2
            spin += sign * w
            rate = (c - w) * inv_tau
            rates.append(rate)
            spin_up += sign * rate
        f = thrust * k_m
        hx, hy, hz = ixx * p, iyy * q, izz * r + j_r * spin
        return [y[3], y[4], y[5],
                -f * 2.0 * (q1 * q3 + q0 * q2) - drag_m * y[3],
                -f * 2.0 * (q2 * q3 - q0 * q1) - drag_m * y[4],
                g - f * (1.0 - 2.0 * (q1 * q1 + q2 * q2)) - drag_m * y[5],
                0.5 * (-q1 * p - q2 * q - q3 * r), 0.5 * (q0 * p - q3 * q + q2 * r),
                0.5 * (q3 * p + q0 * q - q1 * r), 0.5 * (-q2 * p + q1 * q + q0 * r),
                (roll - (q * hz - r * hy)) / ixx, (pitch - (r * hx - p * hz)) / iyy,
                (yaw - j_r * spin_up - (p * hy - q * hx)) / izz, *rates]

    def step(y, u, dt):
        u = [0.0 if c < 0.0 else (top if c > top else c) for c in u]
        half = 0.5 * dt
        k1 = derivative(y, u)
        k2 = derivative([a + half * b for a, b in zip(y, k1)], u)
        k3 = derivative([a + half * b for a, b in zip(y, k2)], u)
        k4 = derivative([a + dt * b for a, b in zip(y, k3)], u)
        sixth = dt / 6.0
        out = [a + sixth * (b1 + 2.0 * (b2 + b3) + b4) for a, b1, b2, b3, b4 in zip(y, k1, k2, k3, k4)]
        n = math.sqrt(out[6] * out[6] + out[7] * out[7] + out[8] * out[8] + out[9] * out[9])
        out[6], out[7], out[8], out[9] = out[6] / n, out[7] / n, out[8] / n, out[9] / n
        return out

    return step
