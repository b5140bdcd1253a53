"""The two attitude models of the seed paper: a unit quaternion, and ZYX Euler angles.

Both are `rigid_body.MultirotorModel`s and differ only in their attitude coordinates and
kinematics, which come from `rotations`. Quaternions are scalar-first (q0, q1, q2, q3),
Hamilton, body-to-world; Euler angles are ZYX (φ, θ, ψ). Both offer `step(state, command, dt)`
(`interfaces.DynamicsModel`): one fixed RK4 step, then the ground constraint.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from hexa_common.core.rotations import (
    Matrix3,
    Quaternion,
    Vector3,
    euler_kinematics,
    euler_to_quaternion,
    euler_to_rotation_matrix,
    quaternion_kinematics,
    quaternion_to_euler,
    quaternion_to_rotation_matrix,
)
from hexa_common.core.vehicle import VehicleParameters
from hexa_dynamics.physics.rigid_body import MultirotorModel
from hexa_dynamics.physics.state import GimbalLockError, VehicleState

# |cos θ| below this is treated as gimbal lock by the Euler model: the Euler rates are then
# amplified more than a thousandfold and a fixed step no longer resolves them.
EULER_SINGULARITY_COS = 1e-3


class QuaternionModel(MultirotorModel):
    """Attitude as a unit quaternion: no singularity anywhere."""

    representation = 'quaternion'
    attitude_size = 4

    def quaternion(self, state: VehicleState) -> Quaternion:
        return state.attitude  # type: ignore[return-value]

    def euler(self, state: VehicleState) -> Vector3:
        return quaternion_to_euler(state.attitude)  # type: ignore[arg-type]

    def rotation_matrix(self, state: VehicleState) -> Matrix3:
        return quaternion_to_rotation_matrix(state.attitude)  # type: ignore[arg-type]

    def _attitude_from_quaternion(self, q: Quaternion) -> tuple[float, ...]:
        return q

    def derivative(self, y: Sequence[float], command: Sequence[float], wind: Vector3 | None = None) -> list[float]:
        b3, q_dot = quaternion_kinematics(y[6], y[7], y[8], y[9], y[10], y[11], y[12])
        rates = self._rates(y, command, b3, q_dot)
        if wind is not None:
            self.air.add(y, rates, quaternion_to_rotation_matrix((y[6], y[7], y[8], y[9])), wind)
        return rates

    def normalize_attitude(self, y: list[float]) -> None:
        n = math.sqrt(y[6] * y[6] + y[7] * y[7] + y[8] * y[8] + y[9] * y[9])
        y[6] /= n
        y[7] /= n
        y[8] /= n
        y[9] /= n


class EulerModel(MultirotorModel):
    """Attitude as ZYX Euler angles, singular at pitch ±90° (gimbal lock).

    `step` raises `GimbalLockError` when the state before or after a step has |cos θ| below
    `EULER_SINGULARITY_COS`, or when θ crosses ±90° within the step, rather than return
    the garbage the kinematics produce there. `derivative` itself never raises, so adaptive
    integrators show what they do near the singularity.
    """

    representation = 'euler'
    attitude_size = 3

    def quaternion(self, state: VehicleState) -> Quaternion:
        return euler_to_quaternion(state.attitude)  # type: ignore[arg-type]

    def euler(self, state: VehicleState) -> Vector3:
        return state.attitude  # type: ignore[return-value]

    def rotation_matrix(self, state: VehicleState) -> Matrix3:
        return euler_to_rotation_matrix(state.attitude)  # type: ignore[arg-type]

    def _attitude_from_quaternion(self, q: Quaternion) -> tuple[float, ...]:
        return quaternion_to_euler(q)

    def derivative(self, y: Sequence[float], command: Sequence[float], wind: Vector3 | None = None) -> list[float]:
        b3, euler_dot = euler_kinematics(y[6], y[7], y[8], y[9], y[10], y[11])
        rates = self._rates(y, command, b3, euler_dot)
        if wind is not None:
            self.air.add(y, rates, euler_to_rotation_matrix((y[6], y[7], y[8])), wind)
        return rates

    def step_inputs(self, state: VehicleState, start: Sequence[float], middle: Sequence[float],
                    end: Sequence[float], dt: float, *, wind: Vector3 | None = None) -> VehicleState:
        self.check_singularity(state.attitude[1])
        result = super().step_inputs(state, start, middle, end, dt, wind=wind)
        end_pitch = result.attitude[1]
        self.check_singularity(end_pitch)
        if math.cos(state.attitude[1]) * math.cos(end_pitch) < 0.0:
            raise GimbalLockError(end_pitch, f'pitch crossed ±90° within one step (θ = {end_pitch:.6f} rad)')
        return result

    @staticmethod
    def check_singularity(pitch: float) -> None:
        if abs(math.cos(pitch)) < EULER_SINGULARITY_COS:
            raise GimbalLockError(
                pitch,
                f'Euler model at gimbal lock: |cos θ| = {abs(math.cos(pitch)):.2e} < {EULER_SINGULARITY_COS:g} '
                f'(θ = {pitch:.6f} rad)',
            )


MODELS: dict[str, type[MultirotorModel]] = {
    QuaternionModel.representation: QuaternionModel,
    EulerModel.representation: EulerModel,
}


def make_model(representation: str, params: VehicleParameters | None = None, *, ground: bool = True) -> MultirotorModel:
    """The model for an attitude representation name ('quaternion' or 'euler')."""
    try:
        cls = MODELS[representation]
    except KeyError:
        raise ValueError(f'attitude_representation must be one of {sorted(MODELS)}, got {representation!r}') from None
    return cls(params, ground=ground)
