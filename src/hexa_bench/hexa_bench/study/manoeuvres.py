"""The manoeuvres the study integrates: an initial state and a rotor-command schedule each.

Frames are the physics core's (world NED, body FRD, scalar-first quaternions). The prescribed
loop has a closed-form attitude, `loop_reference`, that the study checks both models against.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

from hexa_common.core.rotations import euler_to_quaternion, quaternion_exp, quaternion_multiply
from hexa_common.core.vehicle import VehicleParameters
from hexa_dynamics.physics.rigid_body import MultirotorModel
from hexa_dynamics.physics.state import VehicleState


@dataclass(frozen=True)
class Schedule:
    """Rotor speed commands u_i(t) = base_i + Σ_j gains[i][j] sin(frequencies[j] t + phases[j]), rad/s.

    One form, evaluated term by term in the same order by the Python runs (`__call__`) and by
    the compiled kernel (`scheduled_command` in hexa_dynamics/physics/rk4_kernels.c), so both
    implementations of the study fly the same commands to the last bit.
    """

    base: tuple[float, ...]  # rad/s, per rotor
    gains: tuple[tuple[float, ...], ...] = ()  # rad/s, per rotor and wave ((): no waves)
    frequencies: tuple[float, ...] = ()  # rad/s, per wave
    phases: tuple[float, ...] = ()  # rad, per wave

    def __call__(self, t: float) -> list[float]:
        sines = [math.sin(w * t + p) for w, p in zip(self.frequencies, self.phases)]
        commands = []
        for i, base in enumerate(self.base):
            u = base
            for gain, sine in zip(self.gains[i] if self.gains else (), sines):
                u += gain * sine
            commands.append(u)
        return commands

    @classmethod
    def constant(cls, speeds: Sequence[float]) -> Schedule:
        return cls(tuple(float(w) for w in speeds))


@dataclass(frozen=True)
class Manoeuvre:
    """An initial state and a rotor-command schedule over [0, duration]."""

    name: str
    description: str
    duration: float  # s
    params: VehicleParameters
    start_position: tuple[float, float, float]  # m, NED
    start_quaternion: tuple[float, float, float, float]
    start_rate: tuple[float, float, float]  # rad/s, FRD
    command: Schedule = field(repr=False)
    rotor_speeds: tuple[float, ...] = ()

    def initial_state(self, model: MultirotorModel) -> VehicleState:
        return model.initial_state(position=self.start_position, quaternion=self.start_quaternion,
                                   angular_velocity=self.start_rate, rotor_speeds=self.rotor_speeds or None)


def ordinary_flight(params: VehicleParameters | None = None) -> Manoeuvre:
    """A climbing, banking, yawing flight that stays below 15° of tilt."""
    params = params or VehicleParameters()
    hover = params.hover_rotor_speed
    sides = [math.copysign(1.0, math.sin(a)) for a in params.rotor_angles]
    fronts = [math.cos(a) for a in params.rotor_angles]
    # Roll 1 % at 2 rad/s, pitch 0.6 % at 1.3 rad/s, yaw 2 % at 0.9 rad/s (a cosine), on 2 % more than hover.
    command = Schedule(
        base=tuple(hover * 1.02 for _ in sides),
        gains=tuple((hover * 0.01 * s, hover * 0.006 * f, hover * 0.02 * d)
                    for s, f, d in zip(sides, fronts, params.rotor_directions)),
        frequencies=(2.0, 1.3, 0.9), phases=(0.0, 0.5, 0.5 * math.pi))
    return Manoeuvre('ordinary', 'open-loop climb with gentle roll, pitch and yaw commands, tilt below 15°',
                     4.0, params, (0.0, 0.0, -10.0), (1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0), command,
                     (hover,) * params.rotor_count)


def pitch_over(params: VehicleParameters | None = None) -> Manoeuvre:
    """The full dynamics pitching nose-up over the top: front rotors faster, nothing else."""
    params = params or VehicleParameters()
    hover = params.hover_rotor_speed
    command = Schedule.constant([hover * (1.0 + 0.04 * math.cos(a)) for a in params.rotor_angles])
    return Manoeuvre('pitch_over', 'open-loop pitch-up over the top by the full dynamics (front rotors +4 %)',
                     2.0, params, (0.0, 0.0, -50.0), (1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0),
                     command, (hover,) * params.rotor_count)


# The prescribed-rate loop: pitch and yaw body rates, started at the roll that makes the
# rotation axis horizontal, so the nose sweeps a vertical circle straight through 90° pitch.
LOOP_RATE = (0.0, 2.0, 0.5)
LOOP_START = euler_to_quaternion((-math.atan2(0.5, 2.0), 0.0, 0.0))


def prescribed_loop() -> Manoeuvre:
    """Torque-free spin of a spherical body: constant body rate, closed-form attitude."""
    params = VehicleParameters(inertia=(0.05, 0.05, 0.05), gravity=0.0)
    return Manoeuvre('prescribed_loop', 'constant body rate (0, 2, 0.5) rad/s through 90° pitch, no forces',
                     2.0, params, (0.0, 0.0, -10.0), LOOP_START, LOOP_RATE,
                     Schedule.constant([0.0] * params.rotor_count))


def loop_reference(t: float) -> tuple[float, float, float, float]:
    """Closed-form attitude of the prescribed loop: q0 ⊗ exp(ω t / 2)."""
    return quaternion_multiply(LOOP_START, quaternion_exp(tuple(w * t for w in LOOP_RATE)))
