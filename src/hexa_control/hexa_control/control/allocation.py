"""Control allocation: collective thrust and three torques to rotor speeds.

Uses the pseudo-inverse of the allocation matrix built from the same vehicle figures as the
dynamics (`hexa_common.core.vehicle`), in thrust space (N per rotor). Under saturation roll and
pitch keep priority: they are scaled down only if they alone do not fit, then the collective
is shifted to fit them, and yaw gets whatever headroom is left. No rotor thrust is negative.
Frames are the core's: torques about the FRD body axes.

With rotors stopped (`failed`, or the vehicle's `rotor_failed`) or weakened
(`rotor_efficiency`), the mix is a bounded least-squares problem over the healthy rotors
(0 <= f <= f_max), its rows weighted so that thrust, roll and pitch come first and yaw last
(`YAW_PRIORITY`), plus a faint pull of every healthy rotor towards an equal share
(`EVEN_SHARE_WEIGHT`): five rotors for four rows leave a line of exact mixes, and without it
the solver jumped along that line from one period to the next (rotors swinging 230 rad/s
peak to peak at 60 rad/s a period, seen on the Firefly after a stop).

`holds_yaw` says whether the healthy rotors can still turn the vehicle both ways at hover:
whether hover thrust with zero roll and pitch torque leaves room for yaw torque of either
sign (a linear program, exact over its vertices, once per fault set). An alternating hexacopter after any stop
cannot: its hover lies on the boundary of what the rest can do (ACAI = 0, arXiv 1403.5986).
The controller then gives up yaw, as Du et al.'s degraded controller does (arXiv 1307.0276):
it asks for none, and the mix finds the yaw torque nearest zero that keeps thrust, roll and
pitch. The vehicle may turn, and keeps its altitude and position.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from operator import mul

import numpy as np

from hexa_common.core.exact_linear_algebra import BoxLeastSquares, box_linear_program_range, pseudo_inverse
from hexa_common.core.vehicle import VehicleParameters, allocation_matrix

YAW_PRIORITY = 1e-3  # weight of a yaw torque error against thrust, roll and pitch ones when rotors fail
EVEN_SHARE_WEIGHT = 1e-4  # weight of a rotor's departure from an equal share of the thrust, same units
YAW_MARGIN = 1e-3  # N m of yaw torque, either way, below which the healthy rotors no longer hold yaw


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

    def __init__(self, params: VehicleParameters, failed: Sequence[int] = ()) -> None:
        """failed: indices (from 0) of stopped rotors, besides those the vehicle's rotor_failed names."""
        self.params = params
        self.failed = tuple(sorted(set(failed) | set(params.stopped_rotors)))
        # Rotor thrusts f_i = k ω_i² (as commanded; a weak rotor delivers its efficiency's share),
        # so the wrench is (A / k) diag(e) f.
        thrust_space = allocation_matrix(params) / params.thrust_coefficient * np.array(params.efficiencies)
        self._fault_mix: tuple[BoxLeastSquares, list[float], list[int], list[list[float]]] | None = None
        self.max_rotor_thrust = params.rotor_thrust(params.max_rotor_speed)  # N
        self.rotor_count = params.rotor_count
        self.holds_yaw = True
        healthy = [i for i in range(params.rotor_count) if i not in self.failed]
        self._healthy_space = thrust_space[:, healthy]
        if not healthy:  # every rotor stopped: nothing to allocate, and nothing to solve for
            self.holds_yaw = False
        elif self.failed or min(params.efficiencies) < 1.0:
            # Bounded least squares over the healthy rotors, rows weighted so that thrust, roll and
            # pitch come first (torques at the arm count as forces there), yaw next, an even share last.
            # Solved in plain floats (BoxLeastSquares): the same bits on any CPU, a tenth of scipy's
            # lsq_linear per period, and no scipy for the controller to load.
            weights = np.array([1.0, 1.0 / params.arm_length, 1.0 / params.arm_length,
                                YAW_PRIORITY / max(params.moment_constant, 1e-9)])
            even_share = EVEN_SHARE_WEIGHT * (np.eye(len(healthy)) - 1.0 / len(healthy))
            weighted = np.vstack([weights[:, None] * thrust_space[:, healthy], even_share])
            self._fault_mix = (BoxLeastSquares(weighted.tolist(), self.max_rotor_thrust), weights.tolist(), healthy,
                               thrust_space.tolist())
            least, most = self.yaw_torque_range()
            self.holds_yaw = least < -YAW_MARGIN and most > YAW_MARGIN  # zero yaw torque inside, with room
        else:
            # In plain floats, not LAPACK: the mix of a healthy vehicle is then the same bits on every CPU.
            pinv = pseudo_inverse(thrust_space.tolist())
            self._per_thrust = [row[0] for row in pinv]
            self._roll_pitch = [row[1:3] for row in pinv]
            self._per_yaw = [row[3] for row in pinv]

    def yaw_torque_range(self) -> tuple[float, float]:
        """The least and the most yaw torque (N m) the healthy rotors give at hover thrust with
        zero roll and pitch torque; (0, 0) if they cannot hover level at all. Exact, over the
        vertices of the feasible set, in plain floats (exact_linear_algebra): no LP solver to load."""
        healthy_space = self._healthy_space.tolist()
        extremes = box_linear_program_range(healthy_space[3], healthy_space[:3], [self.params.weight, 0.0, 0.0],
                                            self.max_rotor_thrust)
        return extremes if extremes is not None else (0.0, 0.0)

    def allocate(self, thrust: float, roll: float, pitch: float, yaw: float) -> Allocation:
        top = self.max_rotor_thrust
        thrust = min(max(thrust, 0.0), top * self.rotor_count)
        if not self._healthy_space.shape[1]:
            zeros = (0.0,) * self.rotor_count
            return Allocation(rotor_speeds=zeros, rotor_thrusts=zeros, roll_pitch_scale=0.0, yaw_scale=0.0,
                              thrust_shift=0.0)
        if self._fault_mix is not None:
            return self._allocate_around_faults(thrust, roll, pitch, yaw)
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
        thrusts = []
        for v, c in zip(mixed, self._per_yaw):  # min(top, max(0.0, f)) with the builtins' comparisons
            f = v + yaw_scale * yaw * c
            f = f if f > 0.0 else 0.0
            thrusts.append(f if f < top else top)
        return Allocation(
            rotor_speeds=tuple(map(self.params.rotor_speed_for_thrust, thrusts)),
            rotor_thrusts=tuple(thrusts),
            roll_pitch_scale=rp_scale,
            yaw_scale=yaw_scale,
            thrust_shift=shift,
        )

    def _allocate_around_faults(self, thrust: float, roll: float, pitch: float, yaw: float) -> Allocation:
        solver, weights, healthy, thrust_space = self._fault_mix
        asked = (thrust, roll, pitch, yaw if self.holds_yaw else 0.0)
        solved = solver.solve([w * a for w, a in zip(weights, asked)])  # the even-share rows aim at 0
        top = self.max_rotor_thrust
        thrusts = [0.0] * self.rotor_count
        for rotor, value in zip(healthy, solved):  # min(top, max(0.0, value)), as in `allocate`
            floored = value if value > 0.0 else 0.0
            thrusts[rotor] = floored if floored < top else top
        got = [sum(map(mul, row, thrusts)) for row in thrust_space]  # a generator's terms and order, faster
        asked_rp, got_rp = math.hypot(roll, pitch), math.hypot(got[1], got[2])
        return Allocation(
            rotor_speeds=tuple(map(self.params.rotor_speed_for_thrust, thrusts)),
            rotor_thrusts=tuple(thrusts),
            roll_pitch_scale=1.0 if asked_rp < 1e-12 or got_rp >= asked_rp * (1.0 - 1e-6) else got_rp / asked_rp,
            yaw_scale=1.0 if abs(yaw) < 1e-12 else float(min(1.0, max(0.0, got[3] / yaw))),
            thrust_shift=float(got[0] - thrust) if abs(got[0] - thrust) > 1e-9 * max(thrust, 1.0) else 0.0,
        )
