"""The state of one vehicle in the physics core, and the errors a model step can raise.

Frames: world NED, body FRD; quaternions scalar-first (q0, q1, q2, q3), body-to-world.
"""

from __future__ import annotations

from dataclasses import dataclass

from hexa_common.core.rotations import Vector3


class GimbalLockError(ArithmeticError):
    """The Euler model reached pitch ±90°, where its kinematics are undefined."""

    def __init__(self, pitch: float, message: str) -> None:
        super().__init__(message)
        self.pitch = pitch


class NonFiniteStateError(ArithmeticError):
    """An integration step produced NaN or infinity; the state was not updated."""


class StateOutOfBoundsError(NonFiniteStateError):
    """An integration step left the physical bounds below; the state was not updated."""


# No flight of a multirotor comes near these; a state beyond them is a blown-up integration.
MAX_POSITION = 1e6  # m from the origin, per axis
MAX_SPEED = 1e3  # m/s, per axis
MAX_BODY_RATE = 1e3  # rad/s, per axis (a rotor-failure yaw spin stays below 100)


@dataclass(frozen=True, slots=True)
class VehicleState:
    """The full state of one vehicle, in the core's frames (world NED, body FRD).

    `attitude` holds the coordinates of the model that made the state: (q0, q1, q2, q3) for
    `QuaternionModel`, (φ, θ, ψ) for `EulerModel`. Read it through the model's
    `quaternion()` or `euler()` when the representation should not matter.
    """

    position: Vector3  # m, world NED
    velocity: Vector3  # m/s, world NED
    attitude: tuple[float, ...]  # the model's attitude coordinates
    angular_velocity: Vector3  # rad/s, body FRD
    rotor_speeds: tuple[float, ...]  # rad/s, rotor 1..n
    on_ground: bool = False  # resting on the ground plane z = 0


# The class and its slots' descriptors, in state_from_parts's order: what the compiled step makes a state from
# (`compiled.step_state`), as state_from_parts does here.
STATE_LAYOUT = (VehicleState, tuple(VehicleState.__dict__[name] for name in
                                    ('position', 'velocity', 'attitude', 'angular_velocity', 'rotor_speeds',
                                     'on_ground')))
_NEW = object.__new__
_SLOTS = tuple(slot.__set__ for slot in STATE_LAYOUT[1])


def state_from_parts(position: Vector3, velocity: Vector3, attitude: tuple[float, ...], angular_velocity: Vector3,
                     rotor_speeds: tuple[float, ...], *, on_ground: bool = False) -> VehicleState:
    """`VehicleState(...)` for a model step, which builds one per step: the frozen dataclass's __init__ sets
    each slot through object.__setattr__, three times the cost of setting the slots directly, as this does."""
    state = _NEW(VehicleState)
    set_position, set_velocity, set_attitude, set_angular_velocity, set_rotor_speeds, set_on_ground = _SLOTS
    set_position(state, position)
    set_velocity(state, velocity)
    set_attitude(state, attitude)
    set_angular_velocity(state, angular_velocity)
    set_rotor_speeds(state, rotor_speeds)
    set_on_ground(state, on_ground)
    return state
