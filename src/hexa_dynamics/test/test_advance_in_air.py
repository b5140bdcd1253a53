"""`cores.advance_in_air`: many steps in moving air, the same floats as the world's old loop of one `air.step`
and one step at a time, whichever way it takes them (the compiled kernel's batches of turbulence and physics,
one `advance` in a steady wind, or a step at a time), through the ends a step can have (the ground, the bounds)."""

import math

import numpy as np
import pytest

from hexa_common.core.vehicle import VehicleParameters
from hexa_dynamics.physics import compiled
from hexa_dynamics.physics.compiled_model import CompiledEulerModel, CompiledQuaternionModel
from hexa_dynamics.physics.cores import advance, advance_in_air
from hexa_dynamics.physics.model import QuaternionModel
from hexa_dynamics.physics.state import MAX_POSITION, StateOutOfBoundsError
from hexa_dynamics.physics.wind import Gust, WindField, WindSettings

DT = 1e-3
PARAMS = VehicleParameters()
HOVER = PARAMS.hover_rotor_speed
TURBULENT = WindSettings(mean=(2.0, -1.5, 0.2), turbulence=4.0, seed=11)


def _one_at_a_time(model, state, command, steps, *, air, start_s):
    """The loop every caller had: the air's step, then one step of the model in its wind."""
    for k in range(steps):
        wind = air.step(start_s + k * DT, -state.position[2], state.velocity, DT)
        state, _, error = advance(model, state, command, DT, 1, wind=wind)
        if error is not None:
            return state, k, error
    return state, steps, None


def _fly_both(model_class, settings, state_of, commands, run):
    """Both ways from the same start in twin air, `run` steps a command; (states, winds) of each, and the errors."""
    flown = []
    for way in ('kernel', 'reference'):
        model = model_class(PARAMS)
        state = state_of(model)
        air = WindField(settings, '/hexa1', height=-state.position[2])
        states, winds, errors = [], [], []
        for k, command in enumerate(commands):
            if way == 'kernel':
                state, taken, error = advance_in_air(model, state, command, DT, run, air=air,
                                                     time_at=lambda i, at=k * run: (at + i) * DT)
            else:
                state, taken, error = _one_at_a_time(model, state, command, run, air=air, start_s=k * run * DT)
            states.append(state)
            winds.append(air.wind)
            errors.append((taken, type(error), str(error)) if error is not None else None)
            if error is not None:
                break
        after = air.step(1.0, 2.0, (0.0, 0.0, 0.0), DT)  # the turbulence's draws and filters stand where they did
        flown.append((states, winds, errors, after))
    return flown


def _commands(periods, spread=0.08):
    return [tuple(HOVER * (1.0 + spread * math.sin(0.7 * k + i)) for i in range(PARAMS.rotor_count))
            for k in range(periods)]


@pytest.mark.parametrize('model_class', [CompiledQuaternionModel, CompiledEulerModel])
@pytest.mark.parametrize('run', [1, 4, 25])
def test_turbulent_flight_is_the_step_at_a_time_loops_bit_for_bit(model_class, run):
    # 1500 steps: past the turbulence's first block of draws (512 steps), so a batch meets its end.
    periods = 1500 // run
    start = lambda model: model.initial_state(position=(0.0, 0.0, -20.0), rotor_speeds=[HOVER] * PARAMS.rotor_count)  # noqa: E731
    kernel, reference = _fly_both(model_class, TURBULENT, start, _commands(periods), run)
    assert kernel == reference
    states = kernel[0]
    assert len(states) == periods and not states[-1].on_ground
    assert max(abs(w - m) for w, m in zip(kernel[1][-1], TURBULENT.mean)) > 0.01  # the air did move


def test_the_kernel_takes_the_steps_and_the_loop_is_not_what_flies():
    """advance_in_air batches: one kernel call flies a whole run, not one `air.step` a step."""
    model = CompiledQuaternionModel(PARAMS)
    air = WindField(TURBULENT, '/hexa1', height=20.0)
    calls = []
    air.step = lambda *args: calls.append(args)  # a step at a time would call this
    state = model.initial_state(position=(0.0, 0.0, -20.0), rotor_speeds=[HOVER] * PARAMS.rotor_count)
    _, taken, error = advance_in_air(model, state, (HOVER,) * PARAMS.rotor_count, DT, 40, air=air,
                                     time_at=lambda k: k * DT)
    assert (taken, error, calls) == (40, None, [])


def test_a_batch_that_lands_ends_as_the_loop_does():
    """The ground inside a batch: the kernel stops before that step, the model settles it, the batch goes on."""
    start = lambda model: model.initial_state(position=(0.0, 0.0, -0.05), velocity=(0.3, 0.0, 1.5),  # noqa: E731
                                              rotor_speeds=[0.6 * HOVER] * PARAMS.rotor_count)
    commands = [(0.5 * HOVER,) * PARAMS.rotor_count] * 20
    kernel, reference = _fly_both(CompiledQuaternionModel, TURBULENT, start, commands, 10)
    assert kernel == reference
    assert kernel[0][-1].on_ground and kernel[0][-1].position[2] == 0.0


def test_a_step_past_the_bounds_raises_the_references_error_after_the_same_steps():
    start = lambda model: model.initial_state(position=(MAX_POSITION - 0.05, 0.0, -20.0),  # noqa: E731
                                              velocity=(20.0, 0.0, 0.0), rotor_speeds=[HOVER] * PARAMS.rotor_count)
    kernel, reference = _fly_both(CompiledQuaternionModel, TURBULENT, start, _commands(3), 8)
    assert kernel == reference
    (taken, kind, message), = [e for e in kernel[2] if e is not None]
    assert kind is StateOutOfBoundsError and 0 < taken < 8 and 'physical bounds' in message


@pytest.mark.parametrize('settings, model_class', [
    (WindSettings(mean=(3.0, 1.0, 0.0)), CompiledQuaternionModel),  # steady: one advance
    (WindSettings(mean=(3.0, 1.0, 0.0), turbulence=2.0, seed=4,
                  gusts=(Gust(start=0.05, amplitude=(0.0, 4.0, 0.0), length=3.0),)), CompiledQuaternionModel),
    (TURBULENT, QuaternionModel),  # the Python model: a step at a time
])
def test_other_air_and_models_fly_as_the_loop_does(settings, model_class):
    start = lambda model: model.initial_state(position=(0.0, 0.0, -20.0), rotor_speeds=[HOVER] * PARAMS.rotor_count)  # noqa: E731
    kernel, reference = _fly_both(model_class, settings, start, _commands(60), 4)
    assert kernel == reference


def test_the_kernel_refuses_what_it_cannot_fly():
    model = CompiledQuaternionModel(PARAMS)
    air = WindField(TURBULENT, '/hexa1', height=20.0)
    filters, noise, at, _ = air.turbulence.kernel_draws(4)
    state = model.initial_state(position=(0.0, 0.0, -20.0), rotor_speeds=[HOVER] * PARAMS.rotor_count)
    command = (HOVER,) * PARAMS.rotor_count
    model._load_air(air.wind)
    model._load(state, command, DT)
    arrays = (model._constants, model._rotors, True, model._work)

    def call(*, count=4, figures=air.kernel_figures, filters=filters, noise=noise, at=at, constants=None):
        arguments = (constants if constants is not None else arrays[0], *arrays[1:])
        return compiled.turbulent_steps(compiled.QUATERNION, DT, count, *arguments, figures, filters, noise, at)

    with pytest.raises(ValueError, match='noise holds 5 draws from 0: fewer than 2 steps take'):
        call(count=2, noise=np.zeros(5), at=0)
    with pytest.raises(ValueError, match='air has shape'):
        call(figures=np.zeros(3))
    with pytest.raises(ValueError, match='filters has shape'):
        call(filters=np.zeros(3))
    still = model._constants.copy()
    still[compiled.CONSTANTS.index('AIR')] = 0.0
    with pytest.raises(ValueError, match=r'constants\[AIR\] must be 1'):
        call(constants=still)
    assert call() == (4, compiled.OK)
