"""How one vehicle of the world is simulated and shown: its attitude model, frames, start pose, command source.

The node declares these beside the vehicle figures (`hexa_common.core.vehicle`), per vehicle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from hexa_common.core.parameter_spec import check_described, described
from hexa_dynamics.physics.model import MODELS


@dataclass(frozen=True)
class VehicleSetup:
    """How one vehicle of the world is simulated and shown: its model, frames and start pose."""

    attitude_representation: str = described(
        'quaternion', 'Attitude model integrated: quaternion or euler (ZYX angles, singular at pitch +-90 deg).',
        choices=tuple(MODELS),
    )
    frame_convention: str = described(
        'enu', 'Output frames: enu (odom, base_link; REP-103) or ned (odom_ned, base_link_frd; REP-147).',
        choices=('enu', 'ned'), read_only=True,
    )
    frame_prefix: str = described(
        '', "Prefix of the frame ids, e.g. 'hexa2/' when several vehicles share one graph.", read_only=True
    )
    initial_position: tuple[float, float, float] = described(
        (0.0, 0.0, 0.0), 'Start position [x, y, z] in the output world frame, m.', read_only=True
    )  # m
    initial_yaw: float = described(
        0.0, 'Start heading in the output world frame, rad.', minimum=-2.0 * math.pi, maximum=2.0 * math.pi,
        read_only=True,
    )  # rad
    command_source: str = described(
        '', "Namespace whose command/motor_speed this vehicle flies, e.g. '/hexa1' for an Euler shadow of "
        "/hexa1; '' = its own command/motor_speed.", read_only=True,
    )

    def __post_init__(self) -> None:
        object.__setattr__(self, 'initial_position', tuple(float(v) for v in self.initial_position))
        check_described(self)  # the choices of the model and frames, the range of initial_yaw
        if len(self.initial_position) != 3 or not all(math.isfinite(v) for v in self.initial_position):
            raise ValueError(f'initial_position must be three finite numbers, got {self.initial_position!r}')
        if self.command_source and not self.command_source.startswith('/'):
            raise ValueError(f"command_source must be an absolute namespace such as '/hexa1', "
                             f'got {self.command_source!r}')
