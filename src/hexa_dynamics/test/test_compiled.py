"""The compiled RK4 kernels against the readable Python models, which are the reference.

Per step to 1e-12 relative, over 10 s random flights to 1e-9 m, and with the same errors,
ground contact and faults. (On the machines measured they agree bit for bit: the kernels do
the same IEEE operations in the same order, without fast-math or fused multiply-adds; the
tests ask only for the tolerances, which hold wherever a compiler or libm differs.) And a
wrong call of a kernel raises, naming the array, instead of writing past it.
"""

import dataclasses
import math
import random

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hexa_common.core.rotations import euler_to_quaternion
from hexa_common.core.vehicle import VehicleParameters
from hexa_dynamics.physics import compiled
from hexa_dynamics.physics.compiled_model import CompiledEulerModel, CompiledQuaternionModel
from hexa_dynamics.physics.cores import advance, make_core_model
from hexa_dynamics.physics.model import EulerModel, QuaternionModel
from hexa_dynamics.physics.state import (
    STATE_LAYOUT,
    GimbalLockError,
    NonFiniteStateError,
    VehicleState,
    state_from_parts,
)

DT = 1e-3
FIREFLY = VehicleParameters()
HOVER = FIREFLY.hover_rotor_speed
VEHICLES = {
    'firefly': FIREFLY,
    'ideal motors, drag': VehicleParameters(motor_time_constant=0.0, linear_drag=0.3),
    'rotor 3 stopped, rotor 5 at 60 %': VehicleParameters(rotor_failed=[False, False, True, False, False, False],
                                                          rotor_efficiency=[1, 1, 1, 1, 0.6, 1]),
    'quad': VehicleParameters(rotor_angles=[math.radians(a) for a in (45, 135, 225, 315)],
                              rotor_directions=[1, -1, 1, -1]),
}
PAIRS = [(QuaternionModel, CompiledQuaternionModel), (EulerModel, CompiledEulerModel)]


def _flat(model, state):
    return np.array(model.to_flat(state))


def _assert_close(reference, compiled, python_state, compiled_state, rtol=1e-12):
    a, b = _flat(reference, python_state), _flat(compiled, compiled_state)
    np.testing.assert_allclose(b, a, rtol=rtol, atol=rtol * np.max(np.abs(a)))
    assert compiled_state.on_ground == python_state.on_ground


@pytest.mark.parametrize('vehicle', VEHICLES.values(), ids=VEHICLES.keys())
@pytest.mark.parametrize(('python', 'kernel'), PAIRS, ids=['quaternion', 'euler'])
@settings(max_examples=40, deadline=None)
@given(data=st.data())
def test_one_step_matches_the_python_model(python, kernel, vehicle, data):
    reference, compiled = python(vehicle), kernel(vehicle)
    n = vehicle.rotor_count
    floats = st.floats(-3.0, 3.0)
    euler = (data.draw(floats), data.draw(st.floats(-1.4, 1.4)), data.draw(floats))
    state = reference.initial_state(
        position=(data.draw(floats), data.draw(floats), data.draw(st.floats(-50.0, -0.5))),
        quaternion=euler_to_quaternion(euler), velocity=[data.draw(floats) for _ in range(3)],
        angular_velocity=[data.draw(floats) for _ in range(3)],
        rotor_speeds=[data.draw(st.floats(0.0, 838.0)) for _ in range(n)])
    command = [data.draw(st.floats(-100.0, 1000.0)) for _ in range(n)]  # beyond the limits too: clamped alike
    _assert_close(reference, compiled, reference.step(state, command, DT), compiled.step(state, command, DT))


@pytest.mark.parametrize(('python', 'kernel'), PAIRS, ids=['quaternion', 'euler'])
def test_ten_second_random_flights_agree_to_a_nanometre(python, kernel):
    rng = random.Random(7)
    reference, compiled = python(), kernel()
    a = b = reference.initial_state(position=(0.0, 0.0, -20.0), rotor_speeds=[HOVER] * 6)
    for block in range(500):  # 10 s: a new command every 20 ms, stepped singly and in runs
        command = tuple(HOVER * (1.0 + 0.05 * rng.uniform(-1.0, 1.0)) for _ in range(6))
        for _ in range(20):
            a = reference.step(a, command, DT)
        if block % 2:
            b, taken, error = compiled.advance(b, command, DT, 20)
            assert (taken, error) == (20, None)
        else:
            for _ in range(20):
                b = compiled.step(b, command, DT)
    assert np.max(np.abs(np.subtract(a.position, b.position))) < 1e-9
    _assert_close(reference, compiled, a, b, rtol=1e-9)


@pytest.mark.parametrize(('python', 'kernel'), PAIRS, ids=['quaternion', 'euler'])
def test_free_fall_and_hover_are_the_closed_forms(python, kernel):
    compiled = kernel(VehicleParameters(motor_time_constant=0.0))
    falling, taken, _ = compiled.advance(compiled.initial_state(position=(0.0, 0.0, -100.0)), [0.0] * 6, DT, 1000)
    assert taken == 1000
    assert falling.position[2] == pytest.approx(-100.0 + 0.5 * FIREFLY.gravity, rel=1e-12)  # RK4 is exact for t²
    assert falling.velocity[2] == pytest.approx(FIREFLY.gravity, rel=1e-12)
    hover = compiled.initial_state(position=(0.0, 0.0, -5.0), rotor_speeds=[HOVER] * 6)
    held, _, _ = compiled.advance(hover, [HOVER] * 6, DT, 2000)
    assert abs(held.position[2] + 5.0) < 1e-9 and max(map(abs, held.angular_velocity)) < 1e-9


def test_gimbal_lock_and_a_blown_up_state_raise_the_reference_errors():
    compiled = CompiledEulerModel()
    at_lock = compiled.initial_state(position=(0.0, 0.0, -10.0), quaternion=euler_to_quaternion((0.0, 1.5705, 0.0)))
    with pytest.raises(GimbalLockError) as raised:
        compiled.step(at_lock, [HOVER] * 6, DT)
    with pytest.raises(GimbalLockError) as reference:
        EulerModel().step(EulerModel().initial_state(position=(0.0, 0.0, -10.0),
                                                     quaternion=euler_to_quaternion((0.0, 1.5705, 0.0))),
                          [HOVER] * 6, DT)
    assert str(raised.value) == str(reference.value)
    model = CompiledQuaternionModel()
    with pytest.raises(NonFiniteStateError):
        model.step(model.initial_state(position=(0.0, 0.0, -1.0)), [math.nan] * 6, DT)


def test_advance_stops_at_the_error_with_the_last_good_state():
    compiled, reference = CompiledEulerModel(), EulerModel()
    # Pitching up at 2 rad/s from 80 deg: the lock comes within the run.
    state = compiled.initial_state(position=(0.0, 0.0, -10.0), quaternion=euler_to_quaternion((0.0, 1.40, 0.0)),
                                   angular_velocity=(0.0, 2.0, 0.0), rotor_speeds=[HOVER] * 6)
    last, taken, error = compiled.advance(state, [HOVER] * 6, DT, 500)
    assert isinstance(error, GimbalLockError) and 0 < taken < 500
    expected, _, reference_error = advance(reference, state, [HOVER] * 6, DT, 500)
    assert str(error) == str(reference_error)
    _assert_close(reference, compiled, expected, last)


@pytest.mark.parametrize(('python', 'kernel'), PAIRS, ids=['quaternion', 'euler'])
def test_landing_settles_on_the_ground_as_the_python_model(python, kernel):
    reference, compiled = python(), kernel()
    a = b = c = reference.initial_state(position=(0.0, 0.0, -0.05), velocity=(0.5, 0.0, 1.0),
                                        rotor_speeds=[HOVER] * 6)
    for _ in range(100):
        a = reference.step(a, [0.8 * HOVER] * 6, DT)
        c = compiled.step(c, [0.8 * HOVER] * 6, DT)  # its one-call path in the air, advance's once it lands
    b, taken, _ = compiled.advance(b, [0.8 * HOVER] * 6, DT, 100)
    assert taken == 100 and a.on_ground and b.on_ground and c.on_ground
    _assert_close(reference, compiled, a, b)
    _assert_close(reference, compiled, a, c)


def test_state_parts_are_the_flat_state_and_step_state_leaves_a_failed_step_unkept():
    model = CompiledQuaternionModel()
    start = model.initial_state(position=(0.0, 0.0, -5.0), rotor_speeds=[HOVER] * 6)
    state = model.step(start, [1.1 * HOVER] * 6, DT)
    work = model._work
    # A copy of the doubles, no arithmetic: equal bit for bit on every machine.
    assert model.from_flat(work[compiled.Y].tolist()) == state
    assert compiled.state_parts(work, compiled.Y, 4) == (state.position, state.velocity, state.attitude,
                                                         state.angular_velocity, state.rotor_speeds)
    # The state step_state made in C is the one state_from_parts makes, field for field, and a VehicleState.
    assert type(state) is VehicleState and state == state_from_parts(*compiled.state_parts(work, compiled.Y, 4))
    assert state.on_ground is False and hash(state) == hash(model.from_flat(work[compiled.Y].tolist()))
    with pytest.raises(dataclasses.FrozenInstanceError):
        state.position = (0.0, 0.0, 0.0)
    before = work[compiled.Y].copy()
    for layout in ((VehicleState,), (VehicleState, STATE_LAYOUT[1][:5]), (VehicleState, (len,) * 6)):
        with pytest.raises(TypeError, match='layout must be'):  # refused before the step: work[Y] as it was
            compiled.step_state(compiled.QUATERNION, DT, model._constants, model._rotors, True, work, layout)
        np.testing.assert_array_equal(work[compiled.Y], before)
    work[compiled.U, :6] = math.nan
    assert compiled.step_state(compiled.QUATERNION, DT, model._constants, model._rotors, True, work,
                               STATE_LAYOUT) is None
    np.testing.assert_array_equal(work[compiled.Y], before)
    for arguments, message in (((work, compiled.WORK_ROWS, 4), 'row must be in'), ((work, compiled.Y, 5), '3 or 4'),
                               ((work[:, :13].copy(), compiled.Y, 4), 'hold no state')):
        with pytest.raises(ValueError, match=message):
            compiled.state_parts(*arguments)
    with pytest.raises(TypeError, match='takes 7 arguments'):
        compiled.step_state(compiled.QUATERNION, DT)


def test_a_list_command_changed_in_place_is_read_again():
    compiled, reference = CompiledQuaternionModel(), QuaternionModel()
    state = compiled.initial_state(position=(0.0, 0.0, -5.0), rotor_speeds=[HOVER] * 6)
    command = [HOVER] * 6
    first = compiled.step(state, command, DT)
    command[0] = 0.0
    # Exact on purpose, as the kernel promises on one machine: the reference's operations in its order, no
    # contraction into FMAs (setup.py: -ffp-contract=off), the same libm in one process. Not across machines.
    assert compiled.step(first, command, DT) == reference.step(reference.step(state, [HOVER] * 6, DT), command, DT)


def test_core_names_choose_the_model():
    assert type(make_core_model('compiled', 'euler')) is CompiledEulerModel
    assert type(make_core_model('python', 'quaternion')) is QuaternionModel
    with pytest.raises(ValueError, match='physics_core'):
        make_core_model('cython', 'quaternion')
    with pytest.raises(ValueError, match='attitude_representation'):
        make_core_model('compiled', 'rodrigues')


def _kernel_arrays(rotor_count=6):
    model = CompiledQuaternionModel()
    return model._constants, model._rotors[:rotor_count], np.zeros((compiled.WORK_ROWS, 13 + rotor_count))


def test_the_kernels_refuse_arrays_that_do_not_fit_and_name_them():
    constants, rotors, work = _kernel_arrays()
    assert compiled.steps(compiled.QUATERNION, DT, 0, constants, rotors, True, work) == (0, compiled.OK)
    q, narrow = compiled.QUATERNION, work[:, :-1].copy()
    columns, rows = len(compiled.ROTOR_COLUMNS), compiled.WORK_ROWS
    wrong = {  # what the error says: (its type, the arguments of steps)
        'constants': (TypeError, (q, DT, 1, constants.astype(np.float32), rotors, True, work)),
        rf'rotors has shape \(6, 3\), expected \(n, {columns}\)': (ValueError, (q, DT, 1, constants,
                                                                             rotors[:, :3].copy(), True, work)),
        rf'work has shape \({rows}, 18\), expected \({rows}, 19\)': (ValueError, (q, DT, 1, constants, rotors, True,
                                                                                narrow)),
        'C-contiguous': (TypeError, (q, DT, 1, constants, rotors, True, np.zeros_like(work)[:, ::-1])),
        'kind': (ValueError, (7, DT, 1, constants, rotors, True, work)),
        'count': (ValueError, (compiled.EULER, DT, -1, constants, rotors, True, narrow)),
    }
    for message, (error, arguments) in wrong.items():
        with pytest.raises(error, match=message):
            compiled.steps(*arguments)
    read_only = work.copy()
    read_only.flags.writeable = False
    with pytest.raises(TypeError, match='writable'):
        compiled.load_command([1.0] * 6, constants, rotors, read_only)
    with pytest.raises(ValueError, match='command must have 6 values, got 5'):
        compiled.load_command([1.0] * 5, constants, rotors, work)
    with pytest.raises(TypeError):
        compiled.load_command(['fast'] * 6, constants, rotors, work)
    with pytest.raises(ValueError, match='rotor_speeds must have 6 values'):
        compiled.load_state((0, 0, 0), (0, 0, 0), (1, 0, 0, 0), (0, 0, 0), [0.0] * 5, work)
    with pytest.raises(TypeError, match='takes 7 arguments'):
        compiled.steps(compiled.QUATERNION, DT, 1)


def test_the_layout_has_a_name_for_every_constant_and_column():
    model = CompiledEulerModel(FIREFLY)
    assert model._constants.shape == (len(compiled.CONSTANTS),)
    assert model._rotors.shape == (6, len(compiled.ROTOR_COLUMNS))
    with pytest.raises(KeyError):
        compiled.constant_array({'gravity': 9.81})
