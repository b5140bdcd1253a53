"""The physics core against closed forms and conservation laws."""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from hexa_common.core.exact_linear_algebra import BoxLeastSquares, box_linear_program_range, pseudo_inverse
from hexa_common.core.parameter_spec import parameter_fields
from hexa_common.core.rotations import quaternion_exp, quaternion_multiply
from hexa_common.core.vehicle import VehicleParameters, allocation_matrix, allocation_pseudo_inverse
from hexa_dynamics.physics.integrators import integrate_adaptive, solve_ivp_step
from hexa_dynamics.physics.model import EULER_SINGULARITY_COS, EulerModel, QuaternionModel, make_model
from hexa_dynamics.physics.state import GimbalLockError, NonFiniteStateError
from hexa_dynamics.physics.vehicle_setup import VehicleSetup
from hexa_dynamics.physics.world_parameters import WorldParameters

DT = 1e-3
FIREFLY = VehicleParameters()
BOTH_MODELS = [QuaternionModel, EulerModel]


def _fly(model, state, command, seconds, dt=DT):
    for _ in range(round(seconds / dt)):
        state = model.step(state, command, dt)
    return state


def _torque_free(inertia=FIREFLY.inertia):
    """A vehicle in free space: no gravity, rotors stopped."""
    return VehicleParameters(inertia=inertia, gravity=0.0)


def test_hover_speed_of_the_defaults():
    assert FIREFLY.hover_rotor_speed == pytest.approx(535.6, abs=0.05)
    assert FIREFLY.max_thrust / FIREFLY.weight == pytest.approx(2.45, abs=0.005)


@pytest.mark.parametrize('model_class', BOTH_MODELS)
def test_hover_at_trim_holds_position(model_class):
    model = model_class()
    hover = [FIREFLY.hover_rotor_speed] * 6
    start = model.initial_state(position=(0.0, 0.0, -10.0), rotor_speeds=hover)
    end = _fly(model, start, hover, 10.0)
    drift = np.subtract(end.position, start.position)
    print(f'{model_class.__name__}: hover drift after 10 s = {np.abs(drift).max():.3e} m')
    assert np.abs(drift).max() < 1e-9


@pytest.mark.parametrize('model_class', BOTH_MODELS)
def test_free_fall_matches_closed_form(model_class):
    model = model_class()
    state = model.initial_state(position=(0.0, 0.0, -200.0))
    g = FIREFLY.gravity
    for second in range(1, 6):
        state = _fly(model, state, [0.0] * 6, 1.0)
        expected_z = -200.0 + 0.5 * g * second**2
        assert state.position[2] == pytest.approx(expected_z, abs=1e-9)
        assert state.velocity[2] == pytest.approx(g * second, abs=1e-9)
        assert state.position[:2] == (0.0, 0.0)


def test_constant_body_rate_matches_closed_form():
    # With a spherical inertia and no torque, any body rate stays constant.
    model = QuaternionModel(_torque_free(inertia=(0.05, 0.05, 0.05)), ground=False)
    omega = (0.7, -1.1, 0.4)
    q0 = tuple(Rotation.from_euler('ZYX', [0.3, -0.2, 0.1]).as_quat(scalar_first=True))
    state = model.initial_state(quaternion=q0, angular_velocity=omega)
    worst = 0.0
    for step in range(1, 10_001):
        state = model.step(state, [0.0] * 6, DT)
        if step % 500 == 0:
            t = step * DT
            expected = quaternion_multiply(q0, quaternion_exp(tuple(w * t for w in omega)))
            worst = max(worst, np.abs(np.subtract(state.attitude, expected)).max())
    print(f'constant-rate quaternion error over 10 s: {worst:.3e}')
    assert worst < 1e-9


def _angular_momentum_and_energy(model, state):
    inertia = np.array(model.params.inertia)
    omega = np.array(state.angular_velocity)
    body_momentum = inertia * omega
    world_momentum = np.array(model.rotation_matrix(state)) @ body_momentum
    return world_momentum, 0.5 * omega @ body_momentum


@pytest.mark.parametrize('model_class', BOTH_MODELS)
def test_torque_free_tumble_conserves_momentum_and_energy(model_class):
    model = model_class(_torque_free(), ground=False)
    # Close to the intermediate axis, so the tumble is a real one (Dzhanibekov flips).
    state = model.initial_state(angular_velocity=(0.01, 3.0, 0.02), quaternion=(1.0, 0.0, 0.0, 0.0))
    if model_class is EulerModel:
        # Pitch tumbles right through ±90° there; the Euler model tumbles about roll instead.
        state = model.initial_state(angular_velocity=(3.0, 0.02, 0.01))
    momentum0, energy0 = _angular_momentum_and_energy(model, state)
    worst_momentum = worst_energy = 0.0
    for _ in range(10):
        state = _fly(model, state, [0.0] * 6, 1.0)
        momentum, energy = _angular_momentum_and_energy(model, state)
        worst_momentum = max(worst_momentum, np.linalg.norm(momentum - momentum0) / np.linalg.norm(momentum0))
        worst_energy = max(worst_energy, abs(energy - energy0) / energy0)
    print(f'{model_class.__name__}: relative drift of |L| {worst_momentum:.3e}, of energy {worst_energy:.3e}')
    assert worst_momentum < 1e-6
    assert worst_energy < 1e-6


def test_tumble_really_tumbles():
    """The intermediate-axis spin of the tumble test flips, so it exercises the attitude fully."""
    model = QuaternionModel(_torque_free(), ground=False)
    state = model.initial_state(angular_velocity=(0.01, 3.0, 0.02))
    rates = [_fly(model, state, [0.0] * 6, t).angular_velocity[1] for t in (2.0, 4.0, 6.0, 8.0, 10.0)]
    assert min(rates) < -2.0  # the spin about y reversed at least once


def test_quaternion_norm_stays_unit():
    model = QuaternionModel(_torque_free(), ground=False)
    state = model.initial_state(angular_velocity=(2.0, -3.0, 5.0))
    worst = 0.0
    for _ in range(20_000):
        state = model.step(state, [0.0] * 6, DT)
        worst = max(worst, abs(math.fsum(c * c for c in state.attitude) - 1.0))
    assert worst < 1e-12


def _gentle_command(params, t):
    hover = params.hover_rotor_speed
    roll_bias = 0.01 * math.sin(2.0 * t)
    yaw_bias = 0.02 * math.cos(1.3 * t)
    return [
        hover * (1.02 + roll_bias * math.copysign(1.0, math.sin(a)) + 0.005 * math.cos(a) + yaw_bias * d)
        for a, d in zip(params.rotor_angles, params.rotor_directions)
    ]


def test_both_parameterisations_agree_away_from_gimbal_lock():
    quaternion_model, euler_model = QuaternionModel(), EulerModel()
    start = dict(position=(0.0, 0.0, -5.0), rotor_speeds=[FIREFLY.hover_rotor_speed] * 6)
    q_state, e_state = quaternion_model.initial_state(**start), euler_model.initial_state(**start)
    max_pitch = worst = 0.0
    for i in range(5000):
        command = _gentle_command(FIREFLY, i * DT)
        q_state = quaternion_model.step(q_state, command, DT)
        e_state = euler_model.step(e_state, command, DT)
        max_pitch = max(max_pitch, abs(euler_model.euler(e_state)[1]))
        worst = max(
            worst,
            np.abs(np.subtract(q_state.position, e_state.position)).max(),
            np.abs(np.subtract(q_state.velocity, e_state.velocity)).max(),
            np.abs(np.subtract(q_state.angular_velocity, e_state.angular_velocity)).max(),
            np.abs(np.subtract(quaternion_model.rotation_matrix(q_state), euler_model.rotation_matrix(e_state))).max(),
        )
    travelled = np.linalg.norm(q_state.position)
    print(f'models differ by at most {worst:.3e} over {travelled:.2f} m, peak pitch {math.degrees(max_pitch):.1f}°')
    assert travelled > 1.0 and max_pitch > math.radians(2.0)  # a real flight, not a hover
    assert worst < 1e-9


# Pitch and yaw body rates, started at the roll that makes the rotation axis horizontal:
# the nose then sweeps a vertical circle and points straight up after a quarter turn.
LOOP_RATE = (0.0, 2.0, 0.5)
LOOP_START = tuple(Rotation.from_euler('x', -math.atan2(0.5, 2.0)).as_quat(scalar_first=True))
LOOP_QUARTER_TURN = (math.pi / 2) / math.hypot(2.0, 0.5)


def test_loop_manoeuvre_passes_straight_up():
    model = QuaternionModel(_torque_free(inertia=(0.05, 0.05, 0.05)), ground=False)
    state = model.initial_state(quaternion=LOOP_START, angular_velocity=LOOP_RATE)
    peak = 0.0
    for _ in range(1500):
        state = model.step(state, [0.0] * 6, DT)
        peak = max(peak, model.euler(state)[1])
    assert peak > math.radians(89.9)


def test_euler_model_flags_pitch_through_ninety_degrees():
    model = EulerModel(_torque_free(inertia=(0.05, 0.05, 0.05)), ground=False)
    state = model.initial_state(quaternion=LOOP_START, angular_velocity=LOOP_RATE)
    steps = 0
    with pytest.raises(GimbalLockError) as raised:
        while steps < 2000:
            state = model.step(state, [0.0] * 6, DT)
            steps += 1
    assert abs(math.cos(raised.value.pitch)) < 0.01
    assert (steps + 1) * DT == pytest.approx(LOOP_QUARTER_TURN, abs=2 * DT)


def test_euler_model_refuses_to_start_at_gimbal_lock():
    model = EulerModel(ground=False)
    state = model.initial_state(quaternion=tuple(Rotation.from_euler('y', math.pi / 2).as_quat(scalar_first=True)))
    assert abs(math.cos(state.attitude[1])) < EULER_SINGULARITY_COS
    with pytest.raises(GimbalLockError):
        model.step(state, [0.0] * 6, DT)


@pytest.mark.parametrize('model_class', BOTH_MODELS)
def test_ground_holds_a_vehicle_with_motors_off(model_class):
    model = model_class()
    state = _fly(model, model.initial_state(), [0.0] * 6, 3.0)
    assert state.position == (0.0, 0.0, 0.0) and state.on_ground
    assert model.specific_force(state) == pytest.approx((0.0, 0.0, -FIREFLY.gravity))


@pytest.mark.parametrize('model_class', BOTH_MODELS)
def test_touchdown_stops_vertical_and_angular_motion(model_class):
    model = model_class()
    state = model.initial_state(position=(1.0, 2.0, -1.0), angular_velocity=(0.2, -0.1, 0.3))
    lowest = -1.0
    for _ in range(2000):
        state = model.step(state, [0.0] * 6, DT)
        lowest = max(lowest, state.position[2])
    assert lowest == 0.0  # never below the ground plane (NED: z > 0 is underground)
    assert state.on_ground and state.velocity == (0.0, 0.0, 0.0) and state.angular_velocity == (0.0, 0.0, 0.0)
    roll, pitch, _ = model.euler(state)
    assert roll == pytest.approx(0.0, abs=1e-12) and pitch == pytest.approx(0.0, abs=1e-12)


def test_vehicle_stays_on_ground_until_thrust_exceeds_weight():
    model = QuaternionModel()
    below = _fly(model, model.initial_state(), [0.99 * FIREFLY.hover_rotor_speed] * 6, 1.0)
    assert below.on_ground and below.position[2] == 0.0
    above = _fly(model, below, [1.05 * FIREFLY.hover_rotor_speed] * 6, 1.0)
    assert not above.on_ground and above.position[2] < -0.05


@pytest.mark.parametrize(
    'field, value',
    [
        ('mass', 0.0), ('mass', -1.0), ('mass', math.nan),
        ('inertia', (0.03, 0.0, 0.09)), ('inertia', (0.03, -0.04, 0.05)), ('inertia', (0.01, 0.01, 0.2)),
        ('inertia', (0.03, 0.04)), ('arm_length', 0.0),
        ('thrust_coefficient', -1e-6), ('moment_constant', -0.01), ('motor_time_constant', -0.1),
        ('max_rotor_speed', 0.0), ('rotor_inertia', -1e-5), ('gravity', -9.81), ('linear_drag', -0.1),
        ('gravity', 500.0), ('motor_time_constant', 11.0),  # above the range the node's descriptors give
        ('rotor_angles', (0.0,) * 6), ('rotor_directions', (1, 1, 1, 1, 1, 1)),
        ('rotor_directions', (1, -1, 1)), ('rotor_directions', (1, 2, 1, -1, 1, -1)), ('rotor_angles', 'abc'),
    ],
)
def test_invalid_parameter_raises_naming_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        VehicleParameters(**{field: value})


@pytest.mark.parametrize('cls', [VehicleParameters, WorldParameters, VehicleSetup])
def test_every_described_range_is_enforced_by_the_dataclass(cls):
    """The node's descriptors and the dataclass take their ranges from one place: each bound holds in both."""
    checked = 0
    for f in parameter_fields(cls):
        low, high = f.metadata['minimum'], f.metadata['maximum']
        for outside in ([low - 1.0 - abs(low)] if low is not None else []) + ([2.0 * high + 1.0] if high else []):
            with pytest.raises(ValueError, match=f.name):
                cls(**{f.name: outside})
            checked += 1
        if f.metadata['positive']:
            with pytest.raises(ValueError, match=f.name):
                cls(**{f.name: low})
    assert checked > 0


def test_allocation_matrix_and_its_pseudo_inverse():
    a = allocation_matrix(FIREFLY)
    assert a.shape == (4, FIREFLY.rotor_count)
    np.testing.assert_allclose(a @ allocation_pseudo_inverse(FIREFLY), np.eye(4), atol=1e-9)
    # Equal rotors give pure thrust: no torque about any axis.
    wrench = a @ np.full(6, FIREFLY.hover_rotor_speed**2)
    assert wrench[0] == pytest.approx(FIREFLY.weight)
    np.testing.assert_allclose(wrench[1:], 0.0, atol=1e-12)


def test_the_plain_float_pseudo_inverse_is_numpys_within_round_off_and_refuses_a_dependent_row():
    rng = np.random.default_rng(20261218)
    for shape in [(4, 6), (4, 4), (3, 8), (1, 5)]:
        matrix = rng.normal(size=shape)
        ours = np.array(pseudo_inverse(matrix.tolist()))
        np.testing.assert_allclose(ours, np.linalg.pinv(matrix), rtol=0.0, atol=1e-12)  # LAPACK rounds otherwise
        np.testing.assert_allclose(matrix @ ours, np.eye(shape[0]), rtol=0.0, atol=1e-12)
    with pytest.raises(ValueError, match='row 2 depends'):
        pseudo_inverse([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0]])
    with pytest.raises(ValueError, match='m <= n'):
        pseudo_inverse([[1.0], [2.0]])


def test_the_plain_float_box_least_squares_finds_scipys_minimum():
    from scipy.optimize import lsq_linear

    rng = np.random.default_rng(20261218)
    for _ in range(200):
        n = int(rng.integers(2, 7))
        matrix, upper = rng.normal(size=(n + int(rng.integers(0, 5)), n)), float(rng.uniform(0.2, 3.0))
        solver = BoxLeastSquares(matrix.tolist(), upper)
        for _ in range(3):  # one solver, several targets: each solve starts from the last
            target = rng.normal(size=matrix.shape[0]) * rng.uniform(0.1, 10.0)
            ours = np.array(solver.solve(target.tolist()))
            reference = lsq_linear(matrix, target, bounds=(0.0, upper), method='bvls', tol=1e-15).x
            assert ours.min() >= 0.0 and ours.max() <= upper
            np.testing.assert_allclose(ours, reference, rtol=0.0, atol=1e-9)  # one strictly convex minimum
    with pytest.raises(ValueError, match='positive definite'):
        BoxLeastSquares([[1.0, 1.0], [2.0, 2.0]], 1.0)  # dependent columns: no unique minimum


def _written_out_box_least_squares(rows: list[list[float]], upper: float, target: list[float],
                                   start: list[float]) -> tuple[float, ...]:
    """BoxLeastSquares.solve as it was first written, every sum a generator expression over its terms: the
    reference the faster solve (map(mul), the bound set formed once, gradients of bound variables only) must
    equal bit for bit. Both are IEEE sums of the same terms in the same order, so they must not differ at all."""
    from hexa_common.core.exact_linear_algebra import _cholesky

    n = len(rows[0])
    gram = [[math.fsum(row[i] * row[j] for row in rows) for j in range(n)] for i in range(n)]
    c = [sum(row[j] * b for row, b in zip(rows, target) if b) for j in range(n)]
    scale = max([1.0, *map(abs, c)])
    x = list(start)
    status = [-1 if v <= 0.0 else (1 if v >= upper else 0) for v in x]
    for _ in range(8 * n + 8):
        free = tuple(i for i in range(n) if status[i] == 0)
        if free:
            factor = _cholesky([[gram[i][j] for j in free] for i in free])
            rhs = [c[i] - sum(gram[i][j] * x[j] for j in range(n) if status[j]) for i in free]
            size = len(factor)
            y = [0.0] * size
            for i in range(size):
                y[i] = (rhs[i] - sum(factor[i][k] * y[k] for k in range(i))) / factor[i][i]
            wanted = [0.0] * size
            for i in reversed(range(size)):
                wanted[i] = (y[i] - sum(factor[k][i] * wanted[k] for k in range(i + 1, size))) / factor[i][i]
            step, blocking = 1.0, None
            for i, value in zip(free, wanted):
                change = value - x[i]
                if value < 0.0 and change < 0.0 and -x[i] / change < step:
                    step, blocking = -x[i] / change, (i, -1)
                elif value > upper and change > 0.0 and (upper - x[i]) / change < step:
                    step, blocking = (upper - x[i]) / change, (i, 1)
            for i, value in zip(free, wanted):
                x[i] = value if blocking is None else x[i] + step * (value - x[i])
            if blocking is not None:
                index, side = blocking
                x[index], status[index] = (0.0 if side < 0 else upper), side
                continue
        gradient = [sum(gram[i][j] * x[j] for j in range(n)) - c[i] for i in range(n)]
        released, worst = None, 1e-12 * scale
        for i in range(n):
            if status[i] and gradient[i] * status[i] > worst:
                released, worst = i, gradient[i] * status[i]
        if released is None:
            break
        status[released] = 0
    return tuple(x)


def test_box_least_squares_gives_the_written_out_solves_bits():
    rng = np.random.default_rng(20261225)
    for _ in range(300):
        n = int(rng.integers(2, 7))
        rows, upper = rng.normal(size=(n + int(rng.integers(0, 5)), n)).tolist(), float(rng.uniform(0.2, 3.0))
        solver = BoxLeastSquares(rows, upper)
        for _ in range(4):  # several targets, each from the last answer; some short, as the mix's (zeros too)
            target = (rng.normal(size=len(rows) - int(rng.integers(0, 3))) * rng.uniform(0.1, 10.0)).tolist()
            target = [0.0 if rng.random() < 0.2 else v for v in target]
            start = list(solver._last)
            assert solver.solve(target) == _written_out_box_least_squares(rows, upper, target, start)


def test_the_vertex_linear_program_finds_scipys_range():
    from scipy.optimize import linprog

    rng = np.random.default_rng(20261219)
    found = 0
    for _ in range(200):
        n = int(rng.integers(3, 7))
        equalities, objective = rng.normal(size=(3, n)), rng.normal(size=n)
        targets = equalities @ rng.uniform(0.0, 1.0, size=n) if rng.random() < 0.8 else rng.normal(size=3) * 5.0
        ours = box_linear_program_range(objective.tolist(), equalities.tolist(), targets.tolist(), 1.0)
        ends = [linprog(sign * objective, A_eq=equalities, b_eq=targets, bounds=[(0.0, 1.0)] * n, method='highs')
                for sign in (1.0, -1.0)]
        if not ends[0].success:
            assert ours is None
            continue
        found += 1
        assert ours == pytest.approx((objective @ ends[0].x, objective @ ends[1].x), abs=1e-9)
    assert found > 150


def test_motor_lag_is_first_order_and_clamped():
    model = QuaternionModel(_torque_free(), ground=False)
    tau = FIREFLY.motor_time_constant
    state = model.initial_state()
    target = [300.0, 300.0, 300.0, 300.0, 2000.0, -50.0]
    state = _fly(model, state, target, 0.05)
    expected = 300.0 * (1.0 - math.exp(-0.05 / tau))
    assert state.rotor_speeds[0] == pytest.approx(expected, rel=1e-7)  # RK4's own error at dt/τ = 0.04
    assert state.rotor_speeds[4] == pytest.approx(FIREFLY.max_rotor_speed * (1.0 - math.exp(-0.05 / tau)), rel=1e-7)
    assert state.rotor_speeds[5] == 0.0
    ideal = QuaternionModel(VehicleParameters(motor_time_constant=0.0, gravity=0.0), ground=False)
    assert ideal.step(ideal.initial_state(), target, DT).rotor_speeds == (300.0,) * 4 + (FIREFLY.max_rotor_speed, 0.0)


def _signed_rates_after(command_scale):
    model = QuaternionModel()
    hover = FIREFLY.hover_rotor_speed
    start = model.initial_state(position=(0.0, 0.0, -10.0), rotor_speeds=[hover] * 6)
    command = [hover * s for s in command_scale]
    return _fly(model, start, command, 0.2).angular_velocity


def test_left_rotors_faster_roll_right():
    # Rotors 1-3 sit on the left (azimuth 30°, 90°, 150°, counter-clockwise from the nose).
    p, q, _ = _signed_rates_after([1.02, 1.02, 1.02, 1.0, 1.0, 1.0])
    assert p > 0.1  # FRD: positive roll puts the right arm down
    assert abs(q) < 1e-3 * abs(p)


def test_front_rotors_faster_pitch_up():
    p, q, _ = _signed_rates_after([1.02, 1.0, 1.0, 1.0, 1.0, 1.02])  # rotors 1 and 6 are the front pair
    assert q > 0.1 and abs(p) < 1e-3 * abs(q)


def test_counter_clockwise_rotors_faster_yaw_clockwise():
    # Odd rotors spin counter-clockwise seen from above; their drag turns the body clockwise,
    # which is positive yaw about z down (nose towards the east from north).
    _, _, r = _signed_rates_after([1.03, 1.0, 1.03, 1.0, 1.03, 1.0])
    assert r > 0.01
    _, _, r = _signed_rates_after([1.0, 1.03, 1.0, 1.03, 1.0, 1.03])
    assert r < -0.01


def test_gyroscopic_term_couples_roll_into_pitch():
    # Net rotor momentum along z_B turns a roll rate into a pitch acceleration: ω × h.
    params = VehicleParameters(gravity=0.0, rotor_inertia=1e-3, motor_time_constant=0.0)
    model = QuaternionModel(params, ground=False)
    speeds = [600.0, 0.0, 600.0, 0.0, 600.0, 0.0]  # only counter-clockwise rotors, h_z = -J_r Σω
    y = model.to_flat(model.initial_state(angular_velocity=(1.0, 0.0, 0.0), rotor_speeds=speeds))
    derivative = model.derivative(y, speeds)
    h_z = -1e-3 * 1800.0
    # I_yy q̇ = -(ω × h)_y = -(r h_x - p h_z) = p h_z; the rotor torques cancel by symmetry.
    assert derivative[11] == pytest.approx(h_z / params.inertia[1], rel=1e-9)


def test_adaptive_integration_agrees_with_rk4():
    model = QuaternionModel()
    hover = FIREFLY.hover_rotor_speed
    start = model.initial_state(position=(0.0, 0.0, -5.0), rotor_speeds=[hover] * 6)
    command = [hover * 1.01, hover, hover, hover, hover, hover * 1.01]
    rk4 = _fly(model, start, command, 1.0)
    adaptive = integrate_adaptive(model, start, command, np.linspace(0.0, 1.0, 11))
    assert adaptive.status == 0 and adaptive.rhs_evaluations > 0
    np.testing.assert_allclose(adaptive.states[-1].position, rk4.position, atol=1e-7)
    np.testing.assert_allclose(adaptive.states[-1].attitude, rk4.attitude, atol=1e-7)
    one_step = solve_ivp_step(model, start, command, DT, rtol=1e-10, atol=1e-12)
    rk4_step = model.step(start, command, DT)
    np.testing.assert_allclose(one_step.position, rk4_step.position, atol=1e-12)
    np.testing.assert_allclose(one_step.rotor_speeds, rk4_step.rotor_speeds, rtol=1e-9)


def test_adaptive_euler_run_stops_at_the_singularity_event():
    model = EulerModel(_torque_free(inertia=(0.05, 0.05, 0.05)), ground=False)
    state = model.initial_state(quaternion=LOOP_START, angular_velocity=LOOP_RATE)
    result = integrate_adaptive(model, state, [0.0] * 6, np.linspace(0.0, 2.0, 201), stop_at_singularity=True)
    assert result.status == 1
    assert LOOP_QUARTER_TURN - 0.01 < result.times[-1] < LOOP_QUARTER_TURN


def test_non_finite_state_is_refused():
    model = QuaternionModel()
    with pytest.raises(ValueError):
        model.initial_state(position=(0.0, math.nan, -1.0))
    state = model.initial_state(position=(0.0, 0.0, -1.0))
    with pytest.raises(ValueError):
        model.step(state, [0.0] * 5, DT)
    with pytest.raises(ValueError):
        model.step(state, [0.0] * 6, 0.0)
    huge = model.initial_state(position=(0.0, 0.0, -1.0), angular_velocity=(1e200, 1e200, 1e200))
    with pytest.raises(NonFiniteStateError):
        model.step(huge, [0.0] * 6, DT)


def test_make_model_names_the_representation():
    assert isinstance(make_model('euler'), EulerModel)
    with pytest.raises(ValueError, match='attitude_representation'):
        make_model('rodrigues')


def test_a_motor_step_yaws_the_body_by_the_reaction_of_its_acceleration():
    # At trimmed hover the drag torques cancel, so the yaw acceleration right after rotor 1
    # (counter-clockwise) is commanded up by Δ is all reaction: I_zz ṙ = J_r Δ / τ, clockwise
    # seen from above, which is +z in FRD.
    model = QuaternionModel()
    hover, delta = FIREFLY.hover_rotor_speed, 100.0
    y = model.to_flat(model.initial_state(position=(0.0, 0.0, -10.0), rotor_speeds=[hover] * 6))
    command = [hover + delta] + [hover] * 5
    r_dot = model.derivative(y, command)[model.state_size - 6 - 1]
    expected = FIREFLY.rotor_inertia * delta / FIREFLY.motor_time_constant / FIREFLY.inertia[2]
    assert r_dot == pytest.approx(expected, rel=1e-12)
    # A clockwise rotor spun up yaws the other way; spun down, each reverses.
    assert model.derivative(y, [hover, hover + delta, *[hover] * 4])[model.state_size - 7] == pytest.approx(-expected)


def test_ideal_motors_hand_the_body_the_jump_of_their_momentum():
    """With motor_time_constant 0 the reaction is an impulse: angular momentum about z_B changes by the
    jump of the rotors' momentum and then only by the drag torque, constant over the step."""
    params = VehicleParameters(motor_time_constant=0.0, gravity=0.0)
    model = QuaternionModel(params, ground=False)
    start = model.initial_state(rotor_speeds=[400.0] * 6)
    after = model.step(start, [500.0] + [400.0] * 5, DT)
    drag_torque = params.moment_constant * (params.rotor_thrust(500.0) - params.rotor_thrust(400.0))
    impulse = params.rotor_inertia * 100.0 + drag_torque * DT
    # Rotor 1's extra thrust also rolls and pitches the body; (Iyy - Ixx) p q adds ~1e-8 of r in the step.
    assert after.angular_velocity[2] == pytest.approx(impulse / params.inertia[2], rel=1e-7)
    momentum = [params.inertia[2] * s.angular_velocity[2] - params.rotor_inertia * sum(
        d * w for d, w in zip(params.rotor_directions, s.rotor_speeds)) for s in (start, after)]
    assert momentum[1] - momentum[0] == pytest.approx(drag_torque * DT, rel=1e-5)


def test_a_stopped_motor_spins_down_through_its_lag_whatever_is_commanded():
    params = VehicleParameters(gravity=0.0, rotor_failed=[False, False, True, False, False, False])
    model = QuaternionModel(params, ground=False)
    state = _fly(model, model.initial_state(rotor_speeds=[500.0] * 6), [800.0] * 6, 0.05)
    assert state.rotor_speeds[2] == pytest.approx(500.0 * math.exp(-0.05 / params.motor_time_constant), rel=1e-7)
    assert state.rotor_speeds[0] == pytest.approx(800.0 - 300.0 * math.exp(-0.05 / params.motor_time_constant),
                                                  rel=1e-7)
    assert params.fault_text() == 'rotor 3 stopped'


def test_a_weak_rotor_delivers_its_share_of_thrust_and_drag_torque():
    weak = VehicleParameters(rotor_efficiency=[1.0, 1.0, 1.0, 1.0, 0.6, 1.0])
    model, healthy = QuaternionModel(weak), QuaternionModel()
    speeds = [FIREFLY.hover_rotor_speed] * 6
    assert model.collective_thrust(speeds) == pytest.approx(healthy.collective_thrust(speeds) * (5.6 / 6), rel=1e-12)
    y = model.to_flat(model.initial_state(position=(0.0, 0.0, -10.0), rotor_speeds=speeds))
    r_dot = model.derivative(y, speeds)[model.state_size - 7]  # rotor 5 (counter-clockwise) drags 40 % less
    expected = -0.4 * FIREFLY.rotor_thrust(speeds[0]) * FIREFLY.moment_constant / FIREFLY.inertia[2]
    assert r_dot == pytest.approx(expected, rel=1e-12)
    assert weak.fault_text() == 'rotor 5 at 60 %'


@pytest.mark.parametrize('field, value, words', [
    ('rotor_failed', [True] * 5, 'one entry per rotor'),
    ('rotor_failed', [1, 0, 0, 0, 0, 0], 'true or false'),
    ('rotor_efficiency', [1.0] * 5 + [1.5], 'in [0, 1]'),
    ('rotor_efficiency', [1.0] * 5 + [math.nan], 'in [0, 1]'),
])
def test_faults_out_of_shape_are_refused_naming_the_field(field, value, words):
    with pytest.raises(ValueError, match=field) as refused:
        VehicleParameters(**{field: value})
    assert words in str(refused.value)


@pytest.mark.parametrize('representation', ['quaternion', 'euler'])
def test_step_clamps_one_tuple_once_and_reads_anything_else_again(representation, monkeypatch):
    """`step` keeps the clamped command of the tuple it was last given (a loop passes one): the same tuple is
    clamped once, and a list changed in place or another tuple is read again, as if nothing were kept."""
    model, fresh = make_model(representation), make_model(representation)
    n = model.rotor_count
    state = model.initial_state(position=(0.0, 0.0, -5.0), rotor_speeds=[400.0] * n)
    clamped = []
    original = model.clamp_command
    monkeypatch.setattr(model, 'clamp_command', lambda command: clamped.append(tuple(command)) or original(command))
    held = (450.0, 2000.0, -5.0, *[430.0] * (n - 3))  # beyond the limits both ways: clamping matters
    a = model.step(model.step(state, held, DT), held, DT)
    assert clamped == [held]
    assert a == fresh.step(fresh.step(state, list(held), DT), list(held), DT)
    changing = list(held)
    b = model.step(a, changing, DT)
    changing[0] = 0.0
    assert model.step(b, changing, DT) == fresh.step(fresh.step(a, list(held), DT), [0.0, *held[1:]], DT)
    other = (0.0, *held[1:])
    assert model.step(a, other, DT) == fresh.step(a, other, DT)
    assert clamped == [held, held, tuple(changing), other]
