"""Whether the fixed RK4 step can integrate a vehicle at all: its fastest modes against RK4's stability.

A step of dt integrates a mode e^{λt} by the factor R(λ dt), R(z) = 1 + z + z²/2 + z³/6 + z⁴/24;
where |R| > 1 the step blows up whatever the controller does, and the run ends in a halt. The
modes come from the vehicle's own equations (`MultirotorModel.derivative`), linearised by central
differences at two states: a level hover (drag, motor lag) and a hover with every rotor of one
spin at full speed and the others stopped, which gives the rotors' largest net momentum and with
it the fastest gyroscopic pair (ω̇_x ~ h ω_y / Ixx, fast when an inertia is nearly zero). A mode
slower than `RESOLVED` per step is left to the physics: the step resolves it, and an unstable slow
mode is the vehicle's own (a hovering multirotor has double integrators), not the integrator's.

The motor lag keeps its own, stricter rule (`Simulator.check`: motor_time_constant >= dt).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hexa_common.core.vehicle import VehicleParameters
from hexa_dynamics.physics.model import QuaternionModel

RESOLVED = 0.5  # |λ dt| below which a mode is resolved by the step, not a question of stability
_RELATIVE_STEP = 1e-6  # of each state value (or of 1), for the central differences


def rk4_gain(z: complex) -> float:
    """|R(z)|: how much one RK4 step multiplies a mode with λ dt = z."""
    return abs(1.0 + z + z * z / 2.0 + z**3 / 6.0 + z**4 / 24.0)


@dataclass(frozen=True)
class StiffMode:
    """A mode the step cannot integrate, and the parameter that makes it that fast."""

    eigenvalue: complex  # 1/s
    parameter: str  # the vehicle figure behind it
    operating_point: str  # where the model was linearised
    largest_stable_dt: float  # s: the longest step that integrates it


def _jacobian(model: QuaternionModel, y: list[float], command: list[float]) -> np.ndarray:
    columns = []
    for i, value in enumerate(y):
        h = _RELATIVE_STEP * max(1.0, abs(value))
        up, down = list(y), list(y)
        up[i] += h
        down[i] -= h
        columns.append((np.array(model.derivative(up, command)) - np.array(model.derivative(down, command))) / (2 * h))
    return np.array(columns).T


def _largest_stable_dt(eigenvalue: complex, dt: float) -> float:
    """The longest step <= dt whose RK4 gain for this mode is at most 1 (bisection along the ray)."""
    low, high = 0.0, dt
    for _ in range(60):
        middle = 0.5 * (low + high)
        low, high = (middle, high) if rk4_gain(eigenvalue * middle) <= 1.0 else (low, middle)
    return low


def _parameter_of(mode: np.ndarray, model: QuaternionModel, gyroscopic: bool) -> str:
    """The vehicle figure behind a mode, from where its eigenvector lives in the flat state."""
    weights = np.abs(mode)
    translation = weights[0:6].sum()
    rotation = weights[6:model._rotor_index].sum()  # noqa: SLF001 - the flat layout is the model's
    motors = weights[model._rotor_index:].sum()  # noqa: SLF001
    if motors >= max(translation, rotation):
        return 'motor_time_constant'
    if translation >= rotation:
        return 'linear_drag'
    return 'inertia (against rotor_inertia)' if gyroscopic else 'inertia'


def stiff_modes(vehicle: VehicleParameters, dt: float) -> list[StiffMode]:
    """Every mode of the vehicle that a fixed RK4 step of dt cannot integrate stably; [] when it can."""
    model = QuaternionModel(vehicle, ground=False)
    hover = [vehicle.hover_rotor_speed] * vehicle.rotor_count
    one_way = [vehicle.max_rotor_speed if d > 0 else 0.0 for d in vehicle.rotor_directions]
    level = model.to_flat(model.initial_state(position=(0.0, 0.0, -10.0), rotor_speeds=hover))
    spun = model.to_flat(model.initial_state(position=(0.0, 0.0, -10.0), rotor_speeds=one_way))
    points = [('at hover', level, hover, False), ('with the rotors of one spin at full speed', spun, one_way, True)]
    found: list[StiffMode] = []
    for where, y, command, gyroscopic in points:  # hover's first: its modes are named before the extreme's
        values, vectors = np.linalg.eig(_jacobian(model, y, command))
        modes = [StiffMode(complex(value), _parameter_of(vectors[:, index], model, gyroscopic), where,
                           _largest_stable_dt(complex(value), dt))
                 for index, value in enumerate(values)
                 if abs(complex(value) * dt) >= RESOLVED and rk4_gain(complex(value) * dt) > 1.0]
        found += sorted(modes, key=lambda mode: mode.largest_stable_dt)
    return found


def check_integrable(vehicle: VehicleParameters, dt: float) -> None:
    """Refuse (ValueError naming the parameter) a vehicle whose fastest mode the fixed step cannot integrate."""
    modes = stiff_modes(vehicle, dt)
    if not modes:
        return
    mode = modes[0]
    rate = math.ceil(1.0 / min(m.largest_stable_dt for m in modes))
    raise ValueError(
        f'{mode.parameter}: the vehicle has a mode at {mode.eigenvalue.real:.4g}{mode.eigenvalue.imag:+.4g}j 1/s '
        f'{mode.operating_point}, which the fixed RK4 step of {dt:g} s cannot integrate (|λ dt| = '
        f'{abs(mode.eigenvalue) * dt:.3g}; RK4 needs |1 + z + z²/2 + z³/6 + z⁴/24| <= 1): change {mode.parameter} '
        f'or raise physics_rate to at least {rate} Hz')
