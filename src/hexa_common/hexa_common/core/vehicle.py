"""Vehicle parameters: the figures every model, controller and node shares.

The defaults are the AscTec Firefly as RotorS models it (docs/equations.md, "The vehicle figures").
Rotor geometry follows the interface contract: rotors are numbered counter-clockwise seen
from above, rotor 1 on the front-left arm 30 degrees left of the nose, and spin directions
alternate, rotor 1 counter-clockwise seen from above.

Angles here are azimuths measured from the nose, positive counter-clockwise seen from above
(towards the left arm). The physics core works in FRD, where that left arm has a negative y.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from dataclasses import dataclass, fields, replace
from typing import Any

import numpy as np

from hexa_common.core.exact_linear_algebra import pseudo_inverse
from hexa_common.core.parameter_spec import check_described, described

ROTOR_COUNT_DEFAULT = 6

# A rigid body's principal moments obey Ixx + Iyy >= Izz (and permutations). The Firefly
# figures that RotorS publishes, which the interface fixes as defaults, break it by 21 %
# (0.0347563 + 0.0458929 = 0.0806 < 0.0977), so the check allows that much and no more:
# an inertia further off than this is a typo, not a lumped model.
INERTIA_TRIANGLE_TOLERANCE = 0.25
AERO_LIMIT = 1.0  # kg/m for body_drag, N m s/rad for rate_damping, per axis


def _default_rotor_angles() -> tuple[float, ...]:
    return tuple(math.radians(30.0 + 60.0 * i) for i in range(ROTOR_COUNT_DEFAULT))


def _default_rotor_directions() -> tuple[int, ...]:
    return tuple(1 if i % 2 == 0 else -1 for i in range(ROTOR_COUNT_DEFAULT))


@dataclass(frozen=True)
class VehicleParameters:
    """Physical figures of one multirotor, validated on construction."""

    mass: float = described(1.5, 'Vehicle mass, kg.', positive=True)  # kg
    inertia: tuple[float, float, float] = described(
        (0.0347563, 0.0458929, 0.0977), 'Principal moments of inertia [Ixx, Iyy, Izz] in the body frame, kg m^2.'
    )  # kg m²
    arm_length: float = described(0.215, 'Distance from the centre of mass to each rotor hub, m.', positive=True)  # m
    rotor_angles: tuple[float, ...] = described(
        description='Rotor azimuths from the nose, counter-clockwise seen from above, one per rotor, rad.',
        factory=_default_rotor_angles, read_only=True,
    )  # rad
    rotor_directions: tuple[int, ...] = described(
        description='Spin of each rotor: +1 counter-clockwise seen from above, -1 clockwise.',
        factory=_default_rotor_directions, read_only=True,
    )  # +1 / -1
    thrust_coefficient: float = described(8.54858e-06, 'Rotor thrust per squared speed, N/(rad/s)^2.', positive=True)
    moment_constant: float = described(0.016, 'Rotor drag torque per unit thrust, m.', minimum=0.0)  # m
    motor_time_constant: float = described(
        0.025, 'First-order motor lag, s; 0 makes the motors ideal.', minimum=0.0, maximum=10.0
    )  # s
    max_rotor_speed: float = described(838.0, 'Highest rotor speed the motors reach, rad/s.', positive=True)  # rad/s
    rotor_inertia: float = described(
        1.6677e-05, 'Rotor moment of inertia about its axis (gyroscopic term), kg m^2.', minimum=0.0
    )  # kg m²
    gravity: float = described(9.81, 'Gravitational acceleration, m/s^2.', minimum=0.0, maximum=100.0)  # m/s²
    linear_drag: float = described(
        0.0, 'Isotropic linear drag: force = -linear_drag * velocity, N/(m/s).', minimum=0.0
    )  # N/(m/s)
    # Aerodynamics: felt only in a world whose air is modelled (hexa_dynamics.physics.wind); with still
    # air unmodelled the model is the paper's, whatever these say (docs/equations.md, "Air"). The
    # Firefly's: RotorS's rotor drag and rolling moment coefficients (firefly.xacro); the body drag
    # ½ ρ C_d A of RotorS's 0.1 x 0.1 x 0.16 m body box, C_d 1.05 (a cube), ρ 1.225 kg/m³; no rate
    # damping of its own (RotorS has none; the rotor drag at the hubs damps the body's rotation).
    body_drag: tuple[float, float, float] = described(
        (0.0103, 0.0103, 0.0064), 'Quadratic drag of the body per body axis [x, y, z]: force = -c_i |v_a| v_a,i with '
        'v_a the airspeed in the body frame, kg/m.',
    )  # kg/m
    rotor_drag_coefficient: float = described(
        8.06428e-05, 'Rotor drag (H-force): -k_d * rotor speed * airspeed in the rotor plane, per rotor, '
        'N/((rad/s)(m/s)).',
        minimum=0.0, maximum=0.01,
    )  # N/((rad/s)(m/s))
    rolling_moment_coefficient: float = described(
        1e-06, 'Rolling moment of a rotor in edgewise flow: -c * rotor speed * direction * airspeed in the rotor '
        'plane, N m/((rad/s)(m/s)).', minimum=0.0, maximum=0.01,
    )  # N m/((rad/s)(m/s))
    rate_damping: tuple[float, float, float] = described(
        (0.0, 0.0, 0.0), 'Body-rate damping torque per body axis [x, y, z]: -d_i * body rate, N m s/rad.',
    )  # N m s/rad
    rotor_failed: tuple[bool, ...] = described(
        (), 'Stopped motors, one true/false per rotor ([] = none): a stopped motor spins down through its lag '
        'to 0 whatever is commanded; a controller told of it allocates around it.',
    )
    rotor_efficiency: tuple[float, ...] = described(
        (), 'Share of its thrust and drag torque that each spinning rotor still delivers (a damaged propeller), '
        'one value in [0, 1] per rotor ([] = all 1).',
    )  # 1

    def __post_init__(self) -> None:
        # Accept lists (from YAML or ROS parameters) but store immutable tuples.
        object.__setattr__(self, 'inertia', _as_floats('inertia', self.inertia))
        object.__setattr__(self, 'rotor_angles', _as_floats('rotor_angles', self.rotor_angles))
        directions = tuple(_as_direction(v) for v in _as_sequence('rotor_directions', self.rotor_directions))
        object.__setattr__(self, 'rotor_directions', directions)
        failed = _as_sequence('rotor_failed', self.rotor_failed)
        if not all(isinstance(v, (bool, np.bool_)) for v in failed):
            raise ValueError(f'rotor_failed must hold true or false per rotor, got {failed!r}')
        object.__setattr__(self, 'rotor_failed', tuple(bool(v) for v in failed))
        object.__setattr__(self, 'rotor_efficiency', _as_floats('rotor_efficiency', self.rotor_efficiency))
        for name in ('body_drag', 'rate_damping'):
            values = _as_floats(name, getattr(self, name))
            # At most 1 (kg/m, N m s/rad): for a vehicle of a kilogram or more the fastest time constants that
            # leaves, m / (2 c v) at 60 m/s of airspeed and I / d, stay above ten 1 ms steps; a Firefly's figures
            # are a hundred times smaller. (A lighter, draggier vehicle must fly a faster physics_rate.)
            if len(values) != 3 or not all(math.isfinite(v) and 0.0 <= v <= AERO_LIMIT for v in values):
                raise ValueError(f'{name} must be three numbers in [0, {AERO_LIMIT:g}] [x, y, z], got {values!r}')
            object.__setattr__(self, name, values)
        check_described(self)
        self._validate()
        self._validate_faults()

    def _validate(self) -> None:
        if len(self.inertia) != 3 or not all(math.isfinite(v) for v in self.inertia):
            raise ValueError(f'inertia must be three finite numbers [Ixx, Iyy, Izz], got {self.inertia!r}')
        if min(self.inertia) <= 0.0:
            raise ValueError(f'inertia must be positive definite, got {self.inertia!r}')
        ixx, iyy, izz = self.inertia
        slack = 1.0 + INERTIA_TRIANGLE_TOLERANCE
        if (ixx + iyy) * slack < izz or (iyy + izz) * slack < ixx or (izz + ixx) * slack < iyy:
            raise ValueError(
                f'inertia breaks the triangle inequality (Ixx + Iyy >= Izz and its permutations, '
                f'within {INERTIA_TRIANGLE_TOLERANCE:.0%}), got {self.inertia!r}'
            )
        if len(self.rotor_angles) < 4 or not all(math.isfinite(a) for a in self.rotor_angles):
            raise ValueError(f'rotor_angles must hold at least four finite angles, got {self.rotor_angles!r}')
        if len(self.rotor_directions) != len(self.rotor_angles):
            raise ValueError(
                f'rotor_directions must have one entry per rotor ({len(self.rotor_angles)}), '
                f'got {len(self.rotor_directions)}'
            )
        if np.linalg.matrix_rank(allocation_matrix(self)) < 4:
            raise ValueError(
                'rotor_angles/rotor_directions: the allocation matrix is not full rank, so thrust, roll, '
                'pitch and yaw cannot be commanded independently'
            )

    def _validate_faults(self) -> None:
        for name in ('rotor_failed', 'rotor_efficiency'):
            values = getattr(self, name)
            if values and len(values) != self.rotor_count:
                raise ValueError(f'{name} must be empty or have one entry per rotor ({self.rotor_count}), '
                                 f'got {len(values)}')
        if not all(math.isfinite(v) and 0.0 <= v <= 1.0 for v in self.rotor_efficiency):
            raise ValueError(f'rotor_efficiency must be in [0, 1] for every rotor, got {self.rotor_efficiency!r}')

    @property
    def stopped_rotors(self) -> tuple[int, ...]:
        """Indices (from 0) of the rotors whose motors have stopped."""
        return tuple(i for i, failed in enumerate(self.rotor_failed) if failed)

    @property
    def efficiencies(self) -> tuple[float, ...]:
        """Each rotor's share of its healthy thrust and drag torque, 1.0 when healthy."""
        return self.rotor_efficiency or (1.0,) * self.rotor_count

    def healthy(self) -> VehicleParameters:
        """The same vehicle with no fault: what its geometry and robot model depend on."""
        return replace(self, rotor_failed=(), rotor_efficiency=()) if self.rotor_failed or self.rotor_efficiency \
            else self

    def fault_text(self) -> str:
        """The active faults, e.g. 'rotor 3 stopped, rotor 5 at 60 %'; '' when there are none."""
        faults = [f'rotor {i + 1} stopped' for i in self.stopped_rotors]
        faults += [f'rotor {i + 1} at {100 * e:.0f} %' for i, e in enumerate(self.efficiencies)
                   if e < 1.0 and i not in self.stopped_rotors]
        return ', '.join(faults)

    @property
    def rotor_count(self) -> int:
        return len(self.rotor_angles)

    @functools.cached_property
    def rotor_names(self) -> tuple[str, ...]:
        """'rotor_1' ... in rotor order. Cached: the world checks every command's names against them."""
        return tuple(f'rotor_{i + 1}' for i in range(self.rotor_count))

    @property
    def weight(self) -> float:
        """Gravity force on the vehicle, N."""
        return self.mass * self.gravity

    def rotor_thrust(self, speed: float) -> float:
        """Thrust of one rotor at a speed, N: f = k ω², the rotor law every module uses."""
        return self.thrust_coefficient * speed * speed

    def rotor_speed_for_thrust(self, thrust: float) -> float:
        """The rotor speed that gives a thrust (>= 0), rad/s: the inverse of `rotor_thrust`."""
        return math.sqrt(thrust / self.thrust_coefficient)

    @property
    def hover_rotor_speed(self) -> float:
        """Rotor speed at which equal rotors carry the weight, rad/s."""
        return self.rotor_speed_for_thrust(self.weight / self.rotor_count)

    @property
    def max_thrust(self) -> float:
        """Thrust of all rotors at their maximum speed, N."""
        return self.rotor_count * self.rotor_thrust(self.max_rotor_speed)

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any]) -> VehicleParameters:
        """Build from a mapping (a YAML section or ROS parameters), ignoring keys that are not fields."""
        names = {f.name for f in fields(cls)}
        return cls(**{k: v for k, v in values.items() if k in names})


def allocation_matrix(params: VehicleParameters) -> np.ndarray:
    """Map squared rotor speeds to (T, τ_roll, τ_pitch, τ_yaw), FRD body frame.

    Row 0 is collective thrust along -z_B (k per rotor, as `rotor_thrust` says); rows 1-3 are
    torques about x_B, y_B, z_B.
    A counter-clockwise rotor (seen from above) drags the body clockwise seen from above,
    which is +z in FRD, hence +direction in the yaw row.
    """
    k = params.thrust_coefficient
    columns = []
    # A thrust f along -z_B at hub r gives the torque r x (0, 0, -f) = f (-r_y, r_x, 0).
    for (x, y, _), direction in zip(rotor_hub_positions(params), params.rotor_directions):
        columns.append((k, -k * y, k * x, k * params.moment_constant * direction))
    return np.array(columns, dtype=float).T


def rotor_hub_positions(params: VehicleParameters) -> tuple[tuple[float, float, float], ...]:
    """Each rotor hub's position in the FRD body frame, m: on its arm, in the plane of the centre of mass."""
    return tuple((params.arm_length * math.cos(a), -params.arm_length * math.sin(a), 0.0)
                 for a in params.rotor_angles)


def allocation_pseudo_inverse(params: VehicleParameters) -> np.ndarray:
    """Minimum-norm squared rotor speeds for a wrench (T, τ_roll, τ_pitch, τ_yaw); the same bits on any CPU
    (`exact_linear_algebra`)."""
    return np.array(pseudo_inverse(allocation_matrix(params).tolist()))


def _as_sequence(name: str, value: Any) -> tuple:
    if isinstance(value, (str, bytes)) or not hasattr(value, '__iter__'):
        raise ValueError(f'{name} must be a list, got {value!r}')
    return tuple(value)


def _as_floats(name: str, value: Any) -> tuple[float, ...]:
    try:
        return tuple(float(v) for v in _as_sequence(name, value))
    except (TypeError, ValueError):
        raise ValueError(f'{name} must be a list of numbers, got {value!r}') from None


def _as_direction(value: Any) -> int:
    if value in (1, -1) and not isinstance(value, bool):
        return int(value)
    raise ValueError(f'rotor_directions entries must be +1 (CCW seen from above) or -1, got {value!r}')


def load_vehicle_file(path: str) -> VehicleParameters:
    """Read vehicle figures from a ROS 2 parameter file (the `/**` section, or the only node).

    Keys that are not vehicle fields (rates, frames, gains) are ignored, so one file can
    carry a whole node's parameters.
    """
    import yaml  # Imported here so the core stays importable without PyYAML.

    with open(path, encoding='utf-8') as stream:
        document = yaml.safe_load(stream)
    if not isinstance(document, dict) or not document:
        raise ValueError(f'{path}: expected a ROS 2 parameter file with a ros__parameters section')
    section = document.get('/**', next(iter(document.values())))
    values = section.get('ros__parameters') if isinstance(section, dict) else None
    if not isinstance(values, dict):
        raise ValueError(f'{path}: no ros__parameters section found')
    return VehicleParameters.from_mapping(values)
