"""Frame conventions at the ROS boundary: the core's NED/FRD and REP-103's ENU/FLU.

The core is NED world, FRD body, scalar-first quaternions. ROS users expect ENU world and
FLU body (REP-103/105), or NED/FRD with REP-147's `_ned`/`_frd` frame ids. A `FrameConvention`
maps core quantities to the output frames and back; everything stays scalar-first here,
and only `conversions` turns quaternions into the x, y, z, w fields of messages.

NED→ENU swaps x and y and flips z: a rotation by π about (1, 1, 0)/√2. FLU→FRD flips y
and z: a rotation by π about x. So q_enu_flu = q_M ⊗ q_ned_frd ⊗ q_F.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from hexa_common.core.rotations import Quaternion, Vector3, quaternion_multiply, quaternion_normalize

_HALF_SQRT2 = math.sqrt(0.5)
_NED_TO_ENU: Quaternion = (0.0, _HALF_SQRT2, _HALF_SQRT2, 0.0)
_FLU_TO_FRD: Quaternion = (0.0, 1.0, 0.0, 0.0)


@dataclass(frozen=True)
class FrameConvention:
    """How the outputs of one node name and orient their frames."""

    name: str  # 'enu' or 'ned'
    world_frame: str  # frame id of the world (odometry parent)
    body_frame: str  # frame id of the vehicle body (odometry child)

    @property
    def is_enu(self) -> bool:
        return self.name == 'enu'

    @property
    def world_in_enu(self) -> Quaternion:
        """Orientation of this convention's world frame in an ENU frame (a shared `world`)."""
        return _NED_TO_ENU if not self.is_enu else (1.0, 0.0, 0.0, 0.0)

    def position_from_core(self, p: Vector3) -> Vector3:
        # 0.0 - z rather than -z, so the ground prints as 0.0, not -0.0.
        return (p[1], p[0], 0.0 - p[2]) if self.is_enu else p

    def position_to_core(self, p: Vector3) -> Vector3:
        # The swap is its own inverse.
        return self.position_from_core(p)

    def body_vector_from_core(self, v: Vector3) -> Vector3:
        return (v[0], 0.0 - v[1], 0.0 - v[2]) if self.is_enu else v

    def body_vector_to_core(self, v: Vector3) -> Vector3:
        return self.body_vector_from_core(v)

    def quaternion_from_core(self, q: Quaternion) -> Quaternion:
        """Orientation of the output body frame in the output world frame."""
        if not self.is_enu:
            return q
        # No sign canonicalisation: it would make a flipping vehicle's quaternion jump.
        return quaternion_multiply(quaternion_multiply(_NED_TO_ENU, q), _FLU_TO_FRD)

    def quaternion_to_core(self, q: Quaternion) -> Quaternion:
        if not self.is_enu:
            return quaternion_normalize(q)
        # Both fixed rotations are half turns, so each is its own inverse up to sign.
        return quaternion_multiply(quaternion_multiply(_NED_TO_ENU, quaternion_normalize(q)), _FLU_TO_FRD)

    def yaw_to_core(self, yaw: float) -> float:
        """Heading in the output world frame to NED yaw (ENU yaw is counter-clockwise from east)."""
        return math.pi / 2.0 - yaw if self.is_enu else yaw


def frame_convention(name: str, prefix: str = '') -> FrameConvention:
    """The convention 'enu' (odom, base_link) or 'ned' (odom_ned, base_link_frd), ids prefixed."""
    if name == 'enu':
        return FrameConvention('enu', f'{prefix}odom', f'{prefix}base_link')
    if name == 'ned':
        return FrameConvention('ned', f'{prefix}odom_ned', f'{prefix}base_link_frd')
    raise ValueError(f"frame_convention must be 'enu' or 'ned', got {name!r}")

