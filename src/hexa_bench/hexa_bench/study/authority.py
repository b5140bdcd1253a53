"""Which rotor failures a multirotor survives: the attainable wrench set and its control authority.

After Du, Quan, Yang and Cai (arXiv 1403.5986, J. Guidance Control Dyn. 2015): each rotor
gives a thrust f_i in [0, f_max,i] (0 for a stopped rotor, f_max scaled by its efficiency),
and the wrench w = (T, τ_roll, τ_pitch, τ_yaw) = B f, B the allocation per newton of rotor
thrust, so the attainable set Ω = {B f} is a zonotope in R^4. The available control authority
index (ACAI) is the distance, in those mixed units (N and N m), from the hover wrench
G = (m g, 0, 0, 0) to the boundary of Ω, negative when G lies outside. The linearised hover
is controllable exactly when it is positive (their Theorem; the rank condition always holds
for these vehicles). The facets of a zonotope in R^4 are spanned by three generators, so the
index is a minimum over every such triple (their Algorithm 1).

Pure numpy/scipy; the vehicle comes from `hexa_common.core.vehicle`.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import linprog

from hexa_common.core.vehicle import VehicleParameters, allocation_matrix
from hexa_control.control.allocation import ControlAllocator

RELATIVE_TOLERANCE = 1e-9  # of m g: an index this close to 0 is 0 (G on the boundary)
# Spin of rotors 1-6 (+1 counter-clockwise seen from above, as VehicleParameters), the layouts
# the papers compare: the Firefly's alternating one, and the one with two neighbours alike
# (hexa_common's config/firefly_ppnnpn.yaml ships it).
LAYOUTS = {'PNPNPN': (1, -1, 1, -1, 1, -1), 'PPNNPN': (1, 1, -1, -1, 1, -1)}


@dataclass(frozen=True)
class Authority:
    """What a vehicle with some rotors stopped or weakened can still do at hover."""

    failed: tuple[int, ...]  # stopped rotors, numbered from 1
    acai: float  # N / N m: distance from the hover wrench to the attainable set's boundary; < 0 outside
    thrust_to_weight: float  # the largest thrust with zero torque, over m g
    controllable: bool  # acai > 0: the linearised hover is controllable, yaw included
    # N m: the least and most yaw torque at hover thrust with zero roll and pitch torque, as the
    # controller computes it to decide whether it flies yaw; (0, 0) when no level hover is left
    level_hover_yaw: tuple[float, float] = (0.0, 0.0)

    @property
    def can_carry_its_weight(self) -> bool:
        return self.thrust_to_weight >= 1.0


def thrust_allocation(params: VehicleParameters) -> np.ndarray:
    """B: (T, τ_roll, τ_pitch, τ_yaw) per newton of each rotor's thrust, 4 x rotor_count."""
    return allocation_matrix(params) / params.thrust_coefficient


def thrust_limits(params: VehicleParameters, failed: Sequence[int] = (),
                  efficiency: Sequence[float] | None = None) -> np.ndarray:
    """Each rotor's largest thrust, N: 0 if it is stopped (numbered from 1), scaled by its efficiency."""
    limits = np.full(params.rotor_count, params.rotor_thrust(params.max_rotor_speed))
    if efficiency is not None:
        limits *= np.asarray(efficiency, dtype=float)
    for rotor in failed:
        if not 1 <= rotor <= params.rotor_count:
            raise ValueError(f'rotor {rotor} does not exist: the vehicle has rotors 1-{params.rotor_count}')
        limits[rotor - 1] = 0.0
    return limits


def control_authority_index(allocation: np.ndarray, limits: np.ndarray, wrench: np.ndarray) -> float:
    """The signed distance from wrench to the boundary of {allocation @ f : 0 <= f <= limits}."""
    active = limits > 0.0
    generators = allocation[:, active] * limits[active]  # each rotor's whole range, as a vector
    dimension = allocation.shape[0]
    center = generators.sum(axis=1) / 2.0
    offset = wrench - center
    if generators.shape[1] < dimension or np.linalg.matrix_rank(generators) < dimension:
        # A flat set: no interior. G is on it at best, so the index is 0 or less.
        residual = offset - generators @ np.linalg.lstsq(generators, offset, rcond=None)[0]
        return -float(np.linalg.norm(residual))
    distances = []
    for triple in itertools.combinations(range(generators.shape[1]), dimension - 1):
        spanned = generators[:, triple]
        if np.linalg.matrix_rank(spanned) < dimension - 1:
            continue
        normal = np.linalg.svd(spanned.T)[2][-1]  # unit, orthogonal to the three generators
        half_width = 0.5 * np.abs(normal @ generators).sum()
        distances.append(half_width - abs(normal @ offset))
    return float(min(distances))


def largest_thrust_to_weight(allocation: np.ndarray, limits: np.ndarray, weight: float) -> float:
    """max T with zero torque and 0 <= f <= limits, over weight (a linear programme)."""
    result = linprog(-allocation[0], A_eq=allocation[1:], b_eq=np.zeros(allocation.shape[0] - 1),
                     bounds=list(zip(np.zeros_like(limits), limits)), method='highs')
    if not result.success:
        raise RuntimeError(f'thrust linear programme failed: {result.message}')
    return float(-result.fun / weight)


def authority(params: VehicleParameters, failed: Sequence[int] = (),
              efficiency: Sequence[float] | None = None) -> Authority:
    """The attainable-set figures of params at hover, with rotors `failed` (from 1) stopped."""
    allocation = thrust_allocation(params)
    limits = thrust_limits(params, failed, efficiency)
    weight = params.mass * params.gravity
    hover = np.array([weight, 0.0, 0.0, 0.0])
    acai = control_authority_index(allocation, limits, hover)
    weakened = params if efficiency is None else replace(params, rotor_efficiency=list(efficiency))
    level_hover_yaw = ControlAllocator(weakened, [k - 1 for k in failed]).yaw_torque_range()
    return Authority(tuple(sorted(failed)), acai, largest_thrust_to_weight(allocation, limits, weight),
                     acai > RELATIVE_TOLERANCE * weight, level_hover_yaw)


def failure_table(params: VehicleParameters, most_failed: int = 2) -> list[Authority]:
    """Authority with no rotor, every single rotor and (most_failed=2) every pair of rotors stopped."""
    rotors = range(1, params.rotor_count + 1)
    return [authority(params, failed) for count in range(most_failed + 1)
            for failed in itertools.combinations(rotors, count)]


def layout_tables(params: VehicleParameters, most_failed: int = 2) -> dict[str, list[Authority]]:
    """`failure_table` of params with each of LAYOUTS' spins (the rest of the vehicle as it is)."""
    return {name: failure_table(replace(params, rotor_directions=spins), most_failed)
            for name, spins in LAYOUTS.items()}
