"""What goes into and out of a controller, and the one interface every controller offers.

Frames are the physics core's: world NED, body FRD, quaternions scalar-first (q0, q1, q2, q3),
body-to-world. `Controller.update(state, setpoint, dt)` has the shape of `model.step`, so
a controller can be flown with or without ROS.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

from hexa_common.core.rotations import Quaternion, Vector3
from hexa_control.control.allocation import Allocation


@dataclass(frozen=True)
class FlightState:
    """What the controller measures, in the core's frames."""

    position: Vector3  # m, world NED
    velocity: Vector3  # m/s, world NED
    quaternion: Quaternion  # body FRD to world NED
    angular_velocity: Vector3  # rad/s, body FRD


@dataclass(frozen=True)
class Setpoint:
    """Where to be: position and yaw, or (attitude mode) an orientation at an altitude; on a trajectory,
    also how fast that point moves."""

    position: Vector3  # m, world NED; attitude mode uses its z only
    yaw: float = 0.0  # rad, NED heading (position mode)
    attitude: Quaternion | None = None  # attitude mode when given
    angular_velocity: Vector3 = (0.0, 0.0, 0.0)  # rad/s, feed-forward body rate of the attitude target (FRD)
    # Feed-forward of a trajectory (position mode), world NED; None: a fixed point, nothing fed forward.
    velocity: Vector3 | None = None  # m/s, added to the position loop's velocity setpoint
    acceleration: Vector3 | None = None  # m/s^2, added to the velocity loop's acceleration


@dataclass(frozen=True)
class ControlOutput:
    """One controller update: the rotor command and how the loops stand."""

    rotor_speeds: tuple[float, ...]  # rad/s
    thrust: float  # N
    torque: Vector3  # N m, body FRD, as asked before allocation
    allocation: Allocation | None  # None while idle on the ground
    attitude_setpoint: Quaternion
    rate_setpoint: Vector3  # rad/s
    idle: bool
    integrators_clamped: bool
    integrators: tuple[float, ...]  # the I terms, for diagnostics

    def with_rotor_speeds(self, rotor_speeds: tuple[float, ...]) -> ControlOutput:
        """This output with another command: `dataclasses.replace`, at a third of its cost (it runs every period
        of a vehicle flying around a stopped rotor)."""
        return ControlOutput(rotor_speeds, self.thrust, self.torque, self.allocation, self.attitude_setpoint,
                             self.rate_setpoint, self.idle, self.integrators_clamped, self.integrators)


@runtime_checkable
class Controller(Protocol):
    """A controller: rotor speeds for a measured state and a setpoint."""

    def update(self, state: FlightState, setpoint: Setpoint, dt: float) -> ControlOutput:
        """The command for this state; dt is the time since the last update, s (0 at the first)."""
        ...
