"""Fly a model with the controller, without ROS: the loop the nodes run, in one process.

Physics steps at its own dt; the controller runs every `control_every` steps on the state
it sees and holds its command in between, as the lockstep nodes do. With `air` (a vehicle's
`WindField`), each physics step flies in the wind at its start, as the world steps it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from hexa_control.control.interfaces import Controller, ControlOutput, FlightState, Setpoint
from hexa_dynamics.physics.cores import advance, advance_in_air
from hexa_dynamics.physics.interfaces import DynamicsModel
from hexa_dynamics.physics.state import VehicleState
from hexa_dynamics.physics.wind import WindField


@dataclass(frozen=True)
class Sample:
    """One control period of a closed-loop flight."""

    time: float  # s
    state: VehicleState
    output: ControlOutput
    setpoint: Setpoint


def flight_state(model: DynamicsModel, state: VehicleState) -> FlightState:
    """What a controller measures of a model's state, whatever the model's attitude coordinates."""
    return FlightState(state.position, state.velocity, model.quaternion(state), state.angular_velocity)


def fly(
    model: DynamicsModel,
    controller: Controller,
    state: VehicleState,
    setpoint_at: Callable[[float], Setpoint],
    duration: float,
    *,
    physics_dt: float = 1e-3,
    control_every: int = 4,
    air: WindField | None = None,
) -> list[Sample]:
    """Fly for duration seconds; one Sample per control period, the first at t = 0; in still air unmodelled,
    or in `air`."""
    samples = []
    control_dt = physics_dt * control_every
    periods = round(duration / control_dt)
    for period in range(periods + 1):
        t = period * control_dt
        setpoint = setpoint_at(t)
        output = controller.update(flight_state(model, state), setpoint, control_dt if period else 0.0)
        samples.append(Sample(t, state, output, setpoint))
        if period == periods:
            break
        if air is None:
            state, _, error = advance(model, state, output.rotor_speeds, physics_dt, control_every)
        else:
            state, _, error = advance_in_air(model, state, output.rotor_speeds, physics_dt, control_every, air=air,
                                             time_at=lambda k, start=t: start + k * physics_dt)
        if error is not None:
            raise error
    return samples
