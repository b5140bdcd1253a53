"""No input breaks the controller for good: 10,000+ hostile messages (seeded), then a hover it recovers.

The messages go through what the node does with them: the conversions (frames, finiteness,
physical bounds) and the control loop (setpoint schedule, controller). NaN, infinities,
±1e308, denormals, zero and non-unit quaternions, unknown frames, stamps going backwards or
far ahead; a finite but absurd state must be refused as NaN is.
"""

import math

from geometry_msgs.msg import PoseStamped
from hypothesis import HealthCheck, given, seed, settings
from hypothesis import strategies as st
from nav_msgs.msg import Odometry
from rclpy.serialization import serialize_message

from hexa_control.control.closed_loop import flight_state
from hexa_control.control.controller import ControllerGains
from hexa_control.control.interfaces import Setpoint
from hexa_control.control.loop import ControlLoop
from hexa_control.node.conversions import RefusedInputError, WorldFrames, flight_state_from_odometry, setpoint_from_pose
from hexa_dynamics.physics.compiled_model import CompiledQuaternionModel
from hexa_dynamics.physics.params import VehicleParameters
from hexa_dynamics.physics.rotations import quaternion_angle_between
from hexa_dynamics.ros.conversions import serialized_odometry, time_from_ns

VEHICLE = VehicleParameters()
EXAMPLES, MESSAGES = 400, 25  # 10,000 messages in all
HOSTILE = st.sampled_from([math.nan, math.inf, -math.inf, 1e308, -1e308, 5e-324, -5e-324, 0.0, -0.0, 2e6, -3e5])
NUMBER = st.one_of(HOSTILE, st.floats(-20.0, 20.0), st.floats(allow_nan=True, allow_infinity=True))
UNIT = st.floats(-1.0, 1.0)
FRAME = st.sampled_from(['odom', 'odom_ned', '', 'map', 'hexa1/odom'])
STAMP = st.integers(0, 10**9)  # the first second of sim time, in any order, repeats included
PAST_THE_JUNK = 2 * 10**9  # ns: the recovery starts after every hostile stamp


@st.composite
def odometry(draw):
    msg = Odometry()
    msg.header.frame_id = draw(FRAME)
    msg.header.stamp = time_from_ns(draw(STAMP))
    p, o, v, w = msg.pose.pose.position, msg.pose.pose.orientation, msg.twist.twist.linear, msg.twist.twist.angular
    p.x, p.y, p.z, v.x, v.y, v.z, w.x, w.y, w.z = (draw(NUMBER) for _ in range(9))
    o.x, o.y, o.z, o.w = (draw(st.one_of(UNIT, NUMBER)) for _ in range(4))  # zero, non-unit, NaN quaternions
    return msg


@st.composite
def setpoint(draw):
    msg = PoseStamped()
    msg.header.frame_id = draw(FRAME)
    msg.header.stamp = time_from_ns(draw(st.one_of(STAMP, st.integers(0, 2**62))))  # far ahead stays queued
    p, o = msg.pose.position, msg.pose.orientation
    p.x, p.y, p.z = (draw(NUMBER) for _ in range(3))
    o.x, o.y, o.z, o.w = (draw(st.one_of(UNIT, NUMBER)) for _ in range(4))
    return msg


def _command_is_sane(output):
    return all(math.isfinite(u) and 0.0 <= u <= VEHICLE.max_rotor_speed for u in output.rotor_speeds) \
        and all(math.isfinite(i) for i in output.integrators) and math.isfinite(output.thrust)


@seed(20261214)  # a failure reproduces as it is
@settings(max_examples=EXAMPLES, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.large_base_example, HealthCheck.data_too_large],
          database=None)
@given(st.lists(st.one_of(odometry(), setpoint()), min_size=MESSAGES, max_size=MESSAGES),
       st.sampled_from(['position', 'attitude']))
def test_hostile_messages_never_break_the_loop_and_it_recovers(messages, mode):
    loop = ControlLoop(VEHICLE, ControllerGains(), mode)
    frames, convention = WorldFrames.with_prefix(''), None
    for msg in messages:
        try:
            if isinstance(msg, Odometry):
                odometry = serialized_odometry(serialize_message(msg))  # as the node reads it: from the bytes
                state, convention, stamp = flight_state_from_odometry(odometry, frames)
                output = loop.on_state(state, stamp)
                assert output is None or _command_is_sane(output), output
            else:
                target, stamp = setpoint_from_pose(msg, frames, convention, mode == 'attitude')
                loop.on_setpoint(target, stamp)
        except RefusedInputError:
            pass  # refused and (in the node) counted
    # Valid input returns: a hover at 2 m, flown by the model (compiled: the same steps as the Python
    # model, 400 recoveries in seconds), from a stamp past all the junk.
    model = CompiledQuaternionModel(VEHICLE)
    hover = [VEHICLE.hover_rotor_speed] * VEHICLE.rotor_count
    state = model.initial_state(position=(0.0, 0.0, -2.0), rotor_speeds=hover)
    target = Setpoint((0.0, 0.0, -2.0), attitude=(1.0, 0.0, 0.0, 0.0) if mode == 'attitude' else None)
    loop.on_setpoint(target, PAST_THE_JUNK)
    for period in range(500):  # 2 s at 250 Hz
        output = loop.on_state(flight_state(model, state), PAST_THE_JUNK + period * 4_000_000)
        assert output is not None and _command_is_sane(output), output
        state, taken, error = model.advance(state, output.rotor_speeds, 1e-3, 4)
        assert (taken, error) == (4, None), error
    # Recovered: level, not turning, at the altitude, and (tracking a position) not drifting away.
    tilt = quaternion_angle_between((1.0, 0.0, 0.0, 0.0), model.quaternion(state))
    assert abs(state.position[2] + 2.0) < 0.25 and abs(state.velocity[2]) < 0.5, state
    assert tilt < 0.1 and max(abs(w) for w in state.angular_velocity) < 0.5, state
    if mode == 'position':
        assert max(abs(v) for v in state.velocity[:2]) < 0.5, state
