"""The cascaded controller in the core, flying the quaternion model without ROS (the study's closed loop)."""

import math

import numpy as np
import pytest

from hexa_bench.study.closed_loop import flight_state, fly
from hexa_common.core.rotations import quaternion_exp, yaw_quaternion
from hexa_common.core.vehicle import VehicleParameters
from hexa_control.control.controller import CascadedController
from hexa_control.control.interfaces import Controller, Setpoint
from hexa_dynamics.physics.interfaces import DynamicsModel
from hexa_dynamics.physics.model import EulerModel, QuaternionModel

VEHICLE = VehicleParameters()
HOVER = VEHICLE.hover_rotor_speed
MAX_ROTOR_THRUST = VEHICLE.thrust_coefficient * VEHICLE.max_rotor_speed**2  # N


def _hovering(model, altitude=5.0, yaw=0.0):
    return model.initial_state(position=(0.0, 0.0, -altitude), quaternion=yaw_quaternion(yaw),
                               rotor_speeds=[HOVER] * 6)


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


def test_models_and_controller_offer_the_two_interfaces():
    assert isinstance(QuaternionModel(), DynamicsModel) and isinstance(EulerModel(), DynamicsModel)
    assert isinstance(CascadedController(VehicleParameters()), Controller)


def _in_the_air(settings, duration, setpoint=(0.0, 0.0, -2.0), params=VEHICLE):
    from hexa_dynamics.physics.compiled_model import CompiledQuaternionModel
    from hexa_dynamics.physics.wind import WindField

    model = CompiledQuaternionModel(params)
    air = WindField(settings, '/hexa1', height=2.0)
    return fly(model, CascadedController(params), _hovering(model, altitude=2.0), lambda t: Setpoint(setpoint),
               duration, air=air)


def _errors(samples, after, setpoint=(0.0, 0.0, -2.0)):
    return np.array([np.linalg.norm(np.subtract(s.state.position, setpoint)) for s in samples if s.time >= after])


def test_the_integrators_hold_position_in_a_constant_5_m_s_wind():
    from hexa_dynamics.physics.wind import WindSettings

    samples = _in_the_air(WindSettings(mean=(3.0, 4.0, 0.0)), 25.0)
    settled = _errors(samples, 15.0)
    tilt = math.degrees(math.acos(min(1.0, 1.0 - 2.0 * (samples[-1].state.attitude[1] ** 2
                                                        + samples[-1].state.attitude[2] ** 2))))
    print(f'5 m/s wind: worst error after 15 s {settled.max() * 100:.2f} cm, leaning {tilt:.1f} degrees into it')
    assert settled.max() < 0.05 and tilt > 1.0  # it holds, and it leans into the wind to do it


@pytest.mark.parametrize('layout', ['firefly.yaml', 'firefly_ppnnpn.yaml'])
def test_light_turbulence_is_flown_without_a_crash_and_with_bounded_errors(layout):
    from hexa_bench.bringup.graph import vehicle_path
    from hexa_common.core.vehicle import load_vehicle_file
    from hexa_dynamics.physics.wind import WindSettings, turbulence_level

    params = load_vehicle_file(str(vehicle_path(layout)))
    samples = _in_the_air(WindSettings(mean=(2.0, 0.0, 0.0), turbulence=turbulence_level('light'), seed=3), 20.0,
                          params=params)
    errors = _errors(samples, 5.0)
    rms = math.sqrt(np.mean(np.square(errors)))
    print(f'{layout}, light turbulence: settled RMS {rms * 100:.1f} cm, worst {errors.max() * 100:.1f} cm')
    assert all(s.state.position[2] < -0.5 for s in samples) and rms < 0.15 and errors.max() < 0.5


def _figure_eight_rms(feed_forward):
    from hexa_common.core.references import figure_eight
    from hexa_control.control.setpoints import trajectory_setpoint

    eight = figure_eight(2.0, 2.0, laps=2.0, ramp=2.0, center=(0.0, 0.0, -2.0), feed_forward=feed_forward)
    reference = figure_eight(2.0, 2.0, laps=2.0, ramp=2.0, center=(0.0, 0.0, -2.0))
    model = QuaternionModel()
    samples = fly(model, CascadedController(VEHICLE), _hovering(model, altitude=2.0),
                  lambda t: trajectory_setpoint(eight, t - 1.0), eight.duration + 1.0)
    errors = [math.dist(s.state.position, reference.sample(s.time - 1.0).position) for s in samples if s.time >= 1.0]
    return math.sqrt(np.mean(np.square(errors)))


def test_feed_forward_tracks_a_figure_eight_within_5_cm_and_3_times_closer_than_positions_alone():
    """#29's figure-eight (±2 m, up to 2 m/s, twice round): the reference's velocity and acceleration fed
    through the cascade against the same positions without them (3.65 cm and 76 cm when written)."""
    with_feed_forward, positions_only = _figure_eight_rms(True), _figure_eight_rms(False)
    assert with_feed_forward <= 0.05
    assert positions_only >= 3.0 * with_feed_forward
