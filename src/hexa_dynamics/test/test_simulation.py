"""The dynamics node's ROS-free core: sim clock, command checks, lockstep stamps, failsafe."""

import math

import pytest

from hexa_dynamics.params import VehicleParameters
from hexa_dynamics.simulation import Rejection, SimulationParameters, Simulator

HOVER = VehicleParameters().hover_rotor_speed


def _simulator(**overrides):
    return Simulator(VehicleParameters(), SimulationParameters(**overrides))


def test_sim_time_is_exact_step_count():
    sim = _simulator(physics_rate=3000.0, publish_rate=250.0)
    # 1/3000 s is no whole number of nanoseconds, yet an hour of steps lands on the hour.
    assert sim.ns_at(3000 * 3600) == 3600 * 10**9
    assert sim.period_ns == 4_000_000
    sim.advance(12)
    assert sim.time_ns == 4_000_000


@pytest.mark.parametrize('speeds, rejection', [
    ([], Rejection.WRONG_LENGTH), ([HOVER] * 5, Rejection.WRONG_LENGTH), ([HOVER] * 7, Rejection.WRONG_LENGTH),
    ([HOVER] * 100, Rejection.WRONG_LENGTH), ([math.nan] + [HOVER] * 5, Rejection.NON_FINITE),
    ([math.inf] * 6, Rejection.NON_FINITE), ([-math.inf] * 6, Rejection.NON_FINITE),
])
def test_bad_commands_are_rejected_and_counted(speeds, rejection):
    sim = _simulator()
    sim.submit([], [300.0] * 6)
    verdict = sim.submit([], speeds)
    assert not verdict.accepted and verdict.rejection is rejection
    assert sim.counters[rejection.value] == 1
    assert sim.command == (300.0,) * 6  # the last valid command stands


def test_named_commands_are_reordered_and_unknown_names_rejected():
    sim = _simulator()
    names = [f'rotor_{i}' for i in (6, 5, 4, 3, 2, 1)]
    assert sim.submit(names, [600.0, 500.0, 400.0, 300.0, 200.0, 100.0]).accepted
    assert sim.command == (100.0, 200.0, 300.0, 400.0, 500.0, 600.0)
    verdict = sim.submit(['rotor_1', 'rotor_2', 'rotor_3', 'rotor_4', 'rotor_5', 'propeller_6'], [1.0] * 6)
    assert verdict.rejection is Rejection.UNKNOWN_NAME and 'propeller_6' in verdict.detail
    assert sim.submit(['rotor_1'] * 6, [1.0] * 6).rejection is Rejection.UNKNOWN_NAME


def test_out_of_range_speeds_are_clamped_and_counted():
    sim = _simulator()
    verdict = sim.submit([], [-10.0, 2000.0, 100.0, 100.0, 100.0, 100.0])
    assert verdict.accepted and verdict.clamped
    assert sim.command[:2] == (0.0, VehicleParameters().max_rotor_speed)
    assert sim.counters['clamped_speeds'] == 1


def test_lockstep_takes_only_the_command_for_the_current_state():
    sim = _simulator(lockstep=True)
    assert sim.submit([], [HOVER] * 6, stamp_ns=4_000_000).rejection is Rejection.FUTURE_STAMP
    assert sim.submit([], [HOVER] * 6, stamp_ns=0).accepted
    sim.advance(4)
    assert sim.submit([], [HOVER] * 6, stamp_ns=0).rejection is Rejection.DUPLICATE_STAMP
    sim.advance(4)
    assert sim.submit([], [HOVER] * 6, stamp_ns=0).rejection is Rejection.STALE_STAMP
    assert sim.submit([], [HOVER] * 6, stamp_ns=8_000_000).accepted


def test_lockstep_takes_one_answer_per_state_even_before_it_steps():
    sim = _simulator(lockstep=True, paused=True)
    assert sim.submit([], [HOVER] * 6, stamp_ns=0).accepted
    assert sim.answered and not sim.ready_to_step  # paused: the answer waits
    second = sim.submit([], [HOVER * 1.1] * 6, stamp_ns=0)
    assert second.rejection is Rejection.DUPLICATE_STAMP and sim.command == (HOVER,) * 6
    sim.reconfigure(sim.vehicle, SimulationParameters(lockstep=True, paused=False))
    assert sim.ready_to_step
    sim.advance(4)
    assert not sim.answered and sim.time_ns == 4_000_000


def test_failsafe_spins_down_after_timeout_and_recovers():
    sim = _simulator(command_timeout=0.5)
    assert sim.failsafe_active  # nothing commanded yet
    sim.submit([], [300.0] * 6)
    sim.advance(499)
    assert not sim.failsafe_active
    sim.advance(1)
    assert sim.failsafe_active and sim.counters['failsafe_events'] == 1
    sim.advance(1000)
    assert max(sim.state.rotor_speeds) < 1e-6
    sim.submit([], [300.0] * 6)
    sim.advance(200)
    assert not sim.failsafe_active and min(sim.state.rotor_speeds) > 299.0


def test_airborne_start_is_trimmed_and_ground_start_is_idle():
    assert _simulator(initial_position=(0.0, 0.0, 2.0)).state.rotor_speeds == (HOVER,) * 6
    ground = _simulator()
    assert ground.state.on_ground and ground.state.rotor_speeds == (0.0,) * 6


def test_gimbal_lock_halts_the_euler_model_without_crashing():
    sim = Simulator(
        VehicleParameters(gravity=0.0, inertia=(0.05, 0.05, 0.05)),
        SimulationParameters(attitude_representation='euler', initial_position=(0.0, 0.0, 10.0)),
    )
    sim.submit([], [HOVER * 1.2, HOVER, HOVER, HOVER, HOVER, HOVER * 1.2])  # front pair: pitch up, over the top
    sim.advance(5000)
    assert 'gimbal lock' in sim.halted_reason or '±90°' in sim.halted_reason
    assert sim.time_ns == 5 * 10**9 and all(math.isfinite(v) for v in sim.state.attitude)


def test_reconfigure_carries_the_state_into_the_other_model():
    sim = _simulator(initial_position=(1.0, 2.0, 3.0), initial_yaw=0.3)
    quaternion_pose = sim.model.euler(sim.state)
    sim.reconfigure(VehicleParameters(mass=1.6), SimulationParameters(attitude_representation='euler'))
    assert sim.model.representation == 'euler' and sim.vehicle.mass == 1.6
    assert sim.state.attitude == pytest.approx(quaternion_pose, abs=1e-12)


@pytest.mark.parametrize('overrides, field', [
    ({'publish_rate': 300.0}, 'publish_rate'), ({'publish_rate': 2000.0}, 'publish_rate'),
    ({'physics_rate': 0.0}, 'physics_rate'), ({'real_time_factor': -1.0}, 'real_time_factor'),
    ({'command_timeout': -0.1}, 'command_timeout'), ({'frame_convention': 'nwu'}, 'frame_convention'),
    ({'attitude_representation': 'rodrigues'}, 'attitude_representation'),
    ({'initial_position': (0.0, 0.0)}, 'initial_position'), ({'initial_yaw': math.nan}, 'initial_yaw'),
    ({'lockstep_busy_wait': -0.001}, 'lockstep_busy_wait'), ({'lockstep_busy_wait': 0.5}, 'lockstep_busy_wait'),
])
def test_invalid_simulation_parameters_name_the_field(overrides, field):
    with pytest.raises(ValueError, match=field):
        SimulationParameters(**overrides)
