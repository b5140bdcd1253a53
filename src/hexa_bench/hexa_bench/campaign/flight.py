"""One campaign flight in the pure closed loop, and what it measured: the row of the campaign's table.

The controller code the nodes run (`ControlLoop`: the cascade and the rotor-failure detector, which
is not told of the fault and finds it from the rotor speeds, as the node does from motor_speed) and
the compiled physics (`CompiledQuaternionModel`, the world's default core), at the world's default
rates (1 kHz physics, 250 Hz control), no ROS. The vehicle holds a hover `altitude` m up from a
start `offset` m off the hover point on each horizontal axis; at `failure_time` the rotor loses
all but `efficiency` of its thrust (the dynamics only), in the wind of the sample (a mean and
MIL-F-8785C Dryden turbulence on the sample's own seed). Every figure is measured on the truth.

It flies what the world would: the steps, the wind's time and the fault's period as the world
counts them, and the air of the first vehicle of a run (its stream is drawn from the seed and the
namespace /hexa1), so `hexa_campaign replay` can fly the very same sample through the suite.

    crashed          the ground was touched, or the tilt passed `crash_tilt_deg`
    held             not crashed, and back within 0.1 m of the altitude and 0.3 m horizontally
                     by the end, staying there
    altitude_loss_m  the largest drop below the hover altitude after the failure
    recovery_time_s  from the failure to the last entry into that band: 0 when it never left it,
                     NaN when it does not hold (the failure lands at the first control period
                     at or after `failure_time`)
    peak_tilt_deg, final_yaw_rate_rad_s (mean over the last second), settled_rms_m (last 3 s)
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, NamedTuple

from hexa_bench.bringup.scenario import vehicle_namespace
from hexa_common.core.rotations import Quaternion, Vector3, tilt
from hexa_common.core.vehicle import VehicleParameters
from hexa_control.control.controller import ControllerGains
from hexa_control.control.interfaces import FlightState, Setpoint
from hexa_control.control.loop import ControlLoop
from hexa_dynamics.physics.compiled_model import CompiledQuaternionModel
from hexa_dynamics.physics.cores import advance, advance_in_air
from hexa_dynamics.physics.wind import WindField, WindSettings

PHYSICS_DT, STEPS_PER_CONTROL = 1e-3, 4  # s, and physics steps per control period: the world's defaults
ALTITUDE_BAND, HORIZONTAL_BAND = 0.1, 0.3  # m: held means back within these, and staying
PHYSICS_NS = round(PHYSICS_DT * 1e9)
CONTROL_NS = PHYSICS_NS * STEPS_PER_CONTROL
AIR_STREAM = vehicle_namespace(0)  # whose turbulence stream a sample draws from its seed: a run's first vehicle's
METRIC_COLUMNS = ('held', 'crashed', 'altitude_loss_m', 'recovery_time_s', 'peak_tilt_deg', 'final_yaw_rate_rad_s',
                  'settled_rms_m')  # each flight's, in the table's order


@dataclass(frozen=True)
class FlightPlan:
    """Everything one flight needs, sent whole to whichever worker flies it."""

    index: int
    vehicle: VehicleParameters
    values: Mapping[str, Any]  # the sample's axis values
    seed: int  # its turbulence seed
    duration: float  # s
    altitude: float  # m
    crash_tilt_deg: float


def failure_period(plan: FlightPlan) -> int:
    """The control period the fault lands at: the first at or after its time (the dynamics change between periods)."""
    return math.ceil(float(plan.values['failure_time']) / (PHYSICS_DT * STEPS_PER_CONTROL) - 1e-9)


def wind_settings(plan: FlightPlan) -> WindSettings | None:
    """The sample's air (NED); None in still air."""
    v = plan.values
    direction = math.radians(float(v['wind_direction']))
    east, north = float(v['wind_speed']) * math.cos(direction), float(v['wind_speed']) * math.sin(direction)
    if east == north == 0.0 and float(v['turbulence']) == 0.0:
        return None
    return WindSettings(mean=(north, east, 0.0), turbulence=float(v['turbulence']), seed=plan.seed)


class TracedState(NamedTuple):
    """The truth at one control period of a flight, NED, as the world would publish it."""

    stamp_ns: int
    position: Vector3  # m
    quaternion: Quaternion  # scalar-first, body FRD to NED


def fly(plan: FlightPlan, trace: list[TracedState] | None = None) -> dict[str, Any]:
    """Fly one sample; its row: the index, every axis value, every metric. `trace`, if given, receives the
    truth of every control period flown."""
    v, vehicle = plan.values, plan.vehicle
    period = PHYSICS_DT * STEPS_PER_CONTROL
    failing = failure_period(plan)
    rotor, fail_at = int(v['rotor']), failing * period
    healthy = CompiledQuaternionModel(vehicle)
    broken = healthy
    if rotor:
        if rotor > vehicle.rotor_count:
            raise ValueError(f'sample {plan.index}: rotor {rotor} of a vehicle of {vehicle.rotor_count}')
        kept = float(v['efficiency'])  # 0: the rotor stops (rotor_failed), else it keeps that share of its thrust
        efficiency = tuple(kept if k == rotor - 1 and kept > 0.0 else 1.0 for k in range(vehicle.rotor_count))
        failed = tuple(k == rotor - 1 and kept == 0.0 for k in range(vehicle.rotor_count))
        broken = CompiledQuaternionModel(dataclasses.replace(vehicle, rotor_efficiency=efficiency,
                                                             rotor_failed=failed))
    settings = wind_settings(plan)
    air = None if settings is None else WindField(settings, AIR_STREAM, height=plan.altitude)
    loop = ControlLoop(vehicle, ControllerGains(), 'position')
    target = (0.0, 0.0, -plan.altitude)  # NED
    loop.on_setpoint(Setpoint(target), 0)
    offset = float(v['offset'])
    state = healthy.initial_state(position=(offset, offset, -plan.altitude),
                                  rotor_speeds=[vehicle.hover_rotor_speed] * vehicle.rotor_count)
    periods = round(plan.duration / period)
    crashed, peak_tilt, loss = False, 0.0, 0.0
    entered: float | None = None  # when the vehicle last came into the band after the failure
    yaw_rates, squares = [], []
    for k in range(periods + 1):
        t = k * period
        model = broken if k >= failing else healthy
        attitude = model.quaternion(state)
        if trace is not None:
            trace.append(TracedState(k * CONTROL_NS, state.position, attitude))
        peak_tilt = max(peak_tilt, math.degrees(tilt(attitude)))
        altitude_error = -state.position[2] - plan.altitude
        horizontal = math.hypot(state.position[0], state.position[1])
        if k >= failing:
            loss = max(loss, -altitude_error)
            inside = abs(altitude_error) <= ALTITUDE_BAND and horizontal <= HORIZONTAL_BAND
            entered = (entered if entered is not None else t) if inside else None
        if state.on_ground or peak_tilt > plan.crash_tilt_deg:
            crashed = True
            break
        if t >= plan.duration - 1.0:
            yaw_rates.append(state.angular_velocity[2])
        if t >= plan.duration - 3.0:
            squares.append(altitude_error ** 2 + horizontal ** 2)
        if k == periods:
            break
        stamp = k * CONTROL_NS
        # In the node's order: the world sends each state's odometry first, and the controller answers it
        # before it judges the rotor speeds of the same stamp (a rotor found stopped is mixed around from the next).
        output = loop.on_state(FlightState(state.position, state.velocity, attitude, state.angular_velocity), stamp)
        loop.on_rotor_speeds(state.rotor_speeds, stamp)
        if air is None:
            state, _taken, error = advance(model, state, output.rotor_speeds, PHYSICS_DT, STEPS_PER_CONTROL)
        else:  # as the world does in moving air: each step in the wind of its start
            state, _taken, error = advance_in_air(model, state, output.rotor_speeds, PHYSICS_DT, STEPS_PER_CONTROL,
                                                  air=air, time_at=lambda k, at=stamp: (at + k * PHYSICS_NS) * 1e-9)
        if error is not None:  # left the physical bounds, or not finite: nothing flies on from there
            crashed = True
            break
    held = not crashed and entered is not None
    return {'index': plan.index, **{k: v[k] for k in v}, 'seed': plan.seed, 'held': held, 'crashed': crashed,
            'altitude_loss_m': loss, 'recovery_time_s': (entered - fail_at) if held else math.nan,
            'peak_tilt_deg': peak_tilt,
            'final_yaw_rate_rad_s': sum(yaw_rates) / len(yaw_rates) if yaw_rates and not crashed else math.nan,
            'settled_rms_m': math.sqrt(sum(squares) / len(squares)) if squares and not crashed else math.nan}


def fly_many(plans: list[FlightPlan]) -> list[dict[str, Any]]:
    """Several flights in one task: fewer round trips to the scheduler for short flights."""
    return [fly(plan) for plan in plans]
