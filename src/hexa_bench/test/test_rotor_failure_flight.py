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

from hexa_common.core.rotations import heading
from hexa_common.core.vehicle import VehicleParameters
from hexa_control.control.allocation import ControlAllocator
from hexa_control.control.controller import ControllerGains
from hexa_control.control.fault_detection import FailureDetection, RotorFailureDetector
from hexa_control.control.interfaces import FlightState, Setpoint
from hexa_control.control.loop import ControlLoop
from hexa_dynamics.physics.compiled_model import CompiledQuaternionModel
from hexa_dynamics.physics.model import QuaternionModel

FIREFLY = VehicleParameters()
PPNNPN = dataclasses.replace(FIREFLY, rotor_directions=(1, 1, -1, -1, 1, -1))
FAIL_AT, END, PERIOD_NS = 5.0, 15.0, 4_000_000


def _hover_through_a_fault(vehicle, faulty, tell=False):
    """Hover at 2 m; from t = 5 s the dynamics fly `faulty` (the vehicle with a fault); the
    controller, which flies `vehicle`, is told then (given `faulty`, as the node's parameters
    would) if `tell`, else left to find out. The run as (t, state, commanded speeds), and the loop."""
    # The compiled models: the Python models' steps (test_compiled), a dozen flights in seconds.
    healthy, broken = CompiledQuaternionModel(vehicle), CompiledQuaternionModel(faulty)
    loop = ControlLoop(vehicle, ControllerGains(), 'position')
    loop.on_setpoint(Setpoint((0.0, 0.0, -2.0)), 0)
    state = healthy.initial_state(position=(0.0, 0.0, -2.0), rotor_speeds=[vehicle.hover_rotor_speed] * 6)
    log = []
    for period in range(round(END / 0.004) + 1):
        stamp = period * PERIOD_NS
        t = stamp * 1e-9
        if tell and stamp == FAIL_AT * 1e9:
            loop.configure(faulty, ControllerGains(), 'position')
        model = broken if t >= FAIL_AT else healthy
        loop.on_rotor_speeds(state.rotor_speeds, stamp)
        output = loop.on_state(FlightState(state.position, state.velocity, model.quaternion(state),
                                           state.angular_velocity), stamp)
        log.append((t, state, output.rotor_speeds))
        state, taken, error = model.advance(state, output.rotor_speeds, 1e-3, 4)
        assert (taken, error) == (4, None), error
    return log, loop


def _fly_with_a_stop(vehicle, rotor):
    stopped = dataclasses.replace(vehicle, rotor_failed=[i == rotor for i in range(6)])
    log, loop = _hover_through_a_fault(vehicle, stopped)
    return [(t, s) for t, s, _c in log], loop.detector.detected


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
    # A steady mix once the vehicle has settled: before the even-share pull the Firefly's rotors
    # swung 60 rad/s from one period to the next, 230 rad/s peak to peak.
    speeds = np.array([s.rotor_speeds for t, s in after if t >= FAIL_AT + 3.0])
    assert np.abs(np.diff(speeds, axis=0)).max() < 5.0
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


@pytest.mark.parametrize('rotor', [4, 5])  # the analysis: ACAI < 0, no zero torque at hover
def test_ppnnpn_cannot_stop_turning_after_the_stops_the_analysis_rules_out(rotor):
    """No mix of the five rotors left gives zero yaw torque at level hover. With yaw given up the
    vehicle keeps its altitude and turns ever faster, at the yaw acceleration that the least
    attainable yaw torque sets (the model has no aerodynamic yaw damping to end that)."""
    allocator = ControlAllocator(PPNNPN, [rotor])
    least, most = allocator.yaw_torque_range()
    assert least * most > 0.0 and not allocator.holds_yaw  # zero yaw torque is out of reach
    predicted = min(least, most, key=abs) / PPNNPN.inertia[2]  # rad/s^2
    log, detected = _fly_with_a_stop(PPNNPN, rotor)
    late = [(t, s) for t, s in log if t >= FAIL_AT + 2.0]
    measured = np.polyfit([t for t, _s in late], [s.angular_velocity[2] for _t, s in late], 1)[0]
    altitude_error = max(abs(-s.position[2] - 2.0) for _t, s in late)
    print(f'rotor {rotor + 1}: yaw acceleration {measured:+.3f} rad/s^2 (the analysis: {predicted:+.3f}), '
          f'yaw rate at the end {log[-1][1].angular_velocity[2]:+.2f} rad/s, altitude error {altitude_error:.3f} m')
    assert list(detected) == [rotor]
    assert measured == pytest.approx(predicted, rel=0.02) and abs(predicted) > 0.1
    assert altitude_error < 0.1


def _hover_through_a_weak_rotor(efficiency, told):
    """Rotor 1 delivers `efficiency` of its thrust and torque from t = 5 s; the controller is
    told then or not at all. The run after the fault, as (state, commanded speeds)."""
    weak = dataclasses.replace(FIREFLY, rotor_efficiency=[efficiency] + [1.0] * 5)
    log, loop = _hover_through_a_fault(FIREFLY, weak, tell=told)
    assert loop.detector.detected == {}  # a weak rotor still turns: it is not taken for a stopped one
    return [(s, c) for t, s, c in log if t >= FAIL_AT]


def test_a_controller_told_of_a_weak_rotor_mixes_around_it():
    told = _hover_through_a_weak_rotor(0.2, told=True)
    drop = max(2.0 + s.position[2] for s, _c in told)
    horizontal = max(math.hypot(s.position[0], s.position[1]) for s, _c in told)
    turned = max(abs(math.degrees(heading(QuaternionModel().quaternion(s)))) for s, _c in told)
    commands = np.mean([c for _s, c in told[-1000:]], axis=0)
    untold_drop = max(2.0 + s.position[2] for s, _c in _hover_through_a_weak_rotor(0.2, told=False))
    print(f'rotor 1 at 20 %: told, altitude loss {drop:.3f} m, horizontal {horizontal:.3f} m, heading {turned:.2f} '
          f'deg, commands {np.round(commands).tolist()} rad/s; not told, altitude loss {untold_drop:.3f} m')
    assert drop < 0.02 and horizontal < 0.02 and turned < 1.0
    assert commands[0] == max(commands)  # the weak rotor is driven hardest, to make up for it
    assert untold_drop > 5.0 * drop  # being told is what holds it


def test_a_healthy_motor_stepping_up_is_not_taken_for_a_stopped_one():
    detector = RotorFailureDetector(FailureDetection(), 6)
    tau = FIREFLY.motor_time_constant
    for k in range(100):  # a 0 -> 800 rad/s step, followed through the lag, 4 ms at a time
        speed = 800.0 * (1.0 - math.exp(-k * 0.004 / tau))
        assert detector.update([800.0] * 6, [speed] * 6, k * PERIOD_NS).found == ()
    stuck = [found.rotor for k in range(100, 140) for found in detector.update([800.0] * 6, [800.0] * 5 + [0.0],
                                                                                 k * PERIOD_NS).found]
    assert stuck == [5] and detector.detected[5].detected_ns - detector.detected[5].suspect_since_ns == 100_000_000


LOW_ROTOR_1, TURNING = [0.0] + [500.0] * 5, [500.0] * 6


def test_a_declared_rotor_is_probed_and_taken_back_when_it_turns_again():
    """A motor that restarts: the probe command shows it, and after the recovery time it is mixed in again."""
    loop = ControlLoop(FIREFLY, ControllerGains(), 'position')
    loop.on_setpoint(Setpoint((0.0, 0.0, -2.0)), 0)
    model = QuaternionModel(FIREFLY)
    state = model.initial_state(position=(0.0, 0.0, -2.0), rotor_speeds=[FIREFLY.hover_rotor_speed] * 6)
    hover = FlightState(state.position, state.velocity, model.quaternion(state), state.angular_velocity)
    probe = FailureDetection().failure_min_command
    events, mixed_out = [], []
    for period in range(300):
        stamp = period * PERIOD_NS
        command = loop.on_state(hover, stamp).rotor_speeds
        mixed_out.append(loop.mixed_out)
        stopped = 50 <= period < 100  # rotor 1 reads 0 for 0.2 s, then follows its command again
        measured = [0.0 if stopped and i == 0 else c for i, c in enumerate(command)]
        judgement = loop.on_rotor_speeds(measured, stamp)
        events += [('found', stamp, f.rotor) for f in judgement.found]
        events += [('back', stamp, rotor) for rotor in judgement.restored]
        if 0 in loop.mixed_out:
            assert command[0] >= probe and loop.controller.allocator.failed == (0,)
    found_at, back_at = events[0][1], events[1][1]
    # The mix changes from the second state after the reading that found it (whichever a node takes first).
    changes = [k for k in range(1, 300) if mixed_out[k] != mixed_out[k - 1]]
    assert changes == [found_at // PERIOD_NS + 2, back_at // PERIOD_NS + 2] and mixed_out[changes[0]] == (0,)
    assert [e[0] for e in events] == ['found', 'back'] and {e[2] for e in events} == {0}
    assert found_at == 75 * PERIOD_NS  # 0.1 s of readings after the first low one at period 50
    assert back_at == 100 * PERIOD_NS + 500_000_000  # turning with the probe from period 100, for 0.5 s
    assert loop.controller.allocator.failed == () and loop.detector.detected == {}


@pytest.mark.parametrize('rotor', [4, 5])
def test_a_ppnnpn_that_must_spin_reaches_a_terminal_yaw_rate_in_modelled_air(rotor):
    """PPNNPN without rotor 5 or 6 cannot hold yaw: in still air unmodelled (the paper's model) nothing
    damps the spin and it speeds up for ever; with the air modelled the rotors' drag at their hubs damps it,
    and it levels off at a terminal rate, while the vehicle holds its altitude either way."""
    faulty = dataclasses.replace(PPNNPN, rotor_failed=[i == rotor for i in range(6)])
    model = CompiledQuaternionModel(faulty)
    rates = {}
    for air in (None, (0.0, 0.0, 0.0)):
        loop = ControlLoop(faulty, ControllerGains(), 'position')
        loop.on_setpoint(Setpoint((0.0, 0.0, -2.0)), 0)
        state = model.initial_state(position=(0.0, 0.0, -2.0), rotor_speeds=[PPNNPN.hover_rotor_speed] * 6)
        yaw_rate = []
        for period in range(round(40.0 / 0.004)):
            stamp = period * PERIOD_NS
            loop.on_rotor_speeds(state.rotor_speeds, stamp)
            output = loop.on_state(FlightState(state.position, state.velocity, model.quaternion(state),
                                               state.angular_velocity), stamp)
            state, taken, error = model.advance(state, output.rotor_speeds, 1e-3, 4, air)
            assert (taken, error) == (4, None), error
            yaw_rate.append(abs(state.angular_velocity[2]))
        assert abs(state.position[2] + 2.0) < 0.05
        rates[air] = [round(yaw_rate[round(t / 0.004) - 1], 2) for t in (10.0, 20.0, 30.0, 40.0)]
    print(f'rotor {rotor + 1} stopped: yaw rate at 10, 20, 30, 40 s: unmodelled {rates[None]}, '
          f'in air {rates[(0.0, 0.0, 0.0)]} rad/s')
    unmodelled, damped = rates[None], rates[(0.0, 0.0, 0.0)]
    assert unmodelled[1] > 1.8 * unmodelled[0] and unmodelled[2] > 1.4 * unmodelled[1]  # speeding up, linearly
    assert abs(damped[3] - damped[2]) < 0.05 * damped[3] and damped[3] < 5.0  # levelled off


@pytest.mark.parametrize('vehicle', [FIREFLY, PPNNPN], ids=['firefly', 'ppnnpn'])
def test_sixty_seconds_of_hover_on_measured_data_find_no_failed_rotor(vehicle):
    """#28: sensor noise alone must not make the detector declare a failure. The controller flies on the
    default odometry (`WorldParameters(sensors=True)`: 1 cm, 1 mrad, ...) for 60 s of hover and judges the
    rotors from their speeds, as the node does; none is found, and the hover holds within 5 cm."""
    from hexa_dynamics.physics.vehicle_sensors import VehicleSensors
    from hexa_dynamics.physics.world_parameters import WorldParameters

    model = CompiledQuaternionModel(vehicle)
    sensors = VehicleSensors(*WorldParameters(sensors=True).sensor_settings, 11, '/hexa1', 0.004)
    loop = ControlLoop(vehicle, ControllerGains(), 'position')
    loop.on_setpoint(Setpoint((0.0, 0.0, -2.0)), 0)
    state = model.initial_state(position=(0.0, 0.0, -2.0), rotor_speeds=[vehicle.hover_rotor_speed] * 6)
    worst = 0.0
    for period in range(round(60.0 / 0.004) + 1):
        stamp = period * PERIOD_NS
        loop.on_rotor_speeds(state.rotor_speeds, stamp)
        seen = sensors.measure(4 * period, model, state, None).odometry
        output = loop.on_state(FlightState(seen.position, seen.velocity, seen.quaternion, seen.angular_velocity),
                               stamp)
        state, taken, error = model.advance(state, output.rotor_speeds, 1e-3, 4)
        assert (taken, error) == (4, None), error
        worst = max(worst, math.dist(state.position, (0.0, 0.0, -2.0)) if period * 0.004 > 5.0 else 0.0)
    print(f'{vehicle.rotor_directions}: largest distance from the hover point after 5 s {worst * 100:.2f} cm')
    assert not loop.detector.detected and worst < 0.05


def test_the_commands_do_not_depend_on_the_order_a_node_takes_a_periods_odometry_and_rotor_speeds():
    """A node may take a period's motor_speed before its odometry, after it, or (on a loaded CPU) only after the
    next odometry: each order flies the same commands, bit for bit, through a rotor stop and its detection."""
    model = QuaternionModel(FIREFLY)
    fail_at = 100  # period

    def fly(order):
        loop = ControlLoop(FIREFLY, ControllerGains(), 'position')
        loop.on_setpoint(Setpoint((0.0, 0.0, -2.0)), 0)
        state = model.initial_state(position=(0.1, 0.0, -2.0), rotor_speeds=[FIREFLY.hover_rotor_speed] * 6)
        broken = QuaternionModel(dataclasses.replace(FIREFLY, rotor_failed=(True,) + (False,) * 5))
        commands, late = [], None
        for period in range(200):
            stamp = period * PERIOD_NS
            flying = broken if period >= fail_at else model
            flown = FlightState(state.position, state.velocity, flying.quaternion(state), state.angular_velocity)
            reading = (state.rotor_speeds, stamp)
            if order == 'speeds first':
                loop.on_rotor_speeds(*reading)
            output = loop.on_state(flown, stamp)
            if order == 'odometry first':
                loop.on_rotor_speeds(*reading)
            elif order == 'a period late':
                if late is not None:
                    loop.on_rotor_speeds(*late)
                late = reading
            commands.append(output.rotor_speeds)
            for _ in range(4):
                state = flying.step(state, output.rotor_speeds, PERIOD_NS * 1e-9 / 4)
        assert 0 in loop.detector.detected and loop.mixed_out == (0,)
        return commands

    first = fly('odometry first')
    assert fly('speeds first') == first and fly('a period late') == first
