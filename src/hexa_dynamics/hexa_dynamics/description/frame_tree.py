"""The frames of one vehicle below its body frame, from the vehicle figures: what TF and the URDF share.

Pure: no ROS. Quaternions are scalar-first (q0, q1, q2, q3); positions and axes are in the
output body frame of the vehicle's `FrameConvention` (FLU for 'enu', FRD for 'ned').

Below the body frame (`base_link`, or `base_link_frd`), each id with the vehicle's prefix:
- `rotor_<k>`: rotor k's hub, on its arm, axes parallel to the body's (fixed);
- `propeller_<k>`: child of `rotor_<k>`, turned about the hub's z axis by the propeller's
  spin angle (the only frames that move);
- `imu_link`: the IMU, at the centre of mass with the body's axes (fixed).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from hexa_common.core.frames import FrameConvention
from hexa_common.core.rotations import Quaternion, Vector3
from hexa_common.core.vehicle import VehicleParameters, rotor_hub_positions

IDENTITY: Quaternion = (1.0, 0.0, 0.0, 0.0)
TWO_PI = 2.0 * math.pi
# How far above its hub a propeller turns, in arm lengths. Drawn only: the model's thrust acts at the hub.
PROPELLER_LIFT = 0.15


@dataclass(frozen=True)
class FixedFrame:
    """A frame fixed to its parent: where its origin is and how it is turned."""

    parent: str
    child: str
    translation: Vector3  # m, in the parent frame
    rotation: Quaternion = IDENTITY  # scalar-first, child-to-parent


@dataclass(frozen=True)
class FrameTree:
    """One vehicle's frame ids and fixed offsets."""

    body: str
    rotors: tuple[FixedFrame, ...]  # body -> rotor_<k>
    propellers: tuple[FixedFrame, ...]  # rotor_<k> -> propeller_<k> at spin angle 0
    imu: FixedFrame  # body -> imu_link
    spin_signs: tuple[float, ...]  # +1 where the propeller turns positively about the hub's z axis
    up: float  # +1 when the body's z axis points up (FLU), -1 when down (FRD)

    @property
    def fixed(self) -> tuple[FixedFrame, ...]:
        return (*self.rotors, self.imu)


def link_name(prefix: str, link: str) -> str:
    return f'{prefix}{link}'


def frame_tree(vehicle: VehicleParameters, frames: FrameConvention, prefix: str = '') -> FrameTree:
    """The frames of a vehicle whose outputs follow `frames` and whose ids start with `prefix`."""
    # Core FRD to the output body frame: FLU flips y and z; FRD is the core's own.
    flip = (1.0, -1.0, -1.0) if frames.is_enu else (1.0, 1.0, 1.0)
    rotors = tuple(
        FixedFrame(frames.body_frame, link_name(prefix, f'rotor_{k + 1}'),
                   tuple(0.0 + s * c for s, c in zip(flip, hub)))
        for k, hub in enumerate(rotor_hub_positions(vehicle)))
    # A rotor turning counter-clockwise seen from above turns positively about an up axis (FLU z),
    # negatively about a down one (FRD z).
    up = 1.0 if frames.is_enu else -1.0
    lift = (0.0, 0.0, up * PROPELLER_LIFT * vehicle.arm_length)
    return FrameTree(
        body=frames.body_frame,
        rotors=rotors,
        propellers=tuple(FixedFrame(rotor.child, link_name(prefix, f'propeller_{k + 1}'), lift)
                         for k, rotor in enumerate(rotors)),
        imu=FixedFrame(frames.body_frame, link_name(prefix, 'imu_link'), (0.0, 0.0, 0.0)),
        spin_signs=tuple(up * d for d in vehicle.rotor_directions),
        up=up,
    )


def rotation_about_z(angle: float) -> Quaternion:
    """The scalar-first quaternion of a turn by angle (rad) about z."""
    return (math.cos(0.5 * angle), 0.0, 0.0, math.sin(0.5 * angle))


class PropellerAngles:
    """Each propeller's spin angle about its hub, rad in [0, 2π), from the rotor speeds at each publish.

    The angle advances by the trapezoid of the two newest speeds over the sim time between
    them: deterministic, and exact for a motor whose speed ramps linearly between publishes.
    """

    def __init__(self, spin_signs: Sequence[float]) -> None:
        self.spin_signs = tuple(spin_signs)
        self.angles = [0.0] * len(self.spin_signs)
        self._speeds: tuple[float, ...] = ()
        self._stamp_ns = -1

    def update(self, speeds: Sequence[float], stamp_ns: int) -> list[float]:
        """Advance to stamp_ns, at which the rotors turn at `speeds` (rad/s); the new angles."""
        if self._stamp_ns >= 0 and stamp_ns > self._stamp_ns:
            dt = (stamp_ns - self._stamp_ns) * 1e-9
            self.angles = [(angle + sign * 0.5 * (before + now) * dt) % TWO_PI
                           for angle, sign, before, now in zip(self.angles, self.spin_signs, self._speeds, speeds)]
        if stamp_ns >= self._stamp_ns:
            self._speeds, self._stamp_ns = tuple(speeds), stamp_ns
        return self.angles
