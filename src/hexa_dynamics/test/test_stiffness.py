"""A vehicle the fixed RK4 step cannot integrate is refused before it flies, naming the figure to blame.

The references are closed forms: RK4's stability limits on the real and imaginary axes, the drag
mode -c/m, and the gyroscopic pair ±i h / sqrt(Ixx Iyy) of a body whose rotors spin one way.
"""

import math

import pytest

from hexa_common.core.vehicle import VehicleParameters
from hexa_dynamics.physics.model import QuaternionModel
from hexa_dynamics.physics.simulation import Simulator
from hexa_dynamics.physics.state import NonFiniteStateError, StateOutOfBoundsError
from hexa_dynamics.physics.stiffness import check_integrable, rk4_gain, stiff_modes
from hexa_dynamics.physics.vehicle_setup import VehicleSetup
from hexa_dynamics.physics.world_parameters import WorldParameters

DT = 1e-3
REAL_AXIS_LIMIT = 2.785293563405282  # RK4 on the negative real axis: the real root of |R(-x)| = 1
IMAGINARY_AXIS_LIMIT = 2.0 * math.sqrt(2.0)  # RK4 on the imaginary axis: |R(iy)| = 1 at y = 2√2


def test_rk4_gain_has_its_textbook_limits():
    assert rk4_gain(-REAL_AXIS_LIMIT) == pytest.approx(1.0, abs=1e-12)
    assert rk4_gain(-REAL_AXIS_LIMIT + 1e-3) < 1.0 < rk4_gain(-REAL_AXIS_LIMIT - 1e-3)
    assert rk4_gain(1j * IMAGINARY_AXIS_LIMIT) == pytest.approx(1.0, abs=1e-12)
    assert rk4_gain(1j * (IMAGINARY_AXIS_LIMIT - 1e-3)) < 1.0 < rk4_gain(1j * (IMAGINARY_AXIS_LIMIT + 1e-3))


def test_the_firefly_and_the_shipped_figures_integrate_at_the_default_rate():
    assert stiff_modes(VehicleParameters(), DT) == []
    assert stiff_modes(VehicleParameters(linear_drag=2.0, motor_time_constant=0.0), DT) == []


def test_a_huge_drag_is_refused_at_its_closed_form_mode_and_the_rate_it_asks_for_flies():
    vehicle = VehicleParameters(linear_drag=1e4)
    mode = stiff_modes(vehicle, DT)[0]
    assert mode.parameter == 'linear_drag' and mode.operating_point == 'at hover'
    assert mode.eigenvalue.real == pytest.approx(-1e4 / vehicle.mass, rel=1e-6) and abs(mode.eigenvalue.imag) < 1e-6
    assert mode.largest_stable_dt == pytest.approx(REAL_AXIS_LIMIT * vehicle.mass / 1e4, rel=1e-9)
    with pytest.raises(ValueError, match=r'^linear_drag: .*raise physics_rate to at least 2394 Hz'):
        Simulator(vehicle, VehicleSetup(), WorldParameters())
    Simulator(vehicle, VehicleSetup(), WorldParameters(physics_rate=2500.0))  # what it asked for: accepted
    # And the refusal is no false alarm: the step it refuses blows up, the rate it asks for does not.
    model = QuaternionModel(vehicle)
    state = model.initial_state(position=(0.0, 0.0, -10.0), velocity=(1.0, 0.0, 0.0),
                                rotor_speeds=[vehicle.hover_rotor_speed] * 6)
    with pytest.raises((NonFiniteStateError, StateOutOfBoundsError)):
        for _ in range(200):
            state = model.step(state, [vehicle.hover_rotor_speed] * 6, DT)
    state = model.initial_state(position=(0.0, 0.0, -10.0), velocity=(1.0, 0.0, 0.0),
                                rotor_speeds=[vehicle.hover_rotor_speed] * 6)
    for _ in range(200):
        state = model.step(state, [vehicle.hover_rotor_speed] * 6, 1.0 / 2500.0)
    assert abs(state.velocity[0]) < 1e-6  # the drag stopped it, as it should, at once


def test_a_nearly_singular_inertia_is_refused_at_the_gyroscopic_pair_it_makes():
    vehicle = VehicleParameters(inertia=(1e-9, 0.05, 0.05))
    modes = stiff_modes(vehicle, DT)
    assert modes and all(m.parameter == 'inertia (against rotor_inertia)' for m in modes)
    net_spin = sum(vehicle.max_rotor_speed for d in vehicle.rotor_directions if d > 0)  # one spin at full speed
    h = vehicle.rotor_inertia * net_spin
    expected = h / math.sqrt(vehicle.inertia[0] * vehicle.inertia[1])
    assert max(abs(m.eigenvalue.imag) for m in modes) == pytest.approx(expected, rel=1e-3)
    with pytest.raises(ValueError, match=r'^inertia \(against rotor_inertia\): .* physics_rate to at least'):
        check_integrable(vehicle, DT)


def test_a_refused_change_at_run_time_leaves_the_vehicle_as_it_was():
    sim = Simulator(VehicleParameters(), VehicleSetup(), WorldParameters())
    with pytest.raises(ValueError, match='linear_drag'):
        sim.reconfigure(VehicleParameters(linear_drag=1e5), VehicleSetup(), WorldParameters())
    assert sim.vehicle == VehicleParameters()
