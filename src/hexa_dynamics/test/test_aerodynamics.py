"""The air's forces and moments against closed forms and an independent numpy calculation.

Each model is flown with `wind` given (the air modelled) and compared with what the equations
in docs/equations.md ("Air") give when written out here from scratch; the compiled kernels
with the Python reference, to round-off.
"""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hexa_common.core.rotations import euler_to_quaternion, quaternion_to_rotation_matrix
from hexa_common.core.vehicle import VehicleParameters, rotor_hub_positions
from hexa_dynamics.physics.compiled_model import CompiledEulerModel, CompiledQuaternionModel
from hexa_dynamics.physics.model import EulerModel, QuaternionModel

AERO = VehicleParameters(body_drag=(0.012, 0.015, 0.02), rotor_drag_coefficient=8.06428e-05,
                         rolling_moment_coefficient=1e-06, rate_damping=(0.002, 0.003, 0.004))
PAIRS = [(QuaternionModel, CompiledQuaternionModel), (EulerModel, CompiledEulerModel)]
MODELS = [QuaternionModel, EulerModel, CompiledQuaternionModel, CompiledEulerModel]


def _air_wrench(params, rotation, velocity, wind, *, body_rate, rotor_speeds):
    """Force (world) and torque (body) of the air, written from the equations with numpy, not the model's code."""
    r = np.array(rotation)
    airspeed = r.T @ (np.asarray(velocity) - np.asarray(wind))
    force = -np.asarray(params.body_drag) * np.linalg.norm(airspeed) * airspeed
    torque = -np.asarray(params.rate_damping) * np.asarray(body_rate)
    for hub, direction, speed in zip(rotor_hub_positions(params), params.rotor_directions, rotor_speeds):
        at_hub = airspeed + np.cross(body_rate, hub)
        in_plane = at_hub - np.array([0.0, 0.0, at_hub[2]])
        h_force = -params.rotor_drag_coefficient * speed * in_plane
        force = force + h_force
        torque = torque + np.cross(hub, h_force) - params.rolling_moment_coefficient * speed * direction * in_plane
    return r @ force, torque


@pytest.mark.parametrize('model_class', [QuaternionModel, EulerModel])
@settings(max_examples=60, deadline=None)
@given(data=st.data())
def test_each_term_is_the_equation(model_class, data):
    model = model_class(AERO)
    floats = st.floats(-8.0, 8.0)
    euler = (data.draw(st.floats(-1.2, 1.2)), data.draw(st.floats(-1.2, 1.2)), data.draw(floats))
    quaternion = euler_to_quaternion(euler)
    state = model.initial_state(position=(0.0, 0.0, -10.0), quaternion=quaternion,
                                velocity=[data.draw(floats) for _ in range(3)],
                                angular_velocity=[data.draw(st.floats(-3.0, 3.0)) for _ in range(3)],
                                rotor_speeds=[data.draw(st.floats(0.0, 838.0)) for _ in range(6)])
    wind = tuple(data.draw(floats) for _ in range(3))
    y, command = model.to_flat(state), list(state.rotor_speeds)
    with_air, without = np.array(model.derivative(y, command, wind)), np.array(model.derivative(y, command))
    force, torque = _air_wrench(AERO, quaternion_to_rotation_matrix(quaternion), state.velocity, wind,
                                body_rate=state.angular_velocity, rotor_speeds=state.rotor_speeds)
    oi = 6 + model.attitude_size
    scale = max(1.0, float(np.abs(force).max()), float(np.abs(torque).max()))
    np.testing.assert_allclose(with_air[3:6] - without[3:6], force / AERO.mass, atol=1e-12 * scale)
    np.testing.assert_allclose(with_air[oi:oi + 3] - without[oi:oi + 3], torque / np.array(AERO.inertia),
                               atol=1e-11 * scale)
    np.testing.assert_array_equal(np.delete(with_air, [3, 4, 5, oi, oi + 1, oi + 2]),
                                  np.delete(without, [3, 4, 5, oi, oi + 1, oi + 2]))


def _unpowered(model_class, params, **state):
    model = model_class(params, ground=False)
    return model, model.initial_state(position=(0.0, 0.0, -100.0), rotor_speeds=[0.0] * 6, **state)


@pytest.mark.parametrize('model_class', MODELS)
def test_a_falling_body_reaches_the_terminal_velocity_of_quadratic_drag(model_class):
    """m v' = m g - c v²: v(t) = v_t tanh(g t / v_t), v_t = √(m g / c)."""
    params = VehicleParameters(body_drag=(0.0, 0.0, 0.05))
    model, state = _unpowered(model_class, params)
    terminal = math.sqrt(params.mass * params.gravity / 0.05)
    dt = 1e-3
    for k in range(1, 8001):
        state = model.step(state, [0.0] * 6, dt, (0.0, 0.0, 0.0))
        if k % 1000 == 0:
            expected = terminal * math.tanh(params.gravity * k * dt / terminal)
            assert state.velocity[2] == pytest.approx(expected, rel=1e-9)
    assert state.velocity[2] == pytest.approx(terminal, rel=2e-3)


@pytest.mark.parametrize('model_class', MODELS)
def test_an_unpowered_body_drifts_up_to_a_constant_wind(model_class):
    """Without gravity, m s' = -c s² for the speed s = W - v relative to the air: s(t) = W / (1 + c W t / m)."""
    params = VehicleParameters(body_drag=(0.04, 0.0, 0.0), gravity=0.0)
    model, state = _unpowered(model_class, params)
    wind, dt = 6.0, 1e-3
    for _ in range(20000):
        state = model.step(state, [0.0] * 6, dt, (wind, 0.0, 0.0))
    expected = wind - wind / (1.0 + 0.04 * wind * 20.0 / params.mass)
    assert state.velocity[0] == pytest.approx(expected, rel=1e-9)
    assert state.velocity[1] == state.velocity[2] == 0.0 and state.angular_velocity == (0.0, 0.0, 0.0)


@pytest.mark.parametrize('model_class', MODELS)
def test_rotor_drag_pulls_a_hovering_vehicle_into_the_wind_exponentially(model_class):
    """Level, at a rotor speed ω that holds the weight: m v' = -n k_d ω (v - W), v(t) = W (1 - e^{-t/τ}),
    τ = m / (n k_d ω); the hubs' H-forces and the rolling moments cancel, so it stays level."""
    omega = 500.0
    params = VehicleParameters(rotor_drag_coefficient=8.06428e-05, rolling_moment_coefficient=1e-06,
                               body_drag=(0.0, 0.0, 0.0), motor_time_constant=0.0,
                               gravity=6 * 8.54858e-06 * omega ** 2 / 1.5)
    model = model_class(params, ground=False)
    state = model.initial_state(position=(0.0, 0.0, -10.0), rotor_speeds=[omega] * 6)
    wind, dt = (3.0, -2.0, 0.0), 1e-3
    tau = params.mass / (6 * params.rotor_drag_coefficient * omega)
    for _ in range(5000):
        state = model.step(state, [omega] * 6, dt, wind)
    decay = 1.0 - math.exp(-5.0 / tau)
    assert state.velocity[0] == pytest.approx(3.0 * decay, rel=1e-9)
    assert state.velocity[1] == pytest.approx(-2.0 * decay, rel=1e-9)
    assert max(abs(w) for w in state.angular_velocity) < 1e-12 and abs(state.velocity[2]) < 1e-9


@pytest.mark.parametrize('model_class', MODELS)
def test_rate_damping_decays_a_spin_exponentially(model_class):
    """I r' = -d r: r(t) = r0 e^{-d t / I} (rotors still, no air moving)."""
    params = VehicleParameters(rate_damping=(0.0, 0.0, 0.01), gravity=0.0)
    model, state = _unpowered(model_class, params, angular_velocity=(0.0, 0.0, 4.0))
    for _ in range(3000):
        state = model.step(state, [0.0] * 6, 1e-3, (0.0, 0.0, 0.0))
    assert state.angular_velocity[2] == pytest.approx(4.0 * math.exp(-0.01 * 3.0 / 0.0977), rel=1e-9)


@pytest.mark.parametrize(('python', 'kernel'), PAIRS, ids=['quaternion', 'euler'])
def test_the_kernels_carry_every_term_as_the_reference(python, kernel):
    """A gusty ten seconds, the wind changing every step: the compiled flight is the reference's to round-off."""
    reference, compiled = python(AERO), kernel(AERO)
    rng = np.random.default_rng(3)
    state = reference.initial_state(position=(0.0, 0.0, -20.0), quaternion=euler_to_quaternion((0.2, -0.1, 0.5)),
                                    velocity=(1.0, -2.0, 0.5), angular_velocity=(0.3, -0.2, 0.4),
                                    rotor_speeds=[AERO.hover_rotor_speed] * 6)
    a = b = state
    for _ in range(10000):
        command = AERO.hover_rotor_speed + rng.normal(0.0, 5.0, 6)
        wind = tuple(rng.normal(0.0, 4.0, 3))
        a, b = reference.step(a, command, 1e-3, wind), compiled.step(b, command, 1e-3, wind)
    x, y = np.array(reference.to_flat(a)), np.array(compiled.to_flat(b))
    np.testing.assert_allclose(y, x, rtol=1e-9, atol=1e-9 * np.abs(x).max())
    # And the air matters: moving through still air, modelled, is not the unmodelled step.
    hover = [AERO.hover_rotor_speed] * 6
    unmodelled, modelled = reference.step(state, hover, 1e-3), reference.step(state, hover, 1e-3, (0.0, 0.0, 0.0))
    assert modelled.velocity[0] < unmodelled.velocity[0] and modelled.velocity[1] > unmodelled.velocity[1]


def test_still_air_unmodelled_leaves_the_aerodynamic_figures_unread():
    """wind None is the paper's model, bit for bit, whatever the vehicle's aerodynamic figures."""
    plain, aero = QuaternionModel(), QuaternionModel(AERO)
    state = plain.initial_state(position=(0.0, 0.0, -5.0), velocity=(2.0, 1.0, 0.0),
                                rotor_speeds=[AERO.hover_rotor_speed] * 6)
    a = b = state
    for _ in range(200):
        a, b = plain.step(a, [450.0] * 6, 1e-3), aero.step(b, [450.0] * 6, 1e-3)
    assert a == b
