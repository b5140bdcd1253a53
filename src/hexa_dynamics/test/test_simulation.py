"""The dynamics node's ROS-free core: sim clock, command checks, lockstep stamps, failsafe."""

import math
import threading
import time
from dataclasses import replace

import pytest

from hexa_common.core.parameter_spec import parameter_fields
from hexa_common.core.vehicle import VehicleParameters
from hexa_dynamics.physics.free_running import Pacer
from hexa_dynamics.physics.simulation import CommandRefusal, Simulator
from hexa_dynamics.physics.vehicle_setup import VehicleSetup
from hexa_dynamics.physics.world import World
from hexa_dynamics.physics.world_parameters import WorldParameters

HOVER = VehicleParameters().hover_rotor_speed
SETUP_FIELDS = {f.name for f in parameter_fields(VehicleSetup)}


def _split(overrides):
    """VehicleSetup and WorldParameters from one set of field overrides."""
    setup = {k: v for k, v in overrides.items() if k in SETUP_FIELDS}
    world = {k: v for k, v in overrides.items() if k not in SETUP_FIELDS}
    return VehicleSetup(**setup), WorldParameters(**world)


def _simulator(vehicle=None, **overrides):
    return Simulator(vehicle or VehicleParameters(), *_split(overrides))


def test_sim_time_is_exact_step_count():
    sim = _simulator(physics_rate=3000.0, publish_rate=250.0)
    # 1/3000 s is no whole number of nanoseconds, yet an hour of steps lands on the hour.
    assert sim.ns_at(3000 * 3600) == 3600 * 10**9
    assert sim.period_ns == 4_000_000
    sim.advance(12)
    assert sim.time_ns == 4_000_000


@pytest.mark.parametrize('speeds, rejection', [
    ([], CommandRefusal.WRONG_LENGTH), ([HOVER] * 5, CommandRefusal.WRONG_LENGTH),
    ([HOVER] * 7, CommandRefusal.WRONG_LENGTH),
    ([HOVER] * 100, CommandRefusal.WRONG_LENGTH), ([math.nan] + [HOVER] * 5, CommandRefusal.NON_FINITE),
    ([math.inf] * 6, CommandRefusal.NON_FINITE), ([-math.inf] * 6, CommandRefusal.NON_FINITE),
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
    assert verdict.rejection is CommandRefusal.UNKNOWN_NAME and 'propeller_6' in verdict.detail
    assert sim.submit(['rotor_1'] * 6, [1.0] * 6).rejection is CommandRefusal.UNKNOWN_NAME


def test_out_of_range_speeds_are_clamped_and_counted():
    sim = _simulator()
    verdict = sim.submit([], [-10.0, 2000.0, 100.0, 100.0, 100.0, 100.0])
    assert verdict.accepted and verdict.clamped
    assert sim.command[:2] == (0.0, VehicleParameters().max_rotor_speed)
    assert sim.counters['clamped_speeds'] == 1


def test_lockstep_takes_only_the_command_for_the_current_state():
    sim = _simulator(lockstep=True)
    assert sim.submit([], [HOVER] * 6, stamp_ns=4_000_000).rejection is CommandRefusal.FUTURE_STAMP
    assert sim.submit([], [HOVER] * 6, stamp_ns=0).accepted
    sim.advance(4)
    assert sim.submit([], [HOVER] * 6, stamp_ns=0).rejection is CommandRefusal.DUPLICATE_STAMP
    sim.advance(4)
    assert sim.submit([], [HOVER] * 6, stamp_ns=0).rejection is CommandRefusal.STALE_STAMP
    assert sim.submit([], [HOVER] * 6, stamp_ns=8_000_000).accepted


def test_lockstep_takes_one_answer_per_state_even_before_it_steps():
    sim = _simulator(lockstep=True, paused=True)
    assert sim.submit([], [HOVER] * 6, stamp_ns=0).accepted
    assert sim.answered
    second = sim.submit([], [HOVER * 1.1] * 6, stamp_ns=0)
    assert second.rejection is CommandRefusal.DUPLICATE_STAMP and sim.command == (HOVER,) * 6
    sim.reconfigure(sim.vehicle, sim.setup, WorldParameters(lockstep=True, paused=False))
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
    sim = _simulator(VehicleParameters(gravity=0.0, inertia=(0.05, 0.05, 0.05)), attitude_representation='euler',
                     initial_position=(0.0, 0.0, 10.0))
    sim.submit([], [HOVER * 1.2, HOVER, HOVER, HOVER, HOVER, HOVER * 1.2])  # front pair: pitch up, over the top
    sim.advance(5000)
    assert 'gimbal lock' in sim.halted_reason or '±90°' in sim.halted_reason
    assert sim.time_ns == 5 * 10**9 and all(math.isfinite(v) for v in sim.state.attitude)


def test_reconfigure_carries_the_state_into_the_other_model():
    sim = _simulator(initial_position=(1.0, 2.0, 3.0), initial_yaw=0.3)
    quaternion_pose = sim.model.euler(sim.state)
    sim.reconfigure(VehicleParameters(mass=1.6), VehicleSetup(attitude_representation='euler'), sim.world)
    assert sim.model.representation == 'euler' and sim.vehicle.mass == 1.6
    assert sim.state.attitude == pytest.approx(quaternion_pose, abs=1e-12)


@pytest.mark.parametrize('overrides, field', [
    ({'publish_rate': 300.0}, 'publish_rate'), ({'publish_rate': 2000.0}, 'publish_rate'),
    ({'physics_rate': 0.0}, 'physics_rate'), ({'real_time_factor': -1.0}, 'real_time_factor'),
    ({'command_timeout': -0.1}, 'command_timeout'), ({'frame_convention': 'nwu'}, 'frame_convention'),
    ({'attitude_representation': 'rodrigues'}, 'attitude_representation'),
    ({'initial_position': (0.0, 0.0)}, 'initial_position'), ({'initial_yaw': math.nan}, 'initial_yaw'),
    # Ranges come from the fields' descriptors, so the dataclass refuses what the node refuses.
    ({'physics_rate': 1e6}, 'physics_rate'), ({'real_time_factor': 5000.0}, 'real_time_factor'),
])
def test_invalid_simulation_parameters_name_the_field(overrides, field):
    with pytest.raises(ValueError, match=field):
        _split(overrides)


def _world(namespaces=('/a', '/b'), **overrides):
    setup, settings = _split(overrides)
    return World(settings, {ns: Simulator(VehicleParameters(), setup, settings) for ns in namespaces})


def test_world_steps_only_when_every_vehicle_and_every_recorder_is_in():
    world = _world(lockstep=True, lockstep_recorders=('/bench',))
    assert world.awaiting() == ['/a command', '/b command', '/bench recorded']
    assert world.vehicles['/a'].submit([], [HOVER] * 6, stamp_ns=0).accepted
    assert not world.ready_to_step and world.awaiting() == ['/b command', '/bench recorded']
    assert world.vehicles['/b'].submit([], [HOVER] * 6, stamp_ns=0).accepted
    world.acknowledge('/someone_else', 0)
    assert not world.ready_to_step and world.awaiting() == ['/bench recorded']
    world.acknowledge('/bench', 0)
    assert world.ready_to_step
    world.advance(4)
    assert {sim.time_ns for sim in world.vehicles.values()} == {4_000_000}
    assert world.awaiting() == ['/a command', '/b command', '/bench recorded']


def test_a_lagging_recorder_holds_the_world_only_past_its_lag_and_at_the_end():
    world = _world(lockstep=True, lockstep_recorders=('/bench',), lockstep_recorder_lag=2, end_time=0.016)

    def answered() -> World:
        for sim in world.vehicles.values():
            assert sim.submit([], [HOVER] * 6, stamp_ns=world.time_ns).accepted
        return world

    assert not answered().ready_to_step  # a recorder that said nothing may not have matched yet
    assert world.awaiting() == ['/bench recorded']
    world.acknowledge('/bench', 0)
    for t in (0, 4_000_000, 8_000_000):  # the bench, at 0, stays within two periods
        assert world.time_ns == t and world.ready_to_step
        world.advance(4)
        answered()
    assert world.time_ns == 12_000_000 and not world.ready_to_step  # three periods behind: held
    assert world.awaiting() == ['/bench recorded']
    world.acknowledge('/bench', 4_000_000)
    assert world.ready_to_step
    world.advance(4)
    answered()
    world.acknowledge('/bench', 12_000_000)
    assert world.finished and world.awaiting() == ['/bench recorded']  # at the end, every state is waited for
    world.acknowledge('/bench', 16_000_000)
    assert world.awaiting() == []


def test_no_publish_pushes_a_state_a_recorder_lacks_out_of_the_writers_history():
    """A recorder stopped with states unrecorded: the republishes that fill the history stop before they
    would push the oldest unrecorded state out; it comes back once the recorder says it holds it."""
    setup, settings = _split({'lockstep': True, 'lockstep_recorders': ('/bench',), 'lockstep_recorder_lag': 4})
    world = World(settings, {'/a': Simulator(VehicleParameters(), setup, settings)}, history_depth=10)
    sim = world.vehicles['/a']
    world.note_published()  # t = 0
    for _ in range(3):  # the bench has not spoken yet: copies of t = 0 replace each other freely
        assert world.may_publish
        world.note_published()
    world.acknowledge('/bench', 0)
    for _ in range(5):  # the bench stays at 0: the world goes on to 20 ms, four periods ahead of it
        assert sim.submit([], [HOVER] * 6, stamp_ns=world.time_ns).accepted and world.ready_to_step
        world.advance(4)
        world.note_published()
    assert sim.submit([], [HOVER] * 6, stamp_ns=world.time_ns).accepted and not world.ready_to_step  # the lag
    republished = 0
    while world.may_publish:  # the world waits for the bench, and republishes the state at 20 ms
        world.note_published()
        republished += 1
    # History [0, 0, 0, 0, 4, 8, 12, 16, 20]: one republish fills it, three drop spare copies of 0, one
    # drops the last 0 (the bench holds it); the next would drop 4 ms, which the bench lacks.
    assert republished == 5
    world.acknowledge('/bench', 4_000_000)
    assert world.may_publish and world.ready_to_step  # 4 ms is held now: it may go, and the bench is in its lag


@pytest.mark.parametrize('lag', [-1, 9, 2.5])
def test_the_recorder_lag_is_a_whole_number_of_periods_within_the_topics_depth(lag):
    with pytest.raises(ValueError, match='lockstep_recorder_lag'):
        WorldParameters(lockstep_recorder_lag=lag)


def test_the_recorder_lag_leaves_every_unrecorded_state_in_the_publishers_history():
    from hexa_common.ros.interface import STATE_QOS
    from hexa_dynamics.physics.world_parameters import MAX_RECORDER_LAG

    assert MAX_RECORDER_LAG + 1 < STATE_QOS.depth  # the lag's states, the current one and a republish


def test_world_holds_while_paused_and_at_its_end_time():
    world = _world(lockstep=True, paused=True, end_time=0.008)
    for sim in world.vehicles.values():
        sim.submit([], [HOVER] * 6, stamp_ns=0)
    assert not world.ready_to_step  # paused: the answers wait
    world.reconfigure(WorldParameters(lockstep=True, end_time=0.008))
    assert world.ready_to_step and world.steps_to_end(100) == 8
    world.advance(8)
    for sim in world.vehicles.values():
        sim.submit([], [HOVER] * 6, stamp_ns=8_000_000)
    assert world.finished and not world.ready_to_step and world.steps_to_end(100) == 0


def test_free_running_pacer_keeps_one_clock_and_stops_at_the_end():
    world = _world(real_time_factor=2.0, end_time=1.0)
    published = []
    pacer = Pacer(world, lambda: published.append(world.time_ns))
    pacer.tick(10.0)  # anchors the wall clock
    pacer.tick(10.0625)  # 1/16 s of wall time at x2: 125 steps, a state published every 4
    assert world.time_ns == 125_000_000 and len(published) == 31 and pacer.dropped_steps == 0
    for second in range(11, 20):  # far behind: each tick capped by the catch-up limit, then by end_time
        pacer.tick(float(second))
    assert world.finished and world.time_ns == 10**9
    assert {sim.time_ns for sim in world.vehicles.values()} == {10**9} and pacer.dropped_steps > 0


def test_the_pacer_thread_flies_to_the_end_and_stops_when_told():
    world = _world(real_time_factor=50.0, end_time=0.2)
    published = []
    stopping, lock = threading.Event(), threading.Lock()
    pacer = Pacer(world, lambda: published.append(world.time_ns))
    thread = threading.Thread(target=pacer.run, args=(stopping, lock), daemon=True)
    thread.start()
    deadline = time.monotonic() + 30.0
    while not world.finished and time.monotonic() < deadline:  # bounded poll: 4 ms of wall time at x50
        stopping.wait(0.01)
    stopping.set()
    thread.join(timeout=5.0)
    assert not thread.is_alive() and world.finished and world.time_ns == 200_000_000
    assert published[-1] == 200_000_000 and len(published) == 50  # one state per publish period, no repeat


def test_invalid_world_names_are_refused():
    for bad in (('hexa1',), ('/hexa1', '/hexa1'), ('/',)):
        with pytest.raises(ValueError, match='vehicles'):
            WorldParameters(vehicles=bad)
    with pytest.raises(ValueError, match='command_source'):
        VehicleSetup(command_source='hexa1')
    with pytest.raises(ValueError, match='end_time'):
        WorldParameters(end_time=-1.0)


def test_an_untyped_empty_list_from_a_parameters_file_means_none():
    assert WorldParameters(vehicles=None, lockstep_recorders=None).vehicles == ()


def test_a_motor_lag_shorter_than_the_step_is_refused_and_one_step_long_flies_stably():
    with pytest.raises(ValueError, match='motor_time_constant'):
        Simulator(VehicleParameters(motor_time_constant=1e-4), VehicleSetup(), WorldParameters())
    for tau in (0.0, 1e-3):  # ideal motors, and a lag of exactly one step
        sim = Simulator(VehicleParameters(motor_time_constant=tau), VehicleSetup(initial_position=(0.0, 0.0, 1.0)),
                        WorldParameters(lockstep=True))  # lockstep: no command-timeout failsafe
        sim.submit([], [HOVER] * 6, stamp_ns=0)
        sim.advance(1000)
        assert not sim.halted_reason and abs(sim.state.position[2] + 1.0) < 1e-6  # still hovering at 1 m (NED)


def test_a_state_that_leaves_the_physical_bounds_halts_the_vehicle_and_is_not_kept():
    sim = Simulator(VehicleParameters(), VehicleSetup(initial_position=(0.0, 0.0, 100.0)),
                    WorldParameters(lockstep=True))
    sim.state = replace(sim.state, velocity=(0.0, 0.0, 999.99))  # falling (NED z down), just inside 1000 m/s
    sim.submit([], [0.0] * 6, stamp_ns=0)  # motors off: gravity takes it past the bound within 2 ms
    sim.advance(50)
    assert sim.halted_reason.startswith('integration left the physical bounds'), sim.halted_reason
    assert sim.counters['model_halted'] == 1
    assert sim.state.velocity[2] <= 1e3  # the last state inside the bounds is what stays (and is published)


def test_free_running_applies_the_stamp_rules_and_zero_means_now():
    sim = Simulator(VehicleParameters(), VehicleSetup(initial_position=(0.0, 0.0, 1.0)), WorldParameters())
    sim.advance(40)  # t = 40 ms
    hover = [HOVER] * 6
    assert sim.submit([], hover, 0).accepted and sim.submit([], hover, 0).accepted  # 0: "now", every time
    assert sim.submit([], hover, 20_000_000).accepted
    verdicts = [sim.submit([], hover, stamp) for stamp in (60_000_000, 20_000_000, 12_000_000)]
    assert [v.rejection for v in verdicts] == [CommandRefusal.FUTURE_STAMP, CommandRefusal.DUPLICATE_STAMP,
                                               CommandRefusal.STALE_STAMP]
    assert sim.submit([], hover, 36_000_000).accepted  # newer, and not ahead of sim time
    assert (sim.counters['rejected_future_stamp'], sim.counters['duplicate_answer'],
            sim.counters['rejected_stale_stamp'], sim.counters['commands_accepted']) == (1, 1, 1, 4)
