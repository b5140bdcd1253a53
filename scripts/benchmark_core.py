#!/usr/bin/env python3
"""Cost of one RK4 step of the physics core and of one controller update, against baselines.

Baselines: the same step integrated by solve_ivp (once per step, as RotorPy does), and the
same quaternion model written with small numpy arrays, to show why the core uses floats.
Every figure is a median over repeats, with the interquartile range; ratios come from the
medians of this run. Run it through `bash scripts/benchmark.sh core`; it is not a test.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import sys
import time
from collections.abc import Callable

import numpy as np
import scipy
from scipy.integrate import solve_ivp

from hexa_control.control.closed_loop import flight_state
from hexa_control.control.controller import CascadedController
from hexa_control.control.interfaces import Setpoint
from hexa_dynamics.physics.integrators import solve_ivp_step
from hexa_dynamics.physics.model import EulerModel, QuaternionModel
from hexa_dynamics.physics.params import VehicleParameters, allocation_matrix

DT = 1e-3


def per_call_us(function: Callable[[], object], calls: int, repeats: int) -> tuple[float, float, float]:
    """Median, first and third quartile of the time per call, µs."""
    samples = []
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(calls):
            function()
        samples.append((time.perf_counter() - start) / calls * 1e6)
    q1, median, q3 = statistics.quantiles(samples, n=4)
    return median, q1, q3


class NumpyQuaternionModel:
    """The quaternion model of hexa_dynamics.physics.model, in small numpy arrays (baseline only)."""

    def __init__(self, params: VehicleParameters) -> None:
        self.p = params
        self.allocation = allocation_matrix(params)
        self.inertia = np.array(params.inertia)
        self.spin = -np.array(params.rotor_directions, dtype=float)

    def derivative(self, y: np.ndarray, u: np.ndarray) -> np.ndarray:
        p = self.p
        q, omega, rotors = y[6:10], y[10:13], y[13:]
        wrench = self.allocation @ (rotors * rotors)
        q0, q1, q2, q3 = q
        b3 = np.array([2 * (q1 * q3 + q0 * q2), 2 * (q2 * q3 - q0 * q1), 1 - 2 * (q1 * q1 + q2 * q2)])
        accel = np.array([0.0, 0.0, p.gravity]) - wrench[0] / p.mass * b3 - p.linear_drag / p.mass * y[3:6]
        omega_matrix = np.array([
            [0.0, -omega[0], -omega[1], -omega[2]],
            [omega[0], 0.0, omega[2], -omega[1]],
            [omega[1], -omega[2], 0.0, omega[0]],
            [omega[2], omega[1], -omega[0], 0.0],
        ])
        momentum = self.inertia * omega + np.array([0.0, 0.0, p.rotor_inertia * (self.spin @ rotors)])
        omega_dot = (wrench[1:] - np.cross(omega, momentum)) / self.inertia
        rotor_dot = (u - rotors) / p.motor_time_constant
        return np.concatenate((y[3:6], accel, 0.5 * omega_matrix @ q, omega_dot, rotor_dot))

    def step(self, y: np.ndarray, u: np.ndarray, dt: float) -> np.ndarray:
        k1 = self.derivative(y, u)
        k2 = self.derivative(y + 0.5 * dt * k1, u)
        k3 = self.derivative(y + 0.5 * dt * k2, u)
        k4 = self.derivative(y + dt * k3, u)
        y = y + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        y[6:10] /= np.linalg.norm(y[6:10])
        return y


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--calls', type=int, default=2000, help='steps per timing sample')
    parser.add_argument('--repeats', type=int, default=15, help='timing samples per figure')
    args = parser.parse_args()

    params = VehicleParameters()
    hover = params.hover_rotor_speed
    command = [hover * 1.01, hover, hover * 0.99, hover, hover * 1.01, hover]
    rows = []
    for model in (QuaternionModel(params), EulerModel(params)):
        state = model.initial_state(position=(0.0, 0.0, -10.0), angular_velocity=(0.1, -0.2, 0.3),
                                    rotor_speeds=[hover] * 6)
        rk4 = per_call_us(lambda m=model, s=state: m.step(s, command, DT), args.calls, args.repeats)
        ivp = per_call_us(lambda m=model, s=state: solve_ivp_step(m, s, command, DT),
                          max(1, args.calls // 20), args.repeats)
        rows.append((model.representation, rk4, ivp))

    quaternion_model = QuaternionModel(params)
    state = quaternion_model.initial_state(position=(0.0, 0.0, -10.0), angular_velocity=(0.1, -0.2, 0.3),
                                           rotor_speeds=[hover] * 6)
    numpy_model = NumpyQuaternionModel(params)
    y = np.array(quaternion_model.to_flat(state))
    u = np.array(command)
    # The baseline must compute the same step, or its time means nothing.
    float_step = quaternion_model.to_flat(quaternion_model.step(state, command, DT))
    np.testing.assert_allclose(numpy_model.step(y, u, DT), float_step, rtol=1e-12, atol=1e-12)
    numpy_rk4 = per_call_us(lambda: numpy_model.step(y, u, DT), args.calls // 4, args.repeats)
    numpy_ivp = per_call_us(
        lambda: solve_ivp(lambda _t, z: numpy_model.derivative(z, u), (0.0, DT), y, first_step=DT),
        max(1, args.calls // 20), args.repeats,
    )

    print(f'Core step benchmark: Python {platform.python_version()}, numpy {np.__version__}, '
          f'scipy {scipy.__version__}, {platform.machine()}, dt = {DT:g} s, {args.repeats} repeats')
    print(f'{"model":<11} {"RK4 step µs (IQR)":>22} {"solve_ivp step µs (IQR)":>26} {"solve_ivp / RK4":>16}')
    for name, rk4, ivp in rows:
        print(f'{name:<11} {rk4[0]:10.1f} ({rk4[1]:.1f}-{rk4[2]:.1f}) {ivp[0]:14.1f} ({ivp[1]:.1f}-{ivp[2]:.1f}) '
              f'{ivp[0] / rk4[0]:15.1f}x')
    q_rk4, e_rk4 = rows[0][1][0], rows[1][1][0]
    print(f'numpy-array quaternion RK4 step: {numpy_rk4[0]:.1f} µs ({numpy_rk4[1]:.1f}-{numpy_rk4[2]:.1f}), '
          f'{numpy_rk4[0] / q_rk4:.1f}x the float step')
    print(f'solve_ivp step of the numpy-array model (RotorPy style): {numpy_ivp[0]:.1f} µs '
          f'({numpy_ivp[1]:.1f}-{numpy_ivp[2]:.1f}), {numpy_ivp[0] / q_rk4:.1f}x the float RK4 step')
    print(f'Euler / quaternion RK4 step cost: {e_rk4 / q_rk4:.2f}')
    controller = CascadedController(params)
    measured = flight_state(quaternion_model, state)
    setpoint = Setpoint((1.0, 0.5, -11.0), 0.3)
    control = per_call_us(lambda: controller.update(measured, setpoint, 4 * DT), args.calls, args.repeats)
    print(f'controller update (position mode, all loops and allocation): {control[0]:.1f} µs '
          f'({control[1]:.1f}-{control[2]:.1f}), {control[0] / q_rk4:.2f}x one quaternion RK4 step')
    ratio = rows[0][2][0] / q_rk4
    checks = [
        (ratio >= 30.0, f'quaternion RK4 step is {ratio:.1f}x cheaper than a solve_ivp step of the same model '
                        f'(target >= 30x)'),
        (control[0] < 50.0, f'controller update {control[0]:.1f} µs (target < 50 µs)'),
    ]
    for ok, text in checks:
        print(f'{"PASS" if ok else "FAIL"}: {text}')
    return 0 if all(ok for ok, _ in checks) else 1


if __name__ == '__main__':
    sys.exit(main())
