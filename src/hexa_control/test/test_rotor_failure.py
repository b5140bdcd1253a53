"""A rotor stops mid-hover and the controller, not told, finds it and flies on (pure closed loop).

Hover at 2 m; rotor k stops at t = 5 s in the dynamics only; the controller sees the measured
rotor speeds, as the node does from motor_speed. Firefly (PNPNPN) for every rotor: it gives up
yaw and keeps altitude and position; PPNNPN for every rotor the analysis calls survivable:
the same, and it keeps its heading too.
"""

import dataclasses
import math

import numpy as np
import pytest

from hexa_control.control.allocation import ControlAllocator
from hexa_control.control.controller import ControllerGains
from hexa_control.control.fault_detection import FailureDetection, RotorFailureDetector
from hexa_control.control.interfaces import FlightState, Setpoint
from hexa_control.control.loop import ControlLoop
from hexa_dynamics.physics.model import QuaternionModel
from hexa_dynamics.physics.params import VehicleParameters, allocation_matrix
from hexa_dynamics.physics.rotations import heading

FIREFLY = VehicleParameters()
PPNNPN = dataclasses.replace(FIREFLY, rotor_directions=(1, 1, -1, -1, 1, -1))
FAIL_AT, END, PERIOD_NS = 5.0, 15.0, 4_000_000


def _fly_with_a_stop(vehicle, rotor):
    healthy = QuaternionModel(vehicle)
    broken = QuaternionModel(dataclasses.replace(vehicle, rotor_failed=[i == rotor for i in range(6)]))
    loop = ControlLoop(vehicle, ControllerGains(), 'position')
    loop.on_setpoint(Setpoint((0.0, 0.0, -2.0)), 0)
    state = healthy.initial_state(position=(0.0, 0.0, -2.0), rotor_speeds=[vehicle.hover_rotor_speed] * 6)
    log = []
    for period in range(round(END / 0.004) + 1):
        stamp = period * PERIOD_NS
        t = stamp * 1e-9
        model = broken if t >= FAIL_AT else healthy
        loop.on_rotor_speeds(state.rotor_speeds, stamp)
        output = loop.on_state(FlightState(state.position, state.velocity, model.quaternion(state),
                                           state.angular_velocity), stamp)
        log.append((t, state))
        for _ in range(4):
            state = model.step(state, output.rotor_speeds, 1e-3)
    return log, loop.detector.detected


def _judge(log, detected, rotor):
    after = [(t, s) for t, s in log if t >= FAIL_AT]
    altitude_error = max(abs(-s.position[2] - 2.0) for t, s in after if t >= FAIL_AT + 3.0)
    horizontal = max(math.hypot(s.position[0], s.position[1]) for _t, s in after)
    yaw_rates = [s.angular_velocity[2] for _t, s in after]
    headings = [math.degrees(heading(QuaternionModel().quaternion(s))) for _t, s in after]
    latency = detected[rotor].detected_ns * 1e-9 - FAIL_AT
    drop = max(2.0 + s.position[2] for _t, s in after)
    print(f'rotor {rotor + 1}: detected after {latency:.3f} s, altitude loss {drop:.3f} m, altitude error '
          f'{altitude_error:.3f} m from 3 s on, horizontal {horizontal:.3f} m, mean yaw rate '
          f'{np.mean(yaw_rates):+.3f} rad/s, largest heading {max(map(abs, headings)):.1f} deg')
    assert list(detected) == [rotor] and 0.0 < latency < 0.5
    assert not any(s.on_ground for _t, s in after)
    assert altitude_error < 0.1 and horizontal < 0.3
    return headings


@pytest.mark.parametrize('rotor', range(6))
def test_the_firefly_finds_any_stopped_rotor_and_holds_altitude_and_position(rotor):
    log, detected = _fly_with_a_stop(FIREFLY, rotor)
    _judge(log, detected, rotor)


@pytest.mark.parametrize('rotor', [0, 1, 2, 3])  # the stops the attainable-set analysis calls survivable
def test_ppnnpn_survives_the_stops_the_analysis_allows_and_keeps_its_heading(rotor):
    log, detected = _fly_with_a_stop(PPNNPN, rotor)
    headings = _judge(log, detected, rotor)
    assert max(map(abs, headings)) < 10.0


@pytest.mark.parametrize('rotor', [4, 5])  # the analysis: ACAI < 0 and T/W 0.816 at zero torque
def test_ppnnpn_cannot_hold_the_hover_after_the_stops_the_analysis_rules_out(rotor):
    log, detected = _fly_with_a_stop(PPNNPN, rotor)
    after = [s for t, s in log if t >= FAIL_AT]
    lowest = min(-s.position[2] for s in after)
    print(f'rotor {rotor + 1}: lowest altitude {lowest:.3f} m, on the ground: {any(s.on_ground for s in after)}')
    assert list(detected) == [rotor] and any(s.on_ground for s in after)  # it comes down


def test_a_healthy_motor_stepping_up_is_not_taken_for_a_stopped_one():
    detector = RotorFailureDetector(FailureDetection(), 6)
    tau = FIREFLY.motor_time_constant
    for k in range(100):  # a 0 -> 800 rad/s step, followed through the lag, 4 ms at a time
        speed = 800.0 * (1.0 - math.exp(-k * 0.004 / tau))
        assert detector.update([800.0] * 6, [speed] * 6, k * PERIOD_NS) == []
    stuck = [found.rotor for k in range(100, 140) for found in detector.update([800.0] * 6, [800.0] * 5 + [0.0],
                                                                                 k * PERIOD_NS)]
    assert stuck == [5] and detector.detected[5].detected_ns - detector.detected[5].suspect_since_ns == 100_000_000


def test_the_fault_mix_keeps_thrust_roll_and_pitch_without_the_stopped_rotor():
    allocation = allocation_matrix(FIREFLY) / FIREFLY.thrust_coefficient
    for rotor in range(6):
        mix = ControlAllocator(FIREFLY, failed=[rotor]).allocate(FIREFLY.weight, 0.05, -0.03, 0.0)
        wrench = allocation @ np.array(mix.rotor_thrusts)
        assert mix.rotor_thrusts[rotor] == 0.0 and min(mix.rotor_thrusts) >= 0.0
        assert wrench[:3] == pytest.approx([FIREFLY.weight, 0.05, -0.03], abs=1e-6)  # yaw weighs 1e-3 of them
