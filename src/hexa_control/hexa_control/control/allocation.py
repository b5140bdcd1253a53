"""Control allocation: collective thrust and three torques to rotor speeds.

Uses the pseudo-inverse of the allocation matrix built from the same vehicle figures as the
dynamics (`hexa_dynamics.physics.params`), in thrust space (N per rotor). Under saturation roll and
pitch keep priority: they are scaled down only if they alone do not fit, then the collective
is shifted to fit them, and yaw gets whatever headroom is left. No rotor thrust is negative.
Frames are the core's: torques about the FRD body axes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hexa_dynamics.physics.params import VehicleParameters, allocation_matrix


@dataclass(frozen=True)
class Allocation:
    """The rotor speeds for one wrench, and what had to give."""

    rotor_speeds: tuple[float, ...]  # rad/s
    rotor_thrusts: tuple[float, ...]  # N
    roll_pitch_scale: float  # 1.0 = roll and pitch torque as asked
    yaw_scale: float  # 1.0 = yaw torque as asked
    thrust_shift: float  # N of collective added (+) or removed (-) to fit the torques

    @property
    def saturated(self) -> bool:
        return self.roll_pitch_scale < 1.0 or self.yaw_scale < 1.0 or self.thrust_shift != 0.0


class ControlAllocator:
    """Mixes (T, τ_roll, τ_pitch, τ_yaw) into rotor speeds for one vehicle."""

    def __init__(self, params: VehicleParameters) -> None:
        self.params = params
        # Rotor thrusts f_i = k ω_i², so the wrench is (A / k) f.
        thrust_space = allocation_matrix(params) / params.thrust_coefficient
        pinv = np.linalg.pinv(thrust_space)
        self._per_thrust = pinv[:, 0].tolist()
        self._roll_pitch = pinv[:, 1:3].tolist()
        self._per_yaw = pinv[:, 3].tolist()
        self.max_rotor_thrust = params.rotor_thrust(params.max_rotor_speed)  # N
        self.rotor_count = params.rotor_count

    def allocate(self, thrust: float, roll: float, pitch: float, yaw: float) -> Allocation:
        top = self.max_rotor_thrust
        thrust = min(max(thrust, 0.0), top * self.rotor_count)
        base = [thrust * c for c in self._per_thrust]
        rp = [a * roll + b * pitch for a, b in self._roll_pitch]
        spread = max(rp) - min(rp)
        rp_scale = 1.0 if spread <= top else top / spread
        if rp_scale < 1.0:
            rp = [v * rp_scale for v in rp]
        mixed = [b + v for b, v in zip(base, rp)]
        # Shift the collective (never the roll/pitch split) until every rotor fits.
        shift = 0.0
        low, high = min(mixed), max(mixed)
        if low < 0.0:
            shift = -low
        elif high > top:
            shift = top - high
        if shift:
            mixed = [v + shift for v in mixed]
        # Yaw takes the headroom that is left, all or in part.
        yaw_scale = 1.0
        for value, per_yaw in zip(mixed, self._per_yaw):
            share = per_yaw * yaw
            if share > 0.0 and value + share > top:
                yaw_scale = min(yaw_scale, (top - value) / share)
            elif share < 0.0 and value + share < 0.0:
                yaw_scale = min(yaw_scale, -value / share)
        yaw_scale = max(0.0, yaw_scale)
        thrusts = [min(top, max(0.0, v + yaw_scale * yaw * c)) for v, c in zip(mixed, self._per_yaw)]
        return Allocation(
            rotor_speeds=tuple(self.params.rotor_speed_for_thrust(f) for f in thrusts),
            rotor_thrusts=tuple(thrusts),
            roll_pitch_scale=rp_scale,
            yaw_scale=yaw_scale,
            thrust_shift=shift,
        )
