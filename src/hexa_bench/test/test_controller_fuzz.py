"""No input breaks the controller for good: 10,000+ hostile messages (seeded), then a hover it recovers.

The messages go through what the node does with them: the conversions (frames, finiteness,
physical bounds) and the control loop (setpoint schedule, controller, rotor-failure detector).
NaN, infinities, ±1e308, denormals, zero and non-unit quaternions, unknown frames, stamps going
backwards or far ahead, motor_speed of the wrong length, names or stamps; a finite but absurd
state must be refused as NaN is. Hypothesis draws the shapes (and shrinks a failure); a seeded
storm of the same values gives the volume, at a fraction of the cost per message.
"""

import math
import random

from geometry_msgs.msg import PoseStamped
from hypothesis import HealthCheck, given, seed, settings
from hypothesis import strategies as st
from nav_msgs.msg import Odometry
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState

from hexa_bench.study.closed_loop import flight_state
from hexa_common.core.rotations import quaternion_angle_between
from hexa_common.core.vehicle import VehicleParameters
from hexa_common.ros.cdr.joint_state import SerializedJointState
from hexa_common.ros.cdr.stamped import serialized_odometry
from hexa_common.ros.conversions import time_from_ns
from hexa_control.control.controller import ControllerGains
from hexa_control.control.interfaces import Setpoint
from hexa_control.control.loop import ControlLoop
from hexa_control.node.conversions import (
    RefusedInputError,
    WorldFrames,
    flight_state_from_odometry,
    motor_speed_reading,
    setpoint_from_pose,
)
from hexa_dynamics.physics.compiled_model import CompiledQuaternionModel

VEHICLE = VehicleParameters()
EXAMPLES, MESSAGES = 100, 25  # drawn by hypothesis: 2,500 messages
STORMS, STORM_MESSAGES = 16, 500  # drawn by random.Random: 8,000 more
HOSTILE_VALUES = [math.nan, math.inf, -math.inf, 1e308, -1e308, 5e-324, -5e-324, 0.0, -0.0, 2e6, -3e5]
HOSTILE = st.sampled_from(HOSTILE_VALUES)
NUMBER = st.one_of(HOSTILE, st.floats(-20.0, 20.0), st.floats(allow_nan=True, allow_infinity=True))
UNIT = st.floats(-1.0, 1.0)
FRAMES = ['odom', 'odom_ned', '', 'map', 'hexa1/odom']
FRAME = st.sampled_from(FRAMES)
NAMES = [*VEHICLE.rotor_names, 'rotor_7', '', 'x' * 200]
STAMP = st.integers(0, 10**9)  # the first second of sim time, in any order, repeats included
PAST_THE_JUNK = 2 * 10**9  # ns: the recovery starts after every hostile stamp
MOTOR_LAYOUT = SerializedJointState(VEHICLE.rotor_names, VEHICLE.rotor_count, VEHICLE.rotor_count)


def _odometry(frame, stamp, numbers, orientation):
    msg = Odometry()
    msg.header.frame_id, msg.header.stamp = frame, time_from_ns(stamp)
    p, o, v, w = msg.pose.pose.position, msg.pose.pose.orientation, msg.twist.twist.linear, msg.twist.twist.angular
    p.x, p.y, p.z, v.x, v.y, v.z, w.x, w.y, w.z = numbers
    o.x, o.y, o.z, o.w = orientation
    return msg


def _setpoint(frame, stamp, position, orientation):
    msg = PoseStamped()
    msg.header.frame_id, msg.header.stamp = frame, time_from_ns(stamp)
    (p, o) = msg.pose.position, msg.pose.orientation
    p.x, p.y, p.z = position
    o.x, o.y, o.z, o.w = orientation
    return msg


def _motor_speed(stamp, names, speeds):
    msg = JointState(name=list(names), velocity=list(speeds))
    msg.header.stamp = time_from_ns(stamp)
    return msg


@st.composite
def odometry(draw):
    return _odometry(draw(FRAME), draw(STAMP), [draw(NUMBER) for _ in range(9)],
                     [draw(st.one_of(UNIT, NUMBER)) for _ in range(4)])  # zero, non-unit, NaN quaternions


@st.composite
def setpoint(draw):
    return _setpoint(draw(FRAME), draw(st.one_of(STAMP, st.integers(0, 2**62))),  # far ahead stays queued
                     [draw(NUMBER) for _ in range(3)], [draw(st.one_of(UNIT, NUMBER)) for _ in range(4)])


@st.composite
def motor_speed(draw):
    speeds = draw(st.lists(st.one_of(HOSTILE, st.floats(0.0, 900.0)), min_size=0, max_size=8))
    names = draw(st.one_of(st.just([]), st.just(list(VEHICLE.rotor_names)), st.lists(st.sampled_from(NAMES),
                                                                                     max_size=7)))
    return _motor_speed(draw(st.one_of(STAMP, st.integers(0, 2**62))), names, speeds)


def _command_is_sane(output):
    return all(math.isfinite(u) and 0.0 <= u <= VEHICLE.max_rotor_speed for u in output.rotor_speeds) \
        and all(math.isfinite(i) for i in output.integrators) and math.isfinite(output.thrust)


def _feed(loop, messages, mode):
    """Each message as the node takes it, from its bytes where the node reads bytes."""
    frames, convention = WorldFrames.with_prefix(''), None
    for msg in messages:
        try:
            if isinstance(msg, Odometry):
                odometry = serialized_odometry(serialize_message(msg))  # as the node reads it: from the bytes
                state, convention, stamp = flight_state_from_odometry(odometry, frames)
                output = loop.on_state(state, stamp)
                assert output is None or _command_is_sane(output), output
            elif isinstance(msg, JointState):
                loop.on_rotor_speeds(*motor_speed_reading(serialize_message(msg), MOTOR_LAYOUT, VEHICLE.rotor_names))
            else:
                target, stamp = setpoint_from_pose(msg, frames, convention, mode == 'attitude')
                loop.on_setpoint(target, stamp)
        except RefusedInputError:
            pass  # refused and (in the node) counted


def _recovers(loop, mode):
    """Valid input returns: a hover at 2 m, flown by the model (compiled: the same steps as the Python
    model), from a stamp past all the junk, with the true rotor speeds on motor_speed as the world sends
    them: a rotor the junk had the detector declare stopped is taken back."""
    model = CompiledQuaternionModel(VEHICLE)
    hover = [VEHICLE.hover_rotor_speed] * VEHICLE.rotor_count
    state = model.initial_state(position=(0.0, 0.0, -2.0), rotor_speeds=hover)
    target = Setpoint((0.0, 0.0, -2.0), attitude=(1.0, 0.0, 0.0, 0.0) if mode == 'attitude' else None)
    loop.on_setpoint(target, PAST_THE_JUNK)
    for period in range(500):  # 2 s at 250 Hz
        stamp = PAST_THE_JUNK + period * 4_000_000
        loop.on_rotor_speeds(state.rotor_speeds, stamp)
        output = loop.on_state(flight_state(model, state), stamp)
        assert output is not None and _command_is_sane(output), output
        state, taken, error = model.advance(state, output.rotor_speeds, 1e-3, 4)
        assert (taken, error) == (4, None), error
    # Recovered: level, not turning, at the altitude, and (tracking a position) not drifting away.
    tilt = quaternion_angle_between((1.0, 0.0, 0.0, 0.0), model.quaternion(state))
    assert abs(state.position[2] + 2.0) < 0.25 and abs(state.velocity[2]) < 0.5, state
    assert tilt < 0.1 and max(abs(w) for w in state.angular_velocity) < 0.5, state
    if mode == 'position':
        assert max(abs(v) for v in state.velocity[:2]) < 0.5, state


@seed(20261214)  # a failure reproduces as it is
@settings(max_examples=EXAMPLES, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.large_base_example, HealthCheck.data_too_large],
          database=None)
@given(st.lists(st.one_of(odometry(), setpoint(), motor_speed()), min_size=MESSAGES, max_size=MESSAGES),
       st.sampled_from(['position', 'attitude']))
def test_hostile_messages_never_break_the_loop_and_it_recovers(messages, mode):
    loop = ControlLoop(VEHICLE, ControllerGains(), mode)
    _feed(loop, messages, mode)
    _recovers(loop, mode)


def _storm(chance, count):
    """count hostile messages drawn from the same values as the strategies above, by a seeded generator."""
    def number():
        kind = chance.random()
        return chance.choice(HOSTILE_VALUES) if kind < 0.4 else chance.uniform(-20.0, 20.0)

    def stamp():
        return chance.randrange(10**9) if chance.random() < 0.9 else chance.randrange(2**62)

    messages = []
    for _ in range(count):
        kind = chance.random()
        if kind < 0.45:
            messages.append(_odometry(chance.choice(FRAMES), stamp(), [number() for _ in range(9)],
                                      [chance.uniform(-1.0, 1.0) if chance.random() < 0.5 else number()
                                       for _ in range(4)]))
        elif kind < 0.7:
            messages.append(_setpoint(chance.choice(FRAMES), stamp(), [number() for _ in range(3)],
                                      [chance.uniform(-1.0, 1.0) if chance.random() < 0.5 else number()
                                       for _ in range(4)]))
        else:
            size = VEHICLE.rotor_count if chance.random() < 0.7 else chance.randrange(9)
            names = list(VEHICLE.rotor_names) if chance.random() < 0.5 else [chance.choice(NAMES) for _ in range(size)]
            speeds = [chance.uniform(0.0, 900.0) if chance.random() < 0.7 else number() for _ in range(size)]
            messages.append(_motor_speed(stamp(), names if chance.random() < 0.8 else [], speeds))
    return messages


def test_a_seeded_storm_of_hostile_messages_never_breaks_the_loop_and_it_recovers():
    for storm in range(STORMS):
        chance = random.Random(20261218 + storm)  # a failure names its storm, and reproduces
        mode = 'attitude' if storm % 2 else 'position'
        loop = ControlLoop(VEHICLE, ControllerGains(), mode)
        _feed(loop, _storm(chance, STORM_MESSAGES), mode)
        _recovers(loop, mode)
