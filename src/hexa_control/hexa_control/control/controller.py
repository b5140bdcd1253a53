"""Cascaded hexacopter controller: position and altitude, attitude, body rates, allocation.

Pure Python, no ROS. Frames are the physics core's: world NED, body FRD, quaternions
scalar-first (q0, q1, q2, q3), body-to-world. The interface is
`controller.update(state, setpoint, dt)`, the same shape as `model.step`, so the bench
and tests fly it without ROS.

    position P -> velocity setpoint (limited) -> velocity PI -> horizontal acceleration
                  -> thrust direction (tilt capped), with yaw
    altitude P -> climb-rate setpoint (limited) -> climb PI -> vertical acceleration
                  -> collective thrust, tilt-compensated
    attitude (quaternion error, short way)   -> body-rate setpoint (P, rate-limited)
    rate PID      -> angular acceleration    -> torques (with the ω × Iω term)
    allocation    -> rotor thrusts -> rotor speeds

The attitude error is a quaternion all the way down: there is no Euler angle anywhere,
so nothing is singular at ±90° pitch and nothing wraps at ±180° yaw.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from hexa_common.core.parameter_spec import check_described, described
from hexa_common.core.rotations import (
    Quaternion,
    Vector3,
    heading,
    quaternion_conjugate,
    quaternion_log,
    quaternion_multiply,
    quaternion_to_rotation_matrix,
    rotate,
    rotation_matrix_to_quaternion,
)
from hexa_common.core.vehicle import VehicleParameters
from hexa_control.control.allocation import Allocation, ControlAllocator
from hexa_control.control.interfaces import ControlOutput, FlightState, Setpoint
from hexa_control.control.pid import Pid, PidGains

MODES = ('position', 'attitude')


@dataclass(frozen=True)
class ControllerGains:
    """Gains and limits of every loop; one ROS parameter per field."""

    position_kp: float = described(1.6, 'Horizontal position P: velocity setpoint per metre of error, 1/s.',
                                   minimum=0.0, maximum=100.0)
    position_ki: float = described(0.3, 'Horizontal position I, 1/s^2.', minimum=0.0, maximum=100.0)
    max_speed: float = described(3.0, 'Horizontal velocity setpoint limit, m/s.', minimum=0.1, maximum=50.0)
    velocity_kp: float = described(4.5, 'Horizontal velocity P: acceleration per m/s of error, 1/s.',
                                   minimum=0.0, maximum=100.0)
    altitude_kp: float = described(2.0, 'Altitude P: climb-rate setpoint per metre of error, 1/s.',
                                   minimum=0.0, maximum=100.0)
    altitude_ki: float = described(1.0, 'Altitude I, 1/s^2.', minimum=0.0, maximum=100.0)
    max_climb_rate: float = described(2.0, 'Climb and descent rate limit, m/s.', minimum=0.1, maximum=50.0)
    climb_kp: float = described(6.0, 'Vertical velocity P: acceleration per m/s of error, 1/s.',
                                minimum=0.0, maximum=100.0)
    integral_zone: float = described(0.15, 'Position and altitude integrate only within this error, m.',
                                     minimum=0.001, maximum=100.0)
    max_tilt: float = described(0.6, 'Largest tilt the position loop may ask for, rad.', minimum=0.05, maximum=1.4)
    max_vertical_acceleration: float = described(6.0, 'Limit of the altitude loop output, m/s^2.', minimum=0.1,
                                                 maximum=50.0)
    attitude_kp: float = described(8.0, 'Roll and pitch attitude P: body rate per radian of error, 1/s.',
                                   minimum=0.0, maximum=100.0)
    yaw_kp: float = described(3.0, 'Yaw attitude P near the setpoint, 1/s.', minimum=0.0, maximum=100.0)
    yaw_acceleration: float = described(1.8, 'Yaw deceleration the square-root yaw law plans with, rad/s^2.',
                                        minimum=0.01, maximum=100.0)
    max_rate: float = described(10.0, 'Roll and pitch body-rate limit, rad/s.', minimum=0.1, maximum=50.0)
    max_yaw_rate: float = described(2.0, 'Yaw body-rate limit, rad/s.', minimum=0.1, maximum=50.0)
    rate_kp: float = described(25.0, 'Roll and pitch rate P: angular acceleration per rad/s of error, 1/s.',
                               minimum=0.0, maximum=1000.0)
    rate_ki: float = described(10.0, 'Roll and pitch rate I, 1/s^2.', minimum=0.0, maximum=1000.0)
    rate_kd: float = described(0.2, 'Roll and pitch rate D (on the measurement).', minimum=0.0, maximum=10.0)
    yaw_rate_kp: float = described(6.0, 'Yaw rate P, 1/s.', minimum=0.0, maximum=1000.0)
    yaw_rate_ki: float = described(2.0, 'Yaw rate I, 1/s^2.', minimum=0.0, maximum=1000.0)
    max_angular_acceleration: float = described(80.0, 'Roll and pitch angular acceleration limit, rad/s^2.',
                                                minimum=0.1, maximum=10000.0)
    max_yaw_acceleration: float = described(10.0, 'Yaw angular acceleration limit, rad/s^2.', minimum=0.1,
                                            maximum=10000.0)
    ground_tolerance: float = described(0.02, 'Below this altitude, with a setpoint no higher, the vehicle idles, m.',
                                        minimum=0.0, maximum=10.0)
    outer_integral_fraction: float = described(
        0.5, 'I-term limit of the position, altitude and yaw-rate loops, as a fraction of their output limit.',
        minimum=0.0, maximum=1.0)
    rate_integral_fraction: float = described(
        0.3, 'I-term limit of the roll and pitch rate loops, as a fraction of max_angular_acceleration.',
        minimum=0.0, maximum=1.0)
    rate_derivative_cutoff: float = described(
        40.0, 'Low-pass cutoff of the roll and pitch rate D term, Hz.', minimum=1.0, maximum=1000.0)  # Hz
    tilt_compensation_cos: float = described(
        0.5, 'Down to this cos(tilt) (0.5: 60 deg) thrust is divided by cos(tilt) to hold altitude; further over '
        '(a flip) it fades linearly in cos(tilt), continuously, to the inverted_thrust floor.',
        minimum=0.05, maximum=1.0)
    inverted_thrust: float = described(
        0.3, 'Least thrust past tilt_compensation_cos, as a fraction of the weight, so an inverted vehicle does '
        'not drive itself into the ground.', minimum=0.0, maximum=1.0)

    def __post_init__(self) -> None:
        check_described(self)


class CascadedController:
    """Position/altitude, attitude and rate loops with hexacopter allocation."""

    def __init__(self, vehicle: VehicleParameters, gains: ControllerGains | None = None,
                 failed: Sequence[int] = ()) -> None:
        self.vehicle = vehicle
        self.allocator = ControlAllocator(vehicle, failed)
        self.configure(gains if gains is not None else ControllerGains())

    def set_failed_rotors(self, failed: Sequence[int]) -> None:
        """Mix around these stopped rotors (indices from 0) from now on; the loops keep their state."""
        self.allocator = ControlAllocator(self.vehicle, failed)

    def configure(self, gains: ControllerGains) -> None:
        """New gains; the loops restart from zero integrators."""
        self.gains = g = gains
        horizontal_limit = self.vehicle.gravity * math.tan(g.max_tilt)
        # The outer PI loops set velocities, P loops on velocity give accelerations. Limiting
        # the velocity setpoint keeps a far setpoint from winding anything up, and the
        # integrators only work near the setpoint, where they remove model error.
        outer = g.outer_integral_fraction
        position = PidGains(g.position_kp, g.position_ki, output_limit=g.max_speed,
                            integral_limit=outer * g.max_speed, integral_zone=g.integral_zone)
        velocity = PidGains(g.velocity_kp, output_limit=horizontal_limit)
        self._position = (Pid(position), Pid(position))
        self._velocity = (Pid(velocity), Pid(velocity))
        self._altitude = Pid(PidGains(g.altitude_kp, g.altitude_ki, output_limit=g.max_climb_rate,
                                      integral_limit=outer * g.max_climb_rate, integral_zone=g.integral_zone))
        self._climb = Pid(PidGains(g.climb_kp, output_limit=g.max_vertical_acceleration))
        rate = PidGains(g.rate_kp, g.rate_ki, g.rate_kd, output_limit=g.max_angular_acceleration,
                        integral_limit=g.rate_integral_fraction * g.max_angular_acceleration,
                        derivative_cutoff=g.rate_derivative_cutoff)
        self._rates = (Pid(rate), Pid(rate), Pid(PidGains(
            g.yaw_rate_kp, g.yaw_rate_ki, 0.0, output_limit=g.max_yaw_acceleration,
            integral_limit=outer * g.max_yaw_acceleration)))
        # Every loop, and those with an I term (the diagnostics' order): made once here, not every update.
        self._all_loops = (*self._position, *self._velocity, self._altitude, self._climb, *self._rates)
        self._integrating = (*self._position, self._altitude, *self._rates)
        self._last_allocation: Allocation | None = None
        self._horizontal_limited = False

    def reset(self) -> None:
        for pid in self._all_loops:
            pid.reset()
        self._last_allocation = None

    def update(self, state: FlightState, setpoint: Setpoint, dt: float) -> ControlOutput:
        """Rotor speeds for this state and setpoint; dt is the time since the last update, s."""
        g, vehicle = self.gains, self.vehicle
        altitude, target_altitude = -state.position[2], -setpoint.position[2]
        if altitude <= g.ground_tolerance and target_altitude <= g.ground_tolerance:
            self.reset()
            return ControlOutput((0.0,) * vehicle.rotor_count, 0.0, (0.0, 0.0, 0.0), None, state.quaternion,
                                 (0.0, 0.0, 0.0), True, False, self._integrators())

        last = self._last_allocation
        thrust_saturated = last is not None and last.thrust_shift != 0.0
        roll_pitch_saturated = last is not None and last.roll_pitch_scale < 1.0
        yaw_saturated = last is not None and last.yaw_scale < 1.0

        # Vertical: altitude PID -> acceleration (NED z), then thrust along the current body axis.
        climb = self._altitude.update(target_altitude, altitude, dt, actuators_saturated=thrust_saturated)
        velocity_ff, acceleration_ff = setpoint.velocity, setpoint.acceleration
        if velocity_ff is not None:  # a moving target: its own climb rate, on top of the correction
            climb -= velocity_ff[2]
        accel_z = -self._climb.update(climb, -state.velocity[2], dt)
        if acceleration_ff is not None:
            accel_z += acceleration_ff[2]
        rotation = quaternion_to_rotation_matrix(state.quaternion)
        b3_z = rotation[2][2]

        if setpoint.attitude is None:
            held = self._horizontal_limited or roll_pitch_saturated
            if velocity_ff is None:  # x, then y: position PI to a velocity, P on it to an acceleration
                (north, east), (north_speed, east_speed) = self._position, self._velocity
                accel_x = north_speed.update(north.update(setpoint.position[0], state.position[0], dt,
                                                          actuators_saturated=held), state.velocity[0], dt)
                accel_y = east_speed.update(east.update(setpoint.position[1], state.position[1], dt,
                                                        actuators_saturated=held), state.velocity[1], dt)
            else:
                accel_x, accel_y = self._tracking(state, setpoint, dt, held)
            # Without yaw authority the heading is wherever the vehicle points: tilt alone is flown.
            yaw = setpoint.yaw if self.allocator.holds_yaw else heading(state.quaternion)
            attitude_target = self._attitude_from_acceleration(accel_x, accel_y, accel_z, yaw)
        else:
            attitude_target = setpoint.attitude
            self._horizontal_limited = False

        # Tilt compensation holds the vertical component of thrust down to cos(tilt) = c. Beyond
        # that (a flip) it fades as demand * cos / c², which meets demand / c at c, so thrust never
        # jumps, and it never drops below the inverted-thrust floor.
        demand = vehicle.mass * (vehicle.gravity - accel_z)
        full = g.tilt_compensation_cos
        if b3_z >= full:
            thrust = demand / b3_z
        else:
            thrust = max(g.inverted_thrust * vehicle.weight, (1.0 / (full * full)) * demand * max(b3_z, 0.0))

        rate_setpoint = self._rate_setpoint(state.quaternion, attitude_target, setpoint.angular_velocity)
        omega = state.angular_velocity
        roll_rate, pitch_rate, yaw_rate = self._rates
        accelerations = (
            roll_rate.update(rate_setpoint[0], omega[0], dt, actuators_saturated=roll_pitch_saturated),
            pitch_rate.update(rate_setpoint[1], omega[1], dt, actuators_saturated=roll_pitch_saturated),
            yaw_rate.update(rate_setpoint[2], omega[2], dt, actuators_saturated=yaw_saturated),
        )
        if not self.allocator.holds_yaw:
            self._rates[2].reset()  # yaw given up: nothing winds up, and the mix asks for no yaw torque
        ixx, iyy, izz = vehicle.inertia
        wx, wy, wz = omega
        # Cancel the body's own gyroscopic coupling, ω × Iω, so each axis sees a double integrator.
        torque = (
            ixx * accelerations[0] + (wy * izz * wz - wz * iyy * wy),
            iyy * accelerations[1] + (wz * ixx * wx - wx * izz * wz),
            izz * accelerations[2] + (wx * iyy * wy - wy * ixx * wx),
        )
        allocation = self.allocator.allocate(thrust, *torque)
        self._last_allocation = allocation
        clamped = True in [pid.integral_clamped for pid in self._all_loops]  # any(), without a generator
        return ControlOutput(allocation.rotor_speeds, thrust, torque, allocation, attitude_target,
                             rate_setpoint, False, clamped, self._integrators())

    def _tracking(self, state: FlightState, setpoint: Setpoint, dt: float, held: bool) -> tuple[float, float]:
        """Horizontal acceleration on a trajectory: the position loop corrects about the reference's own
        velocity, and the reference's acceleration is added, so the loops act on the error only."""
        position, velocity, acceleration = setpoint.position, setpoint.velocity, setpoint.acceleration
        assert velocity is not None
        out = []
        for axis in (0, 1):
            correction = self._position[axis].update(position[axis], state.position[axis], dt,
                                                     actuators_saturated=held)
            accel = self._velocity[axis].update(correction + velocity[axis], state.velocity[axis], dt)
            out.append(accel + (acceleration[axis] if acceleration is not None else 0.0))
        return out[0], out[1]

    def _attitude_from_acceleration(self, ax: float, ay: float, az: float, yaw: float) -> Quaternion:
        """The orientation whose thrust gives this acceleration, tilt capped, at this yaw."""
        g = self.vehicle.gravity
        # Thrust per unit mass points along -b3: f = a - g e3.
        fx, fy, fz = ax, ay, az - g
        horizontal = math.hypot(fx, fy)
        limit = -fz * math.tan(self.gains.max_tilt) if fz < 0.0 else 0.0
        self._horizontal_limited = horizontal > limit
        if self._horizontal_limited:
            scale = limit / horizontal if horizontal > 0.0 else 0.0
            fx, fy = fx * scale, fy * scale
        norm = math.sqrt(fx * fx + fy * fy + fz * fz)
        b3 = (-fx / norm, -fy / norm, -fz / norm) if norm > 1e-9 else (0.0, 0.0, 1.0)
        heading = (math.cos(yaw), math.sin(yaw), 0.0)
        b2 = _cross(b3, heading)
        n2 = math.sqrt(b2[0] ** 2 + b2[1] ** 2 + b2[2] ** 2)
        b2 = (b2[0] / n2, b2[1] / n2, b2[2] / n2)
        b1 = _cross(b2, b3)
        matrix = ((b1[0], b2[0], b3[0]), (b1[1], b2[1], b3[1]), (b1[2], b2[2], b3[2]))
        return rotation_matrix_to_quaternion(matrix)

    def _rate_setpoint(self, q: Quaternion, target: Quaternion, feed_forward: Vector3) -> Vector3:
        """Body rates that turn q towards target the short way: P on roll and pitch, √-law on yaw.

        The target's own rate (feed_forward, in the target's body axes) is added, turned
        into the current body axes, so a moving attitude setpoint is tracked without lag.
        """
        g = self.gains
        error = quaternion_multiply(quaternion_conjugate(q), target)
        ex, ey, ez = quaternion_log(error)  # body-frame rotation vector, |e| <= π: the short way
        fx, fy, fz = rotate(quaternion_to_rotation_matrix(error), feed_forward) if any(feed_forward) else feed_forward
        roll = _limit(g.attitude_kp * ex + fx, g.max_rate)
        pitch = _limit(g.attitude_kp * ey + fy, g.max_rate)
        # Yaw authority is small on a hexacopter: plan the deceleration, P only near the target.
        # Below this error the law is linear; above it the rate follows √(2 a |e|), continuously.
        linear = g.yaw_acceleration / g.yaw_kp**2 if g.yaw_kp > 0.0 else math.inf
        if abs(ez) <= linear:
            yaw = g.yaw_kp * ez
        else:
            yaw = math.copysign(math.sqrt(2.0 * g.yaw_acceleration * (abs(ez) - 0.5 * linear)), ez)
        return roll, pitch, _limit(yaw + fz, g.max_yaw_rate)

    def _integrators(self) -> tuple[float, ...]:
        """I terms: x and y position, altitude, roll, pitch and yaw rate."""
        return tuple([pid.integral for pid in self._integrating])


def _limit(value: float, bound: float) -> float:
    # max(-bound, min(bound, value)) without the builtins' calls, with their comparisons (NaN gives +bound)
    bounded = value if value < bound else bound
    return bounded if bounded > -bound else -bound


def _cross(a: Vector3, b: Vector3) -> Vector3:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])
