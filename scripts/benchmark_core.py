#!/usr/bin/env python3
"""Cost of one step of the physics core and of one controller update, against baselines of this run.

Targets, each against a baseline timed in the same run, in alternating blocks:
- against RotorPy 3.0's `Multirotor.step` on the same hexacopter (aero off), the Python step
  (`model.step` as users call it) at least 30x cheaper, the compiled step at least 300x, judged
  in a manoeuvre (RK45 adapts its steps to the state: at exact hover it takes two a millisecond,
  so hover, printed beside it, flatters the ratio);
- against the CPython limit, a plain-float RK4 of the same equations written inline here,
  the Python step within 1.3x;
- the controller update under 50 µs.
For context: the same step by solve_ivp (once per step), and the model in small numpy
arrays. Every figure is a median over the blocks, with the interquartile range; ratios come
from the medians. RotorPy is a benchmark-only dependency (requirements-benchmark.txt),
installed by `bash scripts/benchmark.sh core` into .venv-benchmark/; its four-rotor
assumption (the inverse of the 4 x n allocation matrix, used only by other control
abstractions than rotor speeds) is worked around here. Not a test.
"""

from __future__ import annotations

import argparse
import math
import platform
import statistics
import sys
import time
from collections.abc import Callable

import numpy as np
import scipy
from benchmark_baselines import ROTORPY_PACKAGES, inline_rk4, rotorpy_hexacopter
from scipy.integrate import solve_ivp

from hexa_bench.study.closed_loop import flight_state
from hexa_common.core.vehicle import VehicleParameters, allocation_matrix
from hexa_control.control.controller import CascadedController
from hexa_control.control.interfaces import Setpoint
from hexa_dynamics.physics import compiled
from hexa_dynamics.physics.compiled_model import CompiledQuaternionModel
from hexa_dynamics.physics.integrators import solve_ivp_step
from hexa_dynamics.physics.model import EulerModel, QuaternionModel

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
        rotor_dot = (u - rotors) / p.motor_time_constant
        reaction = np.array([0.0, 0.0, p.rotor_inertia * (self.spin @ rotor_dot)])  # the rotors' spin-up torque
        omega_dot = (wrench[1:] - reaction - np.cross(omega, momentum)) / self.inertia
        return np.concatenate((y[3:6], accel, 0.5 * omega_matrix @ q, omega_dot, rotor_dot))

    def step(self, y: np.ndarray, u: np.ndarray, dt: float) -> np.ndarray:
        k1 = self.derivative(y, u)
        k2 = self.derivative(y + 0.5 * dt * k1, u)
        k3 = self.derivative(y + 0.5 * dt * k2, u)
        k4 = self.derivative(y + dt * k3, u)
        y = y + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        y[6:10] /= np.linalg.norm(y[6:10])
        return y


def blocks_us(timed: dict[str, tuple[Callable[[], object], int]], repeats: int) -> dict[str, tuple[float, ...]]:
    """Median and quartiles of µs per call for each function, timed in alternating blocks of `calls` calls."""
    return {name: _quartiles(values) for name, values in block_samples(timed, repeats).items()}


def paired_ratio(samples: dict[str, list[float]], slow: str, fast: str) -> tuple[float, float, float]:
    """Median and quartiles of slow's block over fast's block of the same round, one ratio a round: a block of
    each runs back to back, so a stretch of this VM at another speed (it changes by 1.6x for minutes at a time)
    weighs on both sides of a ratio alike, where it would shift one median and not the other."""
    return _quartiles([a / b for a, b in zip(samples[slow], samples[fast])])


def block_samples(timed: dict[str, tuple[Callable[[], object], int]], repeats: int) -> dict[str, list[float]]:
    """µs per call of each function in each round of alternating blocks of `calls` calls, in round order."""
    samples: dict[str, list[float]] = {name: [] for name in timed}
    for _ in range(repeats):
        for name, (function, calls) in timed.items():
            if isinstance(function, Chain):
                function.restart()
            start = time.perf_counter()
            for _ in range(calls):
                function()
            samples[name].append((time.perf_counter() - start) / calls * 1e6)
    return samples


def _quartiles(values: list[float]) -> tuple[float, float, float]:
    q1, median, q3 = statistics.quantiles(values, n=4)
    return median, q1, q3


class Chain:
    """`state = step(state)` as users write a loop; each call is one step.

    Every timed block starts again from the same state (blocks_us restarts it), so each
    block flies the same trajectory: a chain that ran on through all the blocks would land,
    and a vehicle on the ground takes another branch of the step than one in flight.
    """

    def __init__(self, step: Callable[[object], object], start: object) -> None:
        self.step, self.start, self.state = step, start, start

    def restart(self) -> None:
        self.state = self.start

    def __call__(self) -> None:
        self.state = self.step(self.state)


def chained(model, state, command) -> Chain:
    """`state = model.step(state, command, dt)`: the call that is timed."""
    return Chain(lambda s: model.step(s, command, DT), state)


# A manoeuvre, in our frames (NED, FRD, scalar-first): moving, turning, tilted 0.2 rad about a horizontal
# axis, rotors at unequal speeds commanded to others. At exact hover scipy's first-step heuristic makes
# RotorPy take two RK45 steps per millisecond, which flatters the ratio: #31 asks for both conditions.
MANOEUVRE_VELOCITY = (1.0, -0.5, 0.3)  # m/s
MANOEUVRE_RATES = (0.3, -0.2, 0.1)  # rad/s
MANOEUVRE_TILT = (math.cos(0.1), math.sin(0.1) / math.sqrt(2.0), math.sin(0.1) / math.sqrt(2.0), 0.0)


def _rotorpy_state(position, quaternion, velocity, rates, rotor_speeds) -> dict[str, np.ndarray]:
    """Our state in RotorPy's frames: x, y, z with y and z flipped (a half turn about x), both for the world
    and the body; the quaternion conjugated by that half turn, scalar last."""
    w, x, y, z = quaternion
    return {'x': np.array([position[0], -position[1], -position[2]]),
            'v': np.array([velocity[0], -velocity[1], -velocity[2]]),
            'q': np.array([x, -y, -z, w]), 'w': np.array([rates[0], -rates[1], -rates[2]]),
            'wind': np.zeros(3), 'rotor_speeds': np.array(rotor_speeds, dtype=float)}


def against_rotorpy(params: VehicleParameters, repeats: int) -> tuple[list[str], list[tuple[bool, str]]]:
    """The Python and the compiled step against RotorPy's Multirotor.step, in alternating blocks: at exact
    hover and in a manoeuvre; the targets are judged on the manoeuvre."""
    baseline = rotorpy_hexacopter(params)
    if baseline is None:
        return [], [(False, f'RotorPy is not installed in {ROTORPY_PACKAGES}: run `bash scripts/benchmark.sh core`, '
                           'which installs requirements-benchmark.txt there')]
    vehicle, rotorpy_state, control = baseline
    hover = params.hover_rotor_speed
    python, compiled = QuaternionModel(params), CompiledQuaternionModel(params)
    start = python.initial_state(position=(0.0, 0.0, -10.0), rotor_speeds=[hover] * params.rotor_count)
    command = (hover,) * params.rotor_count
    spread = [math.sin(1.0 + i) for i in range(params.rotor_count)]
    speeds = [hover * (1.0 + 0.03 * v) for v in spread]
    manoeuvre_command = tuple(hover * (1.0 - 0.05 * v) for v in spread)
    moving = python.initial_state(position=(0.0, 0.0, -10.0), quaternion=MANOEUVRE_TILT,
                                  velocity=MANOEUVRE_VELOCITY, angular_velocity=MANOEUVRE_RATES, rotor_speeds=speeds)
    moving_theirs = _rotorpy_state(moving.position, MANOEUVRE_TILT, MANOEUVRE_VELOCITY, MANOEUVRE_RATES, speeds)
    moving_control = {'cmd_motor_speeds': np.array(manoeuvre_command)}
    # The same vehicle: from hover, 0.1 s at 2 % more speed on every rotor climbs alike in both; and 0.1 s of
    # the manoeuvre ends at the same body rates.
    climb = tuple(1.02 * hover for _ in command)
    ours, theirs = start, {k: np.copy(v) for k, v in rotorpy_state.items()}
    ours_moving, theirs_moving = moving, {k: np.copy(v) for k, v in moving_theirs.items()}
    for _ in range(100):
        ours = python.step(ours, climb, DT)
        theirs = vehicle.step(theirs, {'cmd_motor_speeds': np.array(climb)}, DT)
        ours_moving = python.step(ours_moving, manoeuvre_command, DT)
        theirs_moving = vehicle.step(theirs_moving, moving_control, DT)
    climb_rate = (-ours.velocity[2], float(theirs['v'][2]))
    assert abs(climb_rate[0] - climb_rate[1]) < 1e-4 * abs(climb_rate[0]), climb_rate
    p, q, r = ours_moving.angular_velocity
    rates = ((p, q, r), (float(theirs_moving['w'][0]), -float(theirs_moving['w'][1]), -float(theirs_moving['w'][2])))
    # Roll and pitch alike; yaw not quite (about 1 %): ours also turns the body against the rotors' own
    # angular acceleration (rotor_inertia, as RotorS), which RotorPy leaves out.
    assert max(abs(a - b) for a, b in zip(rates[0][:2], rates[1][:2])) < 1e-4 * max(map(abs, rates[0][:2])), rates
    samples = block_samples({
        'rotorpy': (lambda: vehicle.step(rotorpy_state, control, DT), 20),
        'python': (chained(python, start, command), 400),
        'compiled': (chained(compiled, start, command), 4000),
        'rotorpy_moving': (lambda: vehicle.step(moving_theirs, moving_control, DT), 20),
        'python_moving': (chained(python, moving, manoeuvre_command), 400),
        'compiled_moving': (chained(compiled, moving, manoeuvre_command), 4000),
    }, repeats)
    times = {name: _quartiles(values) for name, values in samples.items()}
    lines = [f'Against RotorPy 3.0 Multirotor.step (solve_ivp RK45 per step, aero off), the same hexacopter (climb '
             f'rate after 0.1 s at 102 % hover speed: {climb_rate[0]:.6f} m/s here, {climb_rate[1]:.6f} there; '
             f'pitch rate after 0.1 s of the manoeuvre: {rates[0][1]:.6f} rad/s here, {rates[1][1]:.6f} there), '
             f'{repeats} alternating blocks:']
    checks = []
    for label, suffix in (('at exact hover', ''), ('in a manoeuvre (moving, turning, tilted, rotors unequal)',
                                                    '_moving')):
        rotorpy, ours_py, ours_c = times[f'rotorpy{suffix}'], times[f'python{suffix}'], times[f'compiled{suffix}']
        ratio_py, ratio_c = (paired_ratio(samples, f'rotorpy{suffix}', f'{core}{suffix}')
                             for core in ('python', 'compiled'))
        lines += [f' {label}:',
                  f'  RotorPy Multirotor.step   {rotorpy[0]:9.1f} µs ({rotorpy[1]:.1f}-{rotorpy[2]:.1f})',
                  f'  model.step, Python        {ours_py[0]:9.2f} µs ({ours_py[1]:.2f}-{ours_py[2]:.2f}), '
                  f'{ratio_py[0]:.1f}x cheaper ({ratio_py[1]:.1f}-{ratio_py[2]:.1f})',
                  f'  model.step, compiled      {ours_c[0]:9.2f} µs ({ours_c[1]:.2f}-{ours_c[2]:.2f}), '
                  f'{ratio_c[0]:.1f}x cheaper ({ratio_c[1]:.1f}-{ratio_c[2]:.1f})']
    lines.append('  (each ratio: the median over the rounds of RotorPy\'s block over ours in the same round, with its '
                 'quartiles)')
    rotorpy, ours_py, ours_c = times['rotorpy_moving'], times['python_moving'], times['compiled_moving']
    ratio_py, ratio_c = (paired_ratio(samples, 'rotorpy_moving', f'{core}_moving')[0]
                         for core in ('python', 'compiled'))
    # One decimal: 29.7x rounded to '30x' read as a pass beside its FAIL.
    checks = [(ratio_py >= 30.0, f'Python step {ratio_py:.1f}x cheaper than RotorPy\'s Multirotor.step in a manoeuvre '
                                 f'({ours_py[0]:.1f} vs {rotorpy[0]:.0f} µs; target >= 30x)'),
              (ratio_c >= 300.0, f'compiled step {ratio_c:.1f}x cheaper than RotorPy\'s Multirotor.step in a manoeuvre '
                                 f'({ours_c[0]:.2f} vs {rotorpy[0]:.0f} µs; target >= 300x)')]
    return lines, checks


def against_the_cpython_limit(params: VehicleParameters, repeats: int) -> tuple[list[str], list[tuple[bool, str]]]:
    """The Python step against a plain-float RK4 of the same equations, inline."""
    model = QuaternionModel(params)
    hover = params.hover_rotor_speed
    state = model.initial_state(position=(0.0, 0.0, -10.0), angular_velocity=(0.1, -0.2, 0.3),
                                rotor_speeds=[hover * (1.0 + 0.01 * i) for i in range(params.rotor_count)])
    command = tuple(hover * (1.0 - 0.01 * i) for i in range(params.rotor_count))
    step = inline_rk4(params)
    y = model.to_flat(state)
    np.testing.assert_allclose(step(y, command, DT), model.to_flat(model.step(state, command, DT)), rtol=1e-12)
    block = 500
    inline, ours = Chain(lambda flat: step(flat, command, DT), y), chained(model, state, command)
    for _ in range(block):  # a whole block: the same flight in both, and in the air to its end
        inline()
        ours()
    assert not ours.state.on_ground
    np.testing.assert_allclose(inline.state, model.to_flat(ours.state), rtol=1e-9, atol=1e-9)
    times = blocks_us({'inline': (inline, block), 'model': (ours, block)}, repeats)
    ratio = times['model'][0] / times['inline'][0]
    inline_us, model_us = times['inline'], times['model']
    lines = [f'Against the CPython limit: a plain-float RK4 of the same equations inline, {repeats} alternating '
             'blocks:',
             f'  inline RK4 on flat lists  {inline_us[0]:9.2f} µs ({inline_us[1]:.2f}-{inline_us[2]:.2f})',
             f'  model.step                {model_us[0]:9.2f} µs ({model_us[1]:.2f}-{model_us[2]:.2f}), '
             f'{ratio:.2f}x (states, checks, clamping, ground and normalisation included)']
    return lines, [(ratio <= 1.3, f'Python step {ratio:.2f}x a plain-float inline RK4 of the same equations '
                                  f'({times["model"][0]:.1f} vs {times["inline"][0]:.1f} µs; target <= 1.3x)')]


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
          f'scipy {scipy.__version__}, C kernels by {compiled.COMPILER}, {platform.machine()}, dt = {DT:g} s, '
          f'{args.repeats} repeats')
    rotorpy_lines, checks = against_rotorpy(params, args.repeats)
    limit_lines, limit_checks = against_the_cpython_limit(params, args.repeats)
    checks += limit_checks
    print('\n'.join(rotorpy_lines + limit_lines))
    print('For context, each step timed from the same state:')
    print(f'{"model":<11} {"RK4 step µs (IQR)":>22} {"solve_ivp step µs (IQR)":>26} {"solve_ivp / RK4":>16}')
    for name, rk4, ivp in rows:
        print(f'{name:<11} {rk4[0]:10.1f} ({rk4[1]:.1f}-{rk4[2]:.1f}) {ivp[0]:14.1f} ({ivp[1]:.1f}-{ivp[2]:.1f}) '
              f'{ivp[0] / rk4[0]:15.1f}x')
    q_rk4, e_rk4 = rows[0][1][0], rows[1][1][0]
    print(f'numpy-array quaternion RK4 step: {numpy_rk4[0]:.1f} µs ({numpy_rk4[1]:.1f}-{numpy_rk4[2]:.1f}), '
          f'{numpy_rk4[0] / q_rk4:.1f}x the float step')
    print(f'solve_ivp step of the numpy-array model: {numpy_ivp[0]:.1f} µs '
          f'({numpy_ivp[1]:.1f}-{numpy_ivp[2]:.1f}), {numpy_ivp[0] / q_rk4:.1f}x the float RK4 step')
    print(f'Euler / quaternion RK4 step cost: {e_rk4 / q_rk4:.2f}')
    controller = CascadedController(params)
    measured = flight_state(quaternion_model, state)
    setpoint = Setpoint((1.0, 0.5, -11.0), 0.3)
    control = per_call_us(lambda: controller.update(measured, setpoint, 4 * DT), args.calls, args.repeats)
    print(f'controller update (position mode, all loops and allocation): {control[0]:.1f} µs '
          f'({control[1]:.1f}-{control[2]:.1f}), {control[0] / q_rk4:.2f}x one quaternion RK4 step')
    checks.append((control[0] < 50.0, f'controller update {control[0]:.1f} µs (target < 50 µs)'))
    for ok, text in checks:
        print(f'{"PASS" if ok else "FAIL"}: {text}')
    return 0 if all(ok for ok, _ in checks) else 1


if __name__ == '__main__':
    sys.exit(main())
