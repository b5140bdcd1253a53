"""Newton–Euler dynamics of a multirotor: everything but the attitude coordinates.

`MultirotorModel` holds what both attitude models share (docs/equations.md); `model` adds the
quaternion and the Euler-angle kinematics:

    m ξ̈ = m g e3 + R (0, 0, -T) - c_d ξ̇            world NED
    I ω̇ + ḣ + ω × (I ω + h) = τ,  h = J_r Ω_r e3     body FRD
    τ_m ω̇_i = clamp(u_i, 0, ω_max) - ω_i             first-order motors

Ω_r = -Σ s_i ω_i is the rotors' net spin about z_B (s_i = +1 counter-clockwise seen from
above, so its momentum points up, -z in FRD); ḣ is the reaction torque of the rotors'
acceleration: spinning a counter-clockwise rotor up yaws the body clockwise seen from above.
With ideal motors (motor_time_constant 0) the speeds jump to the command at the start of a
step and ḣ is an impulse: the body's yaw rate then takes the jump of the rotors' momentum
(angular momentum about z_B is conserved over the instant), and no torque is integrated.
Rotor faults (VehicleParameters.rotor_failed, rotor_efficiency): a stopped motor's command
is 0, so its speed decays through the lag; a rotor's efficiency scales its thrust and drag
torque (not its momentum).

Quaternions are scalar-first (q0, q1, q2, q3), Hamilton, body-to-world; Euler angles are
ZYX (φ, θ, ψ). The interface both models offer is `step(state, command, dt)`: one fixed RK4
step, followed by the ground constraint. States are immutable `VehicleState` values; inside
a step the models work on flat lists of floats, which is several times faster than numpy
at this size.

Flat layout (the order `derivative` and `solve_ivp` see):
    [x, y, z, vx, vy, vz, <attitude>, p, q, r, ω_1 .. ω_n]
with <attitude> = q0..q3 (quaternion model, 13 + n values) or φ θ ψ (Euler model, 12 + n).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace

from hexa_common.core.rotations import (
    IDENTITY_QUATERNION,
    Matrix3,
    Quaternion,
    Vector3,
    quaternion_normalize,
    yaw_quaternion,
)
from hexa_common.core.vehicle import VehicleParameters, allocation_matrix
from hexa_dynamics.physics.aerodynamics import Aerodynamics
from hexa_dynamics.physics.state import (
    MAX_BODY_RATE,
    MAX_POSITION,
    MAX_SPEED,
    NonFiniteStateError,
    StateOutOfBoundsError,
    VehicleState,
    state_from_parts,
)

_ZERO3: Vector3 = (0.0, 0.0, 0.0)


class MultirotorModel:
    """The parts of the dynamics that do not depend on the attitude coordinates."""

    representation: str = ''
    attitude_size: int = 0

    def __init__(self, params: VehicleParameters | None = None, *, ground: bool = True) -> None:
        self.params = params if params is not None else VehicleParameters()
        self.ground = ground
        p = self.params
        self.rotor_count = p.rotor_count
        self.state_size = 9 + self.attitude_size + self.rotor_count
        self._omega_index = 6 + self.attitude_size
        self._rotor_index = self._omega_index + 3
        wrench = allocation_matrix(p).tolist()  # (T, τ_roll, τ_pitch, τ_yaw) per squared rotor speed
        # Row 0 is the thrust coefficient k for every rotor, so the efficiency-weighted sum of squares is taken
        # once and scaled by k. Per rotor: its efficiency, its roll, pitch and yaw torque per squared speed
        # (efficiency included), and its spin sign about z_B (FRD), for the gyroscopic momentum and ḣ.
        self._efficiency = p.efficiencies
        self._rotor_coefficients = tuple((e, e * c_roll, e * c_pitch, e * c_yaw, -float(d)) for e, c_roll, c_pitch,
                                         c_yaw, d in zip(self._efficiency, *wrench[1:4], p.rotor_directions))
        self._spin_signs = tuple(coefficients[4] for coefficients in self._rotor_coefficients)
        self._stopped = frozenset(p.stopped_rotors)
        self._k = k = p.thrust_coefficient
        self._inv_mass = 1.0 / p.mass
        self._k_over_mass = k / p.mass
        self._drag_over_mass = p.linear_drag / p.mass
        self._gravity = p.gravity
        self._rotor_inertia = p.rotor_inertia
        self._ixx, self._iyy, self._izz = p.inertia
        self._max_speed = p.max_rotor_speed
        self._inv_tau = 0.0 if p.motor_time_constant == 0.0 else 1.0 / p.motor_time_constant
        self._figures = (self._k_over_mass, self._drag_over_mass, self._gravity, self._rotor_inertia,
                         self._ixx, self._iyy, self._izz, self._inv_tau)  # read in one go by _rates
        self.air = Aerodynamics(p, self._omega_index)  # the air's terms, used only while a wind is given
        self._clamped_from: Sequence[float] | None = None  # the tuple `step` last clamped (immutable: clamps alike)
        self._clamped: tuple[float, ...] = ()  # and what it gave

    # -- states ---------------------------------------------------------------------------

    def initial_state(
        self,
        position: Sequence[float] = _ZERO3,
        quaternion: Sequence[float] = IDENTITY_QUATERNION,
        velocity: Sequence[float] = _ZERO3,
        angular_velocity: Sequence[float] = _ZERO3,
        rotor_speeds: Sequence[float] | None = None,
    ) -> VehicleState:
        """A state of this model, with the attitude given as a quaternion."""
        speeds = tuple(float(w) for w in rotor_speeds) if rotor_speeds is not None else (0.0,) * self.rotor_count
        if len(speeds) != self.rotor_count:
            raise ValueError(f'rotor_speeds must have {self.rotor_count} values, got {len(speeds)}')
        state = VehicleState(
            position=_vector3('position', position),
            velocity=_vector3('velocity', velocity),
            attitude=self._attitude_from_quaternion(quaternion_normalize(tuple(float(v) for v in quaternion))),
            angular_velocity=_vector3('angular_velocity', angular_velocity),
            rotor_speeds=speeds,
        )
        flat = self.to_flat(state)
        if not math.isfinite(sum(flat)):
            raise ValueError(f'initial state is not finite: {state!r}')
        return self._constrain(flat) if self.ground and state.position[2] >= 0.0 else state

    def to_flat(self, state: VehicleState) -> list[float]:
        return [*state.position, *state.velocity, *state.attitude, *state.angular_velocity, *state.rotor_speeds]

    def from_flat(self, y: Sequence[float], on_ground: bool = False) -> VehicleState:
        a, w = self._omega_index, self._rotor_index
        return state_from_parts((y[0], y[1], y[2]), (y[3], y[4], y[5]), tuple(y[6:a]), (y[a], y[a + 1], y[a + 2]),
                                tuple(y[w:]), on_ground=on_ground)

    def quaternion(self, state: VehicleState) -> Quaternion:
        raise NotImplementedError

    def euler(self, state: VehicleState) -> Vector3:
        raise NotImplementedError

    def rotation_matrix(self, state: VehicleState) -> Matrix3:
        raise NotImplementedError

    def _attitude_from_quaternion(self, q: Quaternion) -> tuple[float, ...]:
        raise NotImplementedError

    # -- dynamics -------------------------------------------------------------------------

    def clamp_command(self, command: Sequence[float]) -> tuple[float, ...]:
        """Rotor speed commands limited to what the motors can do, [0, max_rotor_speed]."""
        if len(command) != self.rotor_count:
            raise ValueError(f'command must have {self.rotor_count} rotor speeds, got {len(command)}')
        top, stopped = self._max_speed, self._stopped
        if not stopped:  # the usual case, without the index
            return tuple([0.0 if u < 0.0 else (top if u > top else float(u)) for u in command])
        return tuple(0.0 if u < 0.0 or i in stopped else (top if u > top else float(u)) for i, u in enumerate(command))

    def derivative(self, y: Sequence[float], command: Sequence[float], wind: Vector3 | None = None) -> list[float]:
        """dy/dt of the flat state for a clamped command (no ground contact); with `wind` (m/s, NED) the
        air's forces and moments too (`aerodynamics`), without it none (still air, unmodelled)."""
        raise NotImplementedError

    def _rates(self, y: Sequence[float], command: Sequence[float], b3: Vector3,
               attitude_rate: Sequence[float]) -> list[float]:
        """The whole dy/dt, given the attitude's kinematics: b3 = R e3 (the body z axis, down in FRD,
        in the world frame) and the attitude coordinates' rate. Built as one list: this runs four
        times a step."""
        k_over_mass, drag, gravity, j_r, ixx, iyy, izz, inv_tau = self._figures
        thrust = roll = pitch = yaw = spin = spin_up = 0.0
        rates = []
        for (e, c_roll, c_pitch, c_yaw, sign), w, u in zip(self._rotor_coefficients, y[self._rotor_index:], command):
            w2 = w * w
            thrust += e * w2
            roll += c_roll * w2
            pitch += c_pitch * w2
            yaw += c_yaw * w2
            spin += sign * w
            rate = (u - w) * inv_tau  # ideal motors (inv_tau 0): ±0, which no sum below can tell from 0
            rates.append(rate)
            spin_up += sign * rate  # for ḣ_z: the reaction torque of the rotors' acceleration
        spin_up *= j_r
        f = thrust * k_over_mass
        oi = self._omega_index
        wx, wy, wz = y[oi], y[oi + 1], y[oi + 2]
        # Angular momentum of the body plus the rotors' net spin (docs/equations.md, "Rotation").
        hx, hy, hz = ixx * wx, iyy * wy, izz * wz + j_r * spin
        return [y[3], y[4], y[5], -f * b3[0] - drag * y[3], -f * b3[1] - drag * y[4], gravity - f * b3[2] - drag * y[5],
                *attitude_rate, (roll - (wy * hz - wz * hy)) / ixx, (pitch - (wz * hx - wx * hz)) / iyy,
                (yaw - spin_up - (wx * hy - wy * hx)) / izz, *rates]

    def step(self, state: VehicleState, command: Sequence[float], dt: float,
             wind: Vector3 | None = None) -> VehicleState:
        """Advance one fixed RK4 step of dt seconds under a constant rotor speed command; `wind` (m/s, NED),
        held over the step, models the air (None: still air, unmodelled, the paper's model)."""
        if command is not self._clamped_from or type(command) is not tuple:  # a loop passes one tuple: clamped once
            self._clamped, self._clamped_from = self.clamp_command(command), command
        u = self._clamped
        return self.step_inputs(state, u, u, u, dt, wind=wind)

    def step_inputs(self, state: VehicleState, start: Sequence[float], middle: Sequence[float],
                    end: Sequence[float], dt: float, *, wind: Vector3 | None = None) -> VehicleState:
        """One RK4 step with the (clamped) command sampled at t, t + dt/2 and t + dt.

        For a command that varies within the step, as an open-loop schedule does; with all
        three equal it is `step`.
        """
        if not dt > 0.0 or not math.isfinite(dt):
            raise ValueError(f'dt must be a positive finite number of seconds, got {dt!r}')
        y = self.to_flat(state)
        if self._inv_tau == 0.0:
            # Ideal motors jump to the command; the body takes the jump of their momentum about z_B.
            wi = self._rotor_index
            jump = sum(sign * (u - w) for sign, u, w in zip(self._spin_signs, start, y[wi:]))
            y[self._omega_index + 2] -= self._rotor_inertia * jump / self._izz
            y[wi:] = start
        f = self.derivative
        k1 = f(y, start, wind)
        half = 0.5 * dt
        k2 = f([a + half * b for a, b in zip(y, k1)], middle, wind)
        k3 = f([a + half * b for a, b in zip(y, k2)], middle, wind)
        k4 = f([a + dt * b for a, b in zip(y, k3)], end, wind)
        sixth = dt / 6.0
        y_next = [
            a + sixth * (b1 + 2.0 * (b2 + b3) + b4) for a, b1, b2, b3, b4 in zip(y, k1, k2, k3, k4)
        ]
        return self.finish_step(state, y_next)

    def finish_step(self, previous: VehicleState, y: list[float]) -> VehicleState:
        """Checks, normalisation, motor limits and ground contact after any integrator step."""
        if not math.isfinite(sum(y)):
            raise NonFiniteStateError(f'integration produced a non-finite state from {previous!r}')
        oi, x, v, w = self._omega_index, MAX_POSITION, MAX_SPEED, MAX_BODY_RATE
        if not (-x <= y[0] <= x and -x <= y[1] <= x and -x <= y[2] <= x and -v <= y[3] <= v and -v <= y[4] <= v
                and -v <= y[5] <= v and -w <= y[oi] <= w and -w <= y[oi + 1] <= w and -w <= y[oi + 2] <= w):
            raise StateOutOfBoundsError(
                f'integration left the physical bounds (|position| {MAX_POSITION:g} m, |velocity| {MAX_SPEED:g} m/s, '
                f'|body rate| {MAX_BODY_RATE:g} rad/s per axis): position {y[0:3]}, velocity {y[3:6]}, '
                f'body rate {y[oi:oi + 3]}')
        self.normalize_attitude(y)
        wi, top = self._rotor_index, self._max_speed
        rotors = y[wi:]
        if min(rotors) < 0.0 or max(rotors) > top:  # rarely: the lag runs toward a command within them
            rotors = [0.0 if w < 0.0 else (top if w > top else w) for w in rotors]
        if self.ground and y[2] >= 0.0:
            y[wi:] = rotors
            return self._constrain(y)
        return state_from_parts((y[0], y[1], y[2]), (y[3], y[4], y[5]), tuple(y[6:oi]), (y[oi], y[oi + 1], y[oi + 2]),
                                tuple(rotors))

    def normalize_attitude(self, y: list[float]) -> None:
        """Project the attitude back onto its manifold after a step."""

    def _constrain(self, y: list[float]) -> VehicleState:
        """Ground contact: the vehicle sits level on z = 0 and stops moving.

        A touchdown stops vertical and angular motion; the ground is also taken as sticky,
        so horizontal motion stops too, and the vehicle settles level at its current yaw.
        """
        state = self.from_flat(y)
        yaw = self.euler(state)[2]
        return replace(
            state,
            position=(y[0], y[1], 0.0),
            velocity=_ZERO3,
            attitude=self._attitude_from_quaternion(yaw_quaternion(yaw)),
            angular_velocity=_ZERO3,
            on_ground=True,
        )

    def collective_thrust(self, rotor_speeds: Sequence[float]) -> float:
        """Total rotor thrust, N: row 0 of the allocation matrix (k per rotor) times the squared speeds,
        each rotor's share weighted by its efficiency."""
        return self._k * sum(e * w * w for e, w in zip(self._efficiency, rotor_speeds))

    def specific_force(self, state: VehicleState, wind: Vector3 | None = None) -> Vector3:
        """What an accelerometer at the centre of mass reads, body FRD, m/s²: thrust and drag over mass; on the
        ground the normal force cancels gravity (at rest it reads -g along z_B, up). With `wind` (m/s, NED) in
        flight, R^T (v' - g e3): the body's whole acceleration less gravity, the air's forces in it."""
        p = self.params
        r = self.rotation_matrix(state)
        if wind is not None and not state.on_ground:
            rates = self.derivative(self.to_flat(state), state.rotor_speeds, wind)
            ax, ay, az = rates[3], rates[4], rates[5] - p.gravity
            return tuple(r[0][i] * ax + r[1][i] * ay + r[2][i] * az for i in range(3))  # type: ignore[return-value]
        b3 = (r[0][2], r[1][2], r[2][2])
        f = self.collective_thrust(state.rotor_speeds) * self._inv_mass
        drag = p.linear_drag * self._inv_mass
        world = [-f * b3[i] - drag * state.velocity[i] for i in range(3)]
        if state.on_ground and f * b3[2] > -p.gravity:
            # The ground pushes back whatever net downward force the rotors leave.
            world[2] = -p.gravity
        return (
            r[0][0] * world[0] + r[1][0] * world[1] + r[2][0] * world[2],
            r[0][1] * world[0] + r[1][1] * world[1] + r[2][1] * world[2],
            r[0][2] * world[0] + r[1][2] * world[1] + r[2][2] * world[2],
        )


def _vector3(name: str, value: Sequence[float]) -> Vector3:
    if len(value) != 3:
        raise ValueError(f'{name} must have 3 values, got {len(value)}')
    return (float(value[0]), float(value[1]), float(value[2]))
