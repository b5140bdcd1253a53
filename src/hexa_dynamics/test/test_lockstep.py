"""The lockstep rule on its own (who holds the loop, when to send a state again) and the world's one clock."""

import pytest

from hexa_common.core.vehicle import VehicleParameters
from hexa_dynamics.physics.lockstep import RecorderGate, Republish, recorder_floor_ns, republish
from hexa_dynamics.physics.simulation import Simulator
from hexa_dynamics.physics.vehicle_setup import VehicleSetup
from hexa_dynamics.physics.world import World
from hexa_dynamics.physics.world_parameters import WorldParameters

PERIOD = 4_000_000  # ns


def test_a_recorder_that_has_not_spoken_holds_the_loop_and_an_unknown_one_is_ignored():
    gate = RecorderGate(['/bench', '/other'])
    assert gate.behind(0) == ['/bench', '/other']
    gate.acknowledge('/bench', 0)
    gate.acknowledge('/stranger', 10 * PERIOD)
    assert gate.behind(0) == ['/other'] and '/stranger' not in gate.recorded_ns
    gate.acknowledge('/other', 2 * PERIOD)
    gate.acknowledge('/other', PERIOD)  # an older word changes nothing
    assert gate.recorded_ns == {'/bench': 0, '/other': 2 * PERIOD}
    assert gate.behind(PERIOD) == ['/bench']


@pytest.mark.parametrize('time_ns, lag, finished, floor', [
    (10 * PERIOD, 0, False, 10 * PERIOD),
    (10 * PERIOD, 3, False, 7 * PERIOD),
    (2 * PERIOD, 3, False, 0),  # never before t = 0
    (10 * PERIOD, 3, True, 10 * PERIOD),  # at the end, the last state itself
])
def test_the_recorder_floor_is_lag_periods_back_from_zero_to_the_end(time_ns, lag, finished, floor):
    assert recorder_floor_ns(time_ns, PERIOD, lag, finished) == floor


def test_a_full_history_keeps_the_oldest_state_a_recorder_lacks():
    gate = RecorderGate(['/bench'], history_depth=3)
    gate.acknowledge('/bench', 0)
    for stamp in (0, PERIOD, 2 * PERIOD):
        assert gate.may_publish
        gate.note_published(stamp)
    assert gate.may_publish  # full: one more drops 0 ms, which the bench holds
    gate.note_published(2 * PERIOD)  # a republish: the writers hold 4, 8, 8 ms
    assert not gate.may_publish  # one more would drop 4 ms, which the bench lacks
    gate.acknowledge('/bench', PERIOD)
    assert gate.may_publish
    gate.acknowledge('/bench', 0)  # an older word does not take it back
    assert gate.may_publish
    gate.note_published(2 * PERIOD)  # 8, 8, 8 ms: the oldest has copies left
    assert gate.may_publish


def test_a_recorder_that_never_spoke_does_not_hold_back_a_republish():
    gate = RecorderGate(['/bench'], history_depth=2)
    gate.note_published(0)
    gate.note_published(PERIOD)
    assert gate.may_publish  # it gets what comes after it matches


@pytest.mark.parametrize('waiting, may_publish, since, action', [
    (True, True, 0.04, Republish.NONE),  # not due: less than half a period since the last publish
    (True, True, 0.05, Republish.SEND),
    (False, True, 1.0, Republish.NONE),  # nothing awaited
    (True, False, 1.0, Republish.WITHHOLD),
])
def test_a_republish_goes_out_when_due_and_awaited_and_never_over_a_state_a_recorder_lacks(
        waiting, may_publish, since, action):
    assert republish(waiting, may_publish, since, 0.1) is action


def _setup():
    return VehicleSetup(initial_position=(0.0, 0.0, 2.0))


def test_the_world_holds_time_once_and_its_vehicles_read_it():
    settings = WorldParameters(lockstep=True)
    world = World(settings)
    first = world.add('/hexa1', VehicleParameters(), _setup())
    second = world.add('/hexa2', VehicleParameters(mass=1.6), _setup())
    assert first.clock is second.clock is world.clock
    for sim in (first, second):
        sim.submit([], [sim.vehicle.hover_rotor_speed] * 6, 0)
    world.advance(4)
    assert world.step_index == first.step_index == second.step_index == 4
    assert world.time_ns == first.time_ns == PERIOD
    changed = WorldParameters(lockstep=True, paused=True)
    world.reconfigure(changed)  # once, for every vehicle
    assert first.world is second.world is changed
    with pytest.raises(RuntimeError, match='advances with the world'):
        first.advance(4)  # one vehicle alone cannot move the world's clock
    with pytest.raises(ValueError, match='before it steps'):
        world.add('/late', VehicleParameters(), _setup())
    with pytest.raises(ValueError, match='new world settings from the world'):
        second.reconfigure(second.vehicle, second.setup, WorldParameters())


def test_simulators_made_alone_go_over_to_the_worlds_clock():
    settings = WorldParameters()
    alone = Simulator(VehicleParameters(), _setup(), settings)
    world = World(settings, {'/a': alone})
    assert alone.clock is world.clock
    stepped = Simulator(VehicleParameters(), _setup(), settings)
    stepped.advance(1)
    with pytest.raises(ValueError, match="at the world's step"):
        World(settings, {'/b': stepped})


def test_a_world_of_vehicles_steps_each_as_a_vehicle_alone_would():
    """Bit for bit: the world's clock changes who counts the steps, not what is integrated."""
    settings = WorldParameters()
    alone = Simulator(VehicleParameters(), _setup(), settings)
    world = World(settings)
    together = world.add('/a', VehicleParameters(), _setup())
    world.add('/b', VehicleParameters(mass=1.7), _setup())
    for sim in (alone, together):
        sim.submit([], [500.0] * 6, 0)
    for _ in range(50):
        alone.advance(4)
        world.advance(4)
    assert together.state == alone.state and together.time_ns == alone.time_ns
