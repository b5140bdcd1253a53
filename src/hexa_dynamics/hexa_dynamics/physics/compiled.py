"""The RK4 step of both attitude models, compiled with numba: the same equations as `rigid_body` and `model`.

The readable Python models stay the reference (test_compiled checks these kernels against
them to 1e-12 per step and over whole flights). Frames and layout are theirs: world NED,
body FRD, quaternions scalar-first, flat state [x, y, z, vx, vy, vz, <attitude>, p, q, r,
ω_1 .. ω_n]. A kernel reads the vehicle from two arrays that `CompiledStep` builds once:

    constants = [k/m, c_d/m, g, J_r, Ixx, Iyy, Izz, 1/τ_m, ω_max, and the state bounds of
                 `state` (position, speed, body rate) and the Euler model's singular |cos θ|]
    rotors[i] = [efficiency, roll, pitch and yaw torque per ω², spin sign about z_B (FRD),
                 1 if its motor has stopped]

and works in one scratch array (`WORK_ROWS` rows of the state's size), so a step allocates
nothing.

`cache=True` keeps the machine code beside this file; bootstrap compiles it once (`warm`),
so a node that imports this later loads it in a fraction of a second. No fastmath: the
results are IEEE results, the same on every run.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

QUATERNION, EULER = 0, 1  # `kind` of a kernel call
# What a step returns besides the state; anything but OK sends the step to the Python model,
# which raises the error it names (or, at the ground, settles the vehicle).
OK, NOT_FINITE, OUT_OF_BOUNDS, GIMBAL_LOCK, ON_GROUND = 0, 1, 2, 3, 4
(_K_OVER_MASS, _DRAG_OVER_MASS, _GRAVITY, _ROTOR_INERTIA, _IXX, _IYY, _IZZ, _INV_TAU, MAX_SPEED, _MAX_POSITION,
 _MAX_SPEED_LINEAR, _MAX_BODY_RATE, _SINGULAR_COS) = range(13)
# Rows of a kernel's work array (WORK_ROWS x state size): the state, the result, RK4's stages, the command
# at the start, middle and end of the step (`step_inputs`; the first rotor-count entries of each).
Y, OUT, K1, K2, K3, K4, PROBE, KEPT, U, U_MIDDLE, U_END = range(11)
WORK_ROWS = 11


@njit(cache=True, inline='always', error_model='numpy')
def derivative(kind: int, y: np.ndarray, u: np.ndarray, constants: np.ndarray, rotors: np.ndarray,
               out: np.ndarray) -> None:
    """dy/dt of the flat state into out: `MultirotorModel._rates` with the model's kinematics."""
    a = 4 if kind == QUATERNION else 3
    oi = 6 + a
    wi = oi + 3
    wx, wy, wz = y[oi], y[oi + 1], y[oi + 2]
    if kind == QUATERNION:
        q0, q1, q2, q3 = y[6], y[7], y[8], y[9]
        b30, b31, b32 = 2.0 * (q1 * q3 + q0 * q2), 2.0 * (q2 * q3 - q0 * q1), 1.0 - 2.0 * (q1 * q1 + q2 * q2)
        out[6] = 0.5 * (-q1 * wx - q2 * wy - q3 * wz)
        out[7] = 0.5 * (q0 * wx - q3 * wy + q2 * wz)
        out[8] = 0.5 * (q3 * wx + q0 * wy - q1 * wz)
        out[9] = 0.5 * (-q2 * wx + q1 * wy + q0 * wz)
    else:
        cf, sf = math.cos(y[6]), math.sin(y[6])
        ct, st = math.cos(y[7]), math.sin(y[7])
        cp, sp = math.cos(y[8]), math.sin(y[8])
        b30, b31, b32 = cf * st * cp + sf * sp, cf * st * sp - sf * cp, cf * ct
        numerator = sf * wy + cf * wz
        yaw_rate = numerator / ct if ct != 0.0 else math.copysign(math.inf, numerator)
        out[6] = wx + yaw_rate * st
        out[7] = cf * wy - sf * wz
        out[8] = yaw_rate
    n = rotors.shape[0]
    thrust = roll = pitch = yaw = spin = spin_up = 0.0
    inv_tau = constants[_INV_TAU]
    for i in range(n):
        w = y[wi + i]
        w2 = w * w
        thrust += rotors[i, 0] * w2
        roll += rotors[i, 1] * w2
        pitch += rotors[i, 2] * w2
        yaw += rotors[i, 3] * w2
        spin += rotors[i, 4] * w
        rate = (u[i] - w) * inv_tau if inv_tau != 0.0 else 0.0
        out[wi + i] = rate
        spin_up += rotors[i, 4] * rate
    f = thrust * constants[_K_OVER_MASS]
    drag = constants[_DRAG_OVER_MASS]
    ixx, iyy, izz, j_r = constants[_IXX], constants[_IYY], constants[_IZZ], constants[_ROTOR_INERTIA]
    hx, hy, hz = ixx * wx, iyy * wy, izz * wz + j_r * spin
    out[0], out[1], out[2] = y[3], y[4], y[5]
    out[3] = -f * b30 - drag * y[3]
    out[4] = -f * b31 - drag * y[4]
    out[5] = constants[_GRAVITY] - f * b32 - drag * y[5]
    out[oi] = (roll - (wy * hz - wz * hy)) / ixx
    out[oi + 1] = (pitch - (wz * hx - wx * hz)) / iyy
    out[oi + 2] = (yaw - j_r * spin_up - (wx * hy - wy * hx)) / izz


@njit(cache=True, error_model='numpy')
def load_state(position: tuple, velocity: tuple, attitude: tuple, angular_velocity: tuple, rotor_speeds: tuple,
               work: np.ndarray) -> None:
    """A state's tuples into work[Y]."""
    y = work[Y]
    for i in range(3):
        y[i], y[3 + i] = position[i], velocity[i]
    a = len(attitude)
    for i in range(a):
        y[6 + i] = attitude[i]
    for i in range(3):
        y[6 + a + i] = angular_velocity[i]
    for i in range(len(rotor_speeds)):
        y[9 + a + i] = rotor_speeds[i]


@njit(cache=True, inline='always', error_model='numpy')
def _clamped(u: float, top: float, stopped: bool) -> float:
    """One rotor's command as `clamp_command` limits it: [0, top], and 0 for a stopped motor."""
    return 0.0 if u < 0.0 or stopped else (top if u > top else u)


@njit(cache=True, error_model='numpy')
def load_command(command: tuple, constants: np.ndarray, rotors: np.ndarray, work: np.ndarray) -> None:
    """The command, clamped as `clamp_command` does (stopped motors to 0), into work[U]."""
    top = constants[MAX_SPEED]
    for i in range(rotors.shape[0]):
        u = command[i]
        work[U, i] = _clamped(u, top, rotors[i, 5] != 0.0)


@njit(cache=True, inline='always', error_model='numpy')
def rk4_step(kind: int, dt: float, constants: np.ndarray, rotors: np.ndarray, ground: bool, work: np.ndarray) -> int:
    """One RK4 step from work[Y] into work[OUT] (`step_inputs` and `finish_step`); a status.

    The command is work[U] at the start, work[U_MIDDLE] at the middle, work[U_END] at the end
    of the step. work[Y] may be changed (the ideal motors' jump); rows K1..PROBE are scratch.
    """
    y, out, u = work[Y], work[OUT], work[U]
    size = y.shape[0]
    a = 4 if kind == QUATERNION else 3
    oi, wi = 6 + a, 9 + a
    if constants[_INV_TAU] == 0.0:  # ideal motors: the body takes the jump of the rotors' momentum
        jump = 0.0
        for i in range(rotors.shape[0]):
            jump += rotors[i, 4] * (u[i] - y[wi + i])
            y[wi + i] = u[i]
        y[oi + 2] -= constants[_ROTOR_INERTIA] * jump / constants[_IZZ]
    if kind == EULER and abs(math.cos(y[7])) < constants[_SINGULAR_COS]:
        return GIMBAL_LOCK
    k1, k2, k3, k4, probe = work[K1], work[K2], work[K3], work[K4], work[PROBE]
    half = 0.5 * dt
    derivative(kind, y, u, constants, rotors, k1)
    for i in range(size):
        probe[i] = y[i] + half * k1[i]
    derivative(kind, probe, work[U_MIDDLE], constants, rotors, k2)
    for i in range(size):
        probe[i] = y[i] + half * k2[i]
    derivative(kind, probe, work[U_MIDDLE], constants, rotors, k3)
    for i in range(size):
        probe[i] = y[i] + dt * k3[i]
    derivative(kind, probe, work[U_END], constants, rotors, k4)
    sixth = dt / 6.0
    total = 0.0
    for i in range(size):
        out[i] = y[i] + sixth * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i])
        total += out[i]
    if not math.isfinite(total):
        return NOT_FINITE
    if (max(abs(out[0]), abs(out[1]), abs(out[2])) > constants[_MAX_POSITION]
            or max(abs(out[3]), abs(out[4]), abs(out[5])) > constants[_MAX_SPEED_LINEAR]
            or max(abs(out[oi]), abs(out[oi + 1]), abs(out[oi + 2])) > constants[_MAX_BODY_RATE]):
        return OUT_OF_BOUNDS
    if kind == QUATERNION:
        norm = math.sqrt(out[6] * out[6] + out[7] * out[7] + out[8] * out[8] + out[9] * out[9])
        for i in range(6, 10):
            out[i] /= norm
    elif abs(math.cos(out[7])) < constants[_SINGULAR_COS] or math.cos(y[7]) * math.cos(out[7]) < 0.0:
        return GIMBAL_LOCK
    top = constants[MAX_SPEED]
    for i in range(wi, size):
        out[i] = 0.0 if out[i] < 0.0 else (top if out[i] > top else out[i])
    return ON_GROUND if ground and out[2] >= 0.0 else OK


@njit(cache=True, error_model='numpy')
def steps(kind: int, dt: float, count: int, constants: np.ndarray, rotors: np.ndarray, ground: bool,
          work: np.ndarray) -> tuple[int, int]:
    """`count` steps from work[Y] under the constant command work[U], the result in work[Y]: (steps taken,
    status of the last).

    Stops before a step that does not end OK, leaving work[Y] at the last good state, so
    the caller can replay that step on the Python model.
    """
    n = rotors.shape[0]
    _copy(work[U], work[U_MIDDLE], n)
    _copy(work[U], work[U_END], n)
    return _run(kind, dt, count, constants, rotors, ground, work)


@njit(cache=True, inline='always', error_model='numpy')
def _copy(source: np.ndarray, target: np.ndarray, size: int) -> None:
    for i in range(size):  # a plain loop: numba's slice assignment costs more than the whole copy
        target[i] = source[i]


@njit(cache=True, inline='always', error_model='numpy')
def _run(kind: int, dt: float, count: int, constants: np.ndarray, rotors: np.ndarray, ground: bool,
         work: np.ndarray) -> tuple[int, int]:
    for taken in range(count):
        status = _kept_step(kind, dt, constants, rotors, ground, work)
        if status != OK:
            return taken, status
    return count, OK


@njit(cache=True, inline='always', error_model='numpy')
def _kept_step(kind: int, dt: float, constants: np.ndarray, rotors: np.ndarray, ground: bool,
               work: np.ndarray) -> int:
    """`rk4_step`, then work[Y] moves on to the result, or stays at the start of a step that did not end OK."""
    size = work.shape[1]
    _copy(work[Y], work[KEPT], size)  # rk4_step may change work[Y]: keep the start of the step
    status = rk4_step(kind, dt, constants, rotors, ground, work)
    _copy(work[OUT] if status == OK else work[KEPT], work[Y], size)
    return status


@njit(cache=True, inline='always', error_model='numpy')
def scheduled_command(t: float, base: np.ndarray, gains: np.ndarray, frequencies: np.ndarray, phases: np.ndarray,
                      constants: np.ndarray, rotors: np.ndarray, sines: np.ndarray, out: np.ndarray) -> None:
    """u_i(t) = base_i + Σ_j gains[i, j] sin(frequencies[j] t + phases[j]), clamped, into out (`Schedule`)."""
    top = constants[MAX_SPEED]
    waves = frequencies.shape[0]
    for j in range(waves):  # once per instant, shared by every rotor
        sines[j] = math.sin(frequencies[j] * t + phases[j])
    for i in range(rotors.shape[0]):
        u = base[i]
        for j in range(waves):
            u += gains[i, j] * sines[j]
        out[i] = _clamped(u, top, rotors[i, 5] != 0.0)


@njit(cache=True, error_model='numpy')
def scheduled_steps(kind: int, dt: float, count: int, base: np.ndarray, gains: np.ndarray, frequencies: np.ndarray,
                    phases: np.ndarray, constants: np.ndarray, rotors: np.ndarray, work: np.ndarray) -> tuple[int, int]:
    """`count` steps from work[Y] (t = 0) under a command schedule sampled at each RK4 stage, no ground; the
    study's fixed-step run (`runs.run_rk4`), step for step. (steps taken, status of the last), as `steps`."""
    sines = np.empty(frequencies.shape[0])
    n = rotors.shape[0]
    scheduled_command(0.0, base, gains, frequencies, phases, constants, rotors, sines, work[U_END])
    for taken in range(count):
        t = taken * dt
        _copy(work[U_END], work[U], n)
        scheduled_command(t + 0.5 * dt, base, gains, frequencies, phases, constants, rotors, sines, work[U_MIDDLE])
        scheduled_command(t + dt, base, gains, frequencies, phases, constants, rotors, sines, work[U_END])
        status = _kept_step(kind, dt, constants, rotors, False, work)
        if status != OK:
            return taken, status
    return count, OK
