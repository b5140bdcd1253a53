"""No command breaks the simulator for good: 10,000+ hostile commands (seeded), every one counted,
then valid commands fly a finite, hovering vehicle again. Hypothesis draws the shapes (and shrinks
a failure); a seeded storm of the same values gives the volume, at a fraction of the cost."""

import math
import random

from hypothesis import HealthCheck, given, seed, settings
from hypothesis import strategies as st

from hexa_common.core.vehicle import VehicleParameters
from hexa_dynamics.physics.simulation import CommandRefusal, Simulator
from hexa_dynamics.physics.vehicle_setup import VehicleSetup
from hexa_dynamics.physics.world_parameters import WorldParameters

VEHICLE = VehicleParameters()
HOVER = VEHICLE.hover_rotor_speed
EXAMPLES, COMMANDS = 80, 40  # drawn by hypothesis: 3,200 commands
STORMS, STORM_COMMANDS = 4, 2000  # drawn by random.Random: 8,000 more
HOSTILE_VALUES = [math.nan, math.inf, -math.inf, 1e308, -1e308, 5e-324, -0.0, 1e6, -838.0, 838.0, HOVER]
HOSTILE = st.sampled_from(HOSTILE_VALUES)
SPEED = st.one_of(HOSTILE, st.floats(0.0, 900.0), st.floats(allow_nan=True, allow_infinity=True))
NAMES = [*VEHICLE.rotor_names, 'rotor_7', 'rotor_1', '', 'x' * 200]
NAME = st.sampled_from(NAMES)
COMMAND = st.tuples(
    st.one_of(st.just([]), st.lists(NAME, min_size=0, max_size=8)),  # no names: positional
    st.lists(SPEED, min_size=0, max_size=9),
    st.one_of(st.none(), st.integers(0, 10**10), st.sampled_from([0, 4_000_000, 2**62])),  # stamps: any, 0, far
)
COUNTED = ('commands_accepted', *(rejection.value for rejection in CommandRefusal))


@seed(20261214)
@settings(max_examples=EXAMPLES, deadline=None, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.large_base_example, HealthCheck.data_too_large])
@given(st.lists(COMMAND, min_size=COMMANDS, max_size=COMMANDS), st.booleans())
def test_hostile_commands_are_each_counted_and_never_break_the_vehicle(commands, lockstep):
    _fly_through(commands, lockstep)


def _storm(chance, count):
    """count hostile commands drawn from the same values as the strategies above, by a seeded generator."""
    def speed():
        kind = chance.random()
        return chance.choice(HOSTILE_VALUES) if kind < 0.3 else chance.uniform(0.0, 900.0)

    commands = []
    for _ in range(count):
        size = VEHICLE.rotor_count if chance.random() < 0.6 else chance.randrange(10)
        names = [] if chance.random() < 0.5 else [chance.choice(NAMES) for _ in range(chance.randrange(9))]
        stamp = chance.choice([None, 0, 4_000_000, 2**62, chance.randrange(10**10)])
        commands.append((names, [speed() for _ in range(size)], stamp))
    return commands


def test_a_seeded_storm_of_hostile_commands_is_counted_and_never_breaks_the_vehicle():
    for storm in range(STORMS):
        chance = random.Random(20261218 + storm)  # a failure names its storm, and reproduces
        _fly_through(_storm(chance, STORM_COMMANDS), lockstep=bool(storm % 2))


def _fly_through(commands, lockstep):
    world = WorldParameters(lockstep=lockstep, command_timeout=0.0)
    sim = Simulator(VEHICLE, VehicleSetup(initial_position=(0.0, 0.0, 5.0)), world)
    for k, (names, speeds, stamp) in enumerate(commands):
        verdict = sim.submit(names, speeds, stamp)
        assert verdict.accepted or verdict.rejection is not None
        if k % 5 == 4:
            sim.advance(world.steps_per_publish)
        state = sim.state
        assert all(math.isfinite(v) for v in (*state.position, *state.velocity, *state.attitude,
                                               *state.angular_velocity, *state.rotor_speeds)), state
        assert all(0.0 <= w <= VEHICLE.max_rotor_speed for w in sim.command)
    assert sum(sim.counters[name] for name in COUNTED) == len(commands)  # every command, counted once
    # Valid commands again: the vehicle flies on (it may have fallen or climbed meanwhile).
    assert not sim.halted_reason, sim.halted_reason
    for _ in range(250):
        assert sim.submit([], [HOVER] * VEHICLE.rotor_count, sim.time_ns).accepted
        sim.advance(world.steps_per_publish)
    assert all(math.isfinite(v) for v in (*sim.state.position, *sim.state.velocity))
