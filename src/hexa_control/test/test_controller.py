"""The cascaded controller in the core, on its own: attitude errors, gains, setpoint timing (no model, no ROS).

Its flights in the models are in hexa_bench (test_controller_flight), where the controller meets the physics."""

import math

import pytest

from hexa_common.core.rotations import euler_to_quaternion, quaternion_exp, yaw_quaternion
from hexa_common.core.vehicle import VehicleParameters
from hexa_control.control.controller import CascadedController, ControllerGains
from hexa_control.control.interfaces import FlightState, Setpoint
from hexa_control.control.setpoints import SetpointSchedule

VEHICLE = VehicleParameters()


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




def test_an_output_with_another_command_is_dataclasses_replace_of_it():
    """`with_rotor_speeds` names every field itself (replace costs three times as much, every period around a
    stopped rotor): a field added to ControlOutput must be carried there too, or this fails."""
    import dataclasses

    controller = CascadedController(VEHICLE)
    state = FlightState((0.1, -0.2, -5.0), (0.0, 0.1, 0.0), yaw_quaternion(0.3), (0.01, 0.0, -0.02))
    output = controller.update(state, Setpoint((0.0, 0.0, -5.0)), 0.004)
    speeds = tuple(speed + 1.0 for speed in output.rotor_speeds)
    assert output.with_rotor_speeds(speeds) == dataclasses.replace(output, rotor_speeds=speeds)
    assert [f.name for f in dataclasses.fields(output)][0] == 'rotor_speeds'
