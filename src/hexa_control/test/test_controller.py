"""The cascaded controller in the core, flying the quaternion model without ROS."""

import math

import numpy as np
import pytest

from hexa_control.control.closed_loop import flight_state, fly
from hexa_control.control.controller import CascadedController, ControllerGains
from hexa_control.control.interfaces import Controller, FlightState, Setpoint
from hexa_control.control.setpoints import SetpointSchedule
from hexa_dynamics.physics.interfaces import DynamicsModel
from hexa_dynamics.physics.model import EulerModel, QuaternionModel
from hexa_dynamics.physics.params import VehicleParameters
from hexa_dynamics.physics.rotations import euler_to_quaternion, quaternion_exp, yaw_quaternion

VEHICLE = VehicleParameters()
HOVER = VEHICLE.hover_rotor_speed
MAX_ROTOR_THRUST = VEHICLE.thrust_coefficient * VEHICLE.max_rotor_speed**2  # N


def _hovering(model, altitude=5.0, yaw=0.0):
    return model.initial_state(position=(0.0, 0.0, -altitude), quaternion=yaw_quaternion(yaw),
                               rotor_speeds=[HOVER] * 6)


def test_yaw_across_the_seam_turns_the_short_way():
    controller = CascadedController(VEHICLE)
    state = FlightState((0.0, 0.0, -5.0), (0.0, 0.0, 0.0), yaw_quaternion(math.radians(179.0)), (0.0, 0.0, 0.0))
    output = controller.update(state, Setpoint((0.0, 0.0, -5.0), math.radians(-179.0)), 0.004)
    assert output.rate_setpoint[2] > 0.0  # +2° through 180°, not -358°
    assert abs(output.rate_setpoint[2]) < 0.2


def test_attitude_error_is_regular_at_ninety_degrees_pitch():
    controller = CascadedController(VEHICLE)
    straight_up = euler_to_quaternion((0.0, math.pi / 2, 0.0))
    target = euler_to_quaternion((0.0, math.pi / 2 - 0.1, 0.0))
    state = FlightState((0.0, 0.0, -5.0), (0.0, 0.0, 0.0), straight_up, (0.0, 0.0, 0.0))
    output = controller.update(state, Setpoint((0.0, 0.0, -5.0), attitude=target), 0.004)
    p, q, r = output.rate_setpoint
    assert q == pytest.approx(-0.1 * ControllerGains().attitude_kp, rel=1e-9)
    assert abs(p) < 1e-9 and abs(r) < 1e-9


def test_idle_on_the_ground_without_a_setpoint_above_it():
    model = QuaternionModel()
    controller = CascadedController(VEHICLE)
    output = controller.update(flight_state(model, model.initial_state()), Setpoint((0.0, 0.0, 0.0)), 0.004)
    assert output.idle and output.rotor_speeds == (0.0,) * 6


def _settling(times, values, start, target, band=0.02):
    fraction = (np.asarray(values) - start) / (target - start)
    outside = np.nonzero(np.abs(fraction - 1.0) > band)[0]
    return times[outside[-1] + 1] if len(outside) else times[0], max(0.0, fraction.max() - 1.0)


def test_take_off_and_hold():
    model = QuaternionModel()
    samples = fly(model, CascadedController(VEHICLE), model.initial_state(), lambda t: Setpoint((0.0, 0.0, -1.0)),
                  8.0)
    late = [np.linalg.norm(np.subtract(s.state.position, (0.0, 0.0, -1.0))) for s in samples if s.time > 4.0]
    rms = math.sqrt(np.mean(np.square(late)))
    print(f'take-off: RMS position error after 4 s {rms:.2e} m')
    assert rms < 0.01


def test_position_step_settles_without_overshoot():
    model = QuaternionModel()
    samples = fly(model, CascadedController(VEHICLE), _hovering(model), lambda t: Setpoint((1.0, 0.0, -5.0)), 5.0)
    settle, overshoot = _settling(np.array([s.time for s in samples]), [s.state.position[0] for s in samples],
                                  0.0, 1.0)
    print(f'1 m step: settles (2 %) in {settle:.2f} s, overshoot {overshoot:.1%}')
    assert settle < 3.0 and overshoot < 0.10


def test_saturating_setpoint_keeps_integrators_bounded_and_recovers():
    model = QuaternionModel()
    controller = CascadedController(VEHICLE)
    samples = fly(model, controller, _hovering(model, 10.0),
                  lambda t: Setpoint((40.0, -30.0, -80.0)) if t < 4.0 else Setpoint((0.0, 0.0, -10.0)), 24.0)
    assert any(s.output.allocation.saturated for s in samples)
    integrators = np.abs([s.output.integrators for s in samples]).max(axis=0)
    gains = controller.gains
    assert integrators[0] <= 0.5 * gains.max_speed and integrators[2] <= 0.5 * gains.max_climb_rate
    end = samples[-1].state
    assert np.linalg.norm(np.subtract(end.position, (0.0, 0.0, -10.0))) < 0.05
    assert np.linalg.norm(end.velocity) < 0.05


def test_flip_through_ninety_degrees_is_tracked_smoothly():
    model = QuaternionModel()
    start, duration = 0.5, 1.5

    def pitch(t):
        x = min(max((t - start) / duration, 0.0), 1.0)
        return (2 * math.pi * (10 * x**3 - 15 * x**4 + 6 * x**5),
                2 * math.pi * (30 * x**2 - 60 * x**3 + 30 * x**4) / duration)

    def setpoint(t):
        angle, rate = pitch(t)
        return Setpoint((0.0, 0.0, -10.0), attitude=quaternion_exp((0.0, angle, 0.0)),
                        angular_velocity=(0.0, rate, 0.0))

    samples = fly(model, CascadedController(VEHICLE), _hovering(model, 10.0), setpoint, 6.0)
    pitches = [model.euler(s.state)[1] for s in samples]
    thrusts = np.array([s.output.allocation.rotor_thrusts for s in samples])
    jump = np.abs(np.diff(thrusts, axis=0)).max()
    print(f'flip: peak pitch {math.degrees(max(pitches)):.1f}°, largest rotor-thrust change per period {jump:.2f} N')
    assert max(pitches) > math.radians(85) and min(pitches) < math.radians(-85)
    assert jump < 0.15 * MAX_ROTOR_THRUST
    end = samples[-1].state
    assert model.euler(end)[1] == pytest.approx(0.0, abs=0.01) and np.linalg.norm(end.angular_velocity) < 0.01


@pytest.mark.parametrize('field, value', [('attitude_kp', -1.0), ('max_tilt', 2.0), ('rate_kp', math.nan)])
def test_invalid_gains_raise_naming_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        ControllerGains(**{field: value})


def test_setpoints_take_effect_at_their_stamps_in_stamp_order():
    schedule = SetpointSchedule()
    later, sooner, same_stamp = Setpoint((0.0, 0.0, -2.0)), Setpoint((0.0, 0.0, -1.0)), Setpoint((1.0, 0.0, -1.0))
    assert schedule.push(2_000, later) and schedule.push(1_000, sooner) and schedule.push(1_000, same_stamp)
    assert schedule.take_due(999) is None and len(schedule) == 3
    assert schedule.take_due(1_000) is same_stamp  # both of stamp 1000, in arrival order: the later arrival wins
    assert schedule.take_due(1_999) is same_stamp and len(schedule) == 1
    assert schedule.take_due(5_000) is later and len(schedule) == 0
    schedule.clear()
    assert schedule.current is None


def test_a_full_setpoint_queue_refuses_and_keeps_what_it_has():
    schedule = SetpointSchedule(capacity=2)
    assert schedule.push(1, Setpoint((0.0, 0.0, -1.0))) and schedule.push(2, Setpoint((0.0, 0.0, -1.0)))
    assert not schedule.push(3, Setpoint((0.0, 0.0, -1.0)))
    assert len(schedule) == 2


def test_consecutive_attitude_setpoints_feed_their_body_rate_forward():
    schedule = SetpointSchedule()
    start, turned = (1.0, 0.0, 0.0, 0.0), quaternion_exp((0.1, 0.0, 0.0))  # 0.1 rad about body x
    schedule.push(0, Setpoint((0.0, 0.0, -1.0), attitude=start))
    schedule.push(100_000_000, Setpoint((0.0, 0.0, -1.0), attitude=turned))
    assert schedule.take_due(0).angular_velocity == (0.0, 0.0, 0.0)
    assert schedule.take_due(100_000_000).angular_velocity == pytest.approx((1.0, 0.0, 0.0), abs=1e-12)
    assert schedule.take_due(200_000_000).angular_velocity == pytest.approx((1.0, 0.0, 0.0), abs=1e-12)
    assert schedule.take_due(200_000_001).angular_velocity == (0.0, 0.0, 0.0)  # no newer setpoint: it stopped
    assert schedule.current.attitude == turned


def test_attitude_setpoints_far_apart_are_steps_with_no_feed_forward():
    schedule = SetpointSchedule()
    schedule.push(0, Setpoint((0.0, 0.0, -1.0), attitude=(1.0, 0.0, 0.0, 0.0)))
    schedule.push(5_000_000_000, Setpoint((0.0, 0.0, -1.0), attitude=quaternion_exp((0.5, 0.0, 0.0))))
    schedule.take_due(0)
    assert schedule.take_due(5_000_000_000).angular_velocity == (0.0, 0.0, 0.0)


def test_models_and_controller_offer_the_two_interfaces():
    assert isinstance(QuaternionModel(), DynamicsModel) and isinstance(EulerModel(), DynamicsModel)
    assert isinstance(CascadedController(VehicleParameters()), Controller)
