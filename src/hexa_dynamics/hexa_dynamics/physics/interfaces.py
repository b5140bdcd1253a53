"""The one interface every dynamics model offers: `model.step(state, command, dt)`.

Frames are the core's: world NED, body FRD, quaternions scalar-first (q0, q1, q2, q3).
`QuaternionModel` and `EulerModel` implement it; the simulator, the closed loop and the study
need nothing else of a model, so another model (a compiled kernel, a different vehicle) can
take their place.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol, runtime_checkable

from hexa_common.core.rotations import Quaternion, Vector3
from hexa_dynamics.physics.state import VehicleState


@runtime_checkable
class DynamicsModel(Protocol):
    """A multirotor model integrated at a fixed step."""

    representation: str  # the attitude coordinates its states carry, e.g. 'quaternion'
    rotor_count: int

    def step(self, state: VehicleState, command: Sequence[float], dt: float,
             wind: Vector3 | None = None) -> VehicleState:
        """The state dt seconds later under a constant rotor speed command (rad/s, one per rotor); `wind`
        (m/s, world NED, held over the step) models the air, None leaves it unmodelled (still air)."""
        ...

    def quaternion(self, state: VehicleState) -> Quaternion:
        """The attitude of a state of this model as a unit quaternion, body-to-world."""
        ...
