"""The seed paper's Euler-versus-quaternion comparison, measured on this project's models.

Section 4 of the paper shows curves without numbers: execution time against the number of
points N the interval is divided into (its Fig. 2), Euler angles jumping near 90° pitch
(Fig. 3) and smooth quaternion components (Fig. 4). This module produces the numbers:

- cost against N, for fixed-step RK4 (runs interleaved and repeated, medians and spread)
  and for adaptive solve_ivp returning the same N points (wall time, right-hand-side
  evaluations), each with its final error against a reference, on two manoeuvres: an
  ordinary flight far from the singularity and one through 90° pitch;
- gimbal lock: a prescribed body rate through 90° pitch, whose closed-form quaternion is
  the reference, and the same pitch-over flown by the full dynamics;
- convergence: final error against N and the observed order.

No ROS here; `report` turns the results into CSV, JSON, PNG and Markdown.
"""

from __future__ import annotations

import math
import statistics
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp

from hexa_dynamics.model import EulerModel, GimbalLockError, MultirotorModel, QuaternionModel, VehicleState
from hexa_dynamics.params import VehicleParameters
from hexa_dynamics.rotations import (
    euler_to_quaternion,
    quaternion_angle_between,
    quaternion_exp,
    quaternion_multiply,
    quaternion_to_euler,
)

CommandFunction = Callable[[float], Sequence[float]]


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
    command: CommandFunction = field(repr=False)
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

    def command(t: float) -> list[float]:
        roll, pitch, yaw = 0.01 * math.sin(2.0 * t), 0.006 * math.sin(1.3 * t + 0.5), 0.02 * math.cos(0.9 * t)
        return [hover * (1.02 + roll * s + pitch * f + yaw * d)
                for s, f, d in zip(sides, fronts, params.rotor_directions)]

    return Manoeuvre('ordinary', 'open-loop climb with gentle roll, pitch and yaw commands, tilt below 15°',
                     4.0, params, (0.0, 0.0, -10.0), (1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0), command,
                     (hover,) * params.rotor_count)


def pitch_over(params: VehicleParameters | None = None) -> Manoeuvre:
    """The full dynamics pitching nose-up over the top: front rotors faster, nothing else."""
    params = params or VehicleParameters()
    hover = params.hover_rotor_speed
    fronts = [math.cos(a) for a in params.rotor_angles]

    def command(t: float) -> list[float]:
        return [hover * (1.0 + 0.04 * f) for f in fronts]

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
                     lambda _t: (0.0,) * params.rotor_count)


def loop_reference(t: float) -> tuple[float, float, float, float]:
    """Closed-form attitude of the prescribed loop: q0 ⊗ exp(ω t / 2)."""
    return quaternion_multiply(LOOP_START, quaternion_exp(tuple(w * t for w in LOOP_RATE)))


# -- integration ------------------------------------------------------------------------------


@dataclass
class Run:
    """One integration of one manoeuvre by one model."""

    model: str
    integrator: str
    points: int
    wall_time: float  # s
    evaluations: int  # right-hand-side calls
    completed: bool  # reached the end of the interval
    stopped_at: float  # s, where it stopped (the end when completed)
    final: VehicleState | None
    note: str = ''


def run_rk4(model: MultirotorModel, manoeuvre: Manoeuvre, points: int,
            record: Callable[[float, VehicleState], None] | None = None) -> Run:
    """Fixed-step RK4 with `points` steps over the interval.

    The command schedule is sampled at each RK4 stage time, so the scheme keeps its fourth
    order on a time-varying input instead of dropping to first order on a held one.
    """
    dt = manoeuvre.duration / points
    state = manoeuvre.initial_state(model)
    clamp, command = model.clamp_command, manoeuvre.command
    started = time.perf_counter()
    step = 0
    end = clamp(command(0.0))
    try:
        for step in range(points):
            t = step * dt
            if record is not None:
                record(t, state)
            start, end = end, clamp(command(t + dt))
            state = model.step_inputs(state, start, clamp(command(t + 0.5 * dt)), end, dt)
        step = points
    except GimbalLockError as error:
        wall = time.perf_counter() - started
        return Run(model.representation, 'rk4', points, wall, 4 * step, False, step * dt, state, str(error))
    wall = time.perf_counter() - started
    if record is not None:
        record(manoeuvre.duration, state)
    return Run(model.representation, 'rk4', points, wall, 4 * points, True, manoeuvre.duration, state)


def run_adaptive(model: MultirotorModel, manoeuvre: Manoeuvre, points: int, *, rtol: float = 1e-6,
                 atol: float = 1e-9, method: str = 'RK45', keep: bool = False) -> tuple[Run, np.ndarray, np.ndarray]:
    """solve_ivp returning `points` evenly spaced outputs, as ode45 with a time vector does."""
    times = np.linspace(0.0, manoeuvre.duration, points + 1)
    evaluations = 0
    command = manoeuvre.command

    def rhs(t: float, y: np.ndarray) -> list[float]:
        nonlocal evaluations
        evaluations += 1
        return model.derivative(y.tolist(), model.clamp_command(command(t)))

    y0 = model.to_flat(manoeuvre.initial_state(model))
    started = time.perf_counter()
    with np.errstate(all='ignore'):
        solution = solve_ivp(rhs, (0.0, manoeuvre.duration), y0, method=method, t_eval=times, rtol=rtol, atol=atol)
    wall = time.perf_counter() - started
    finite = solution.y.shape[1] > 0 and bool(np.all(np.isfinite(solution.y[:, -1])))
    final = None
    if finite:
        y = solution.y[:, -1].tolist()
        model.normalize_attitude(y)
        final = model.from_flat(y)
    completed = solution.status == 0 and finite
    stopped = float(solution.t[-1]) if solution.t.size else 0.0
    run = Run(model.representation, f'solve_ivp {method}', points, wall, evaluations, completed, stopped, final,
              '' if completed else solution.message)
    return run, (solution.t if keep else np.empty(0)), (solution.y if keep else np.empty((0, 0)))


def reference_final(manoeuvre: Manoeuvre) -> VehicleState:
    """The end state by DOP853 at rtol 1e-12 on the quaternion model (or the closed form)."""
    model = QuaternionModel(manoeuvre.params, ground=False)
    run, _, _ = run_adaptive(model, manoeuvre, 1, rtol=1e-12, atol=1e-12, method='DOP853')
    assert run.final is not None
    if manoeuvre.name == 'prescribed_loop':
        return model.initial_state(position=run.final.position, quaternion=loop_reference(manoeuvre.duration),
                                   angular_velocity=LOOP_RATE)
    return run.final


@dataclass(frozen=True)
class Errors:
    position: float  # m
    attitude: float  # rad


def final_errors(model: MultirotorModel, run: Run, reference: VehicleState) -> Errors | None:
    if not run.completed or run.final is None:
        return None
    reference_model = QuaternionModel(model.params, ground=False)
    return Errors(
        position=math.dist(run.final.position, reference.position),
        attitude=quaternion_angle_between(model.quaternion(run.final), reference_model.quaternion(reference)),
    )


# -- the studies ------------------------------------------------------------------------------


def point_counts(minimum: float = 1e2, maximum: float = 1e6, count: int = 9) -> list[int]:
    """N log-spaced from minimum to maximum, as integers."""
    return sorted({int(round(n)) for n in np.logspace(math.log10(minimum), math.log10(maximum), count)})


def cost_study(manoeuvre: Manoeuvre, counts: Sequence[int], repeats: int,
               progress: Callable[[str], None] = lambda _m: None) -> list[dict]:
    """Wall time and error against N for both models and both integrators."""
    models = (QuaternionModel(manoeuvre.params, ground=False), EulerModel(manoeuvre.params, ground=False))
    reference = reference_final(manoeuvre)
    rows = []
    for points in counts:
        timings: dict[str, list[float]] = {m.representation: [] for m in models}
        last: dict[str, Run] = {}
        # Interleave the models, so slow drifts of the machine hit both alike.
        for _ in range(repeats):
            for model in models:
                run = run_rk4(model, manoeuvre, points)
                timings[model.representation].append(run.wall_time)
                last[model.representation] = run
        for model in models:
            run = last[model.representation]
            errors = final_errors(model, run, reference)
            samples = timings[model.representation]
            rows.append(_row(manoeuvre, run, errors, samples))
        for model in models:
            adaptive, _, _ = run_adaptive(model, manoeuvre, points)
            rows.append(_row(manoeuvre, adaptive, final_errors(model, adaptive, reference), [adaptive.wall_time]))
        progress(f'{manoeuvre.name}: N = {points} done')
    return rows


def _row(manoeuvre: Manoeuvre, run: Run, errors: Errors | None, samples: Sequence[float]) -> dict:
    q1, median, q3 = (statistics.quantiles(samples, n=4) if len(samples) > 1 else (samples[0],) * 3)
    return {
        'manoeuvre': manoeuvre.name, 'model': run.model, 'integrator': run.integrator, 'points': run.points,
        'wall_median_s': median, 'wall_q1_s': q1, 'wall_q3_s': q3, 'repeats': len(samples),
        'per_point_us': median / run.points * 1e6, 'rhs_evaluations': run.evaluations,
        'completed': run.completed, 'stopped_at_s': run.stopped_at,
        'final_x_m': run.final.position[0] if run.final and run.completed else math.nan,
        'final_y_m': run.final.position[1] if run.final and run.completed else math.nan,
        'final_z_m': run.final.position[2] if run.final and run.completed else math.nan,
        'position_error_m': errors.position if errors else math.nan,
        'attitude_error_rad': errors.attitude if errors else math.nan,
        'note': run.note,
    }


def gimbal_lock_prescribed(points: int = 2000) -> dict:
    """Both models through the prescribed loop at fixed RK4 and adaptive steps, against the closed form."""
    manoeuvre = prescribed_loop()
    series: dict[str, list] = {key: [] for key in (
        't', 'euler_model_roll', 'euler_model_pitch', 'euler_model_yaw', 'quaternion_model_roll',
        'quaternion_model_pitch', 'quaternion_model_yaw', 'q0', 'q1', 'q2', 'q3', 'quaternion_error_rad',
        'euler_error_rad')}
    quaternion_model = QuaternionModel(manoeuvre.params, ground=False)
    euler_model = EulerModel(manoeuvre.params, ground=False)
    euler_trace: dict[float, tuple] = {}
    euler_run = run_rk4(euler_model, manoeuvre, points, lambda t, s: euler_trace.__setitem__(round(t, 9), s.attitude))

    def record(t: float, state: VehicleState) -> None:
        q = state.attitude
        reference = loop_reference(t)
        series['t'].append(t)
        for name, value in zip(('roll', 'pitch', 'yaw'), quaternion_to_euler(q)):
            series[f'quaternion_model_{name}'].append(value)
        for name, value in zip(('q0', 'q1', 'q2', 'q3'), q):
            series[name].append(value)
        series['quaternion_error_rad'].append(quaternion_angle_between(q, reference))
        euler = euler_trace.get(round(t, 9))
        for name, value in zip(('roll', 'pitch', 'yaw'), euler if euler else (math.nan,) * 3):
            series[f'euler_model_{name}'].append(value)
        series['euler_error_rad'].append(
            quaternion_angle_between(euler_to_quaternion(euler), reference) if euler else math.nan)

    run_rk4(quaternion_model, manoeuvre, points, record)
    t = np.array(series['t'])
    # Per-step changes of converted roll and yaw, wrapped to (-π, π]: the gimbal-lock jump is π.
    jumps = np.abs(_wrapped_diff(series['quaternion_model_yaw'])) + np.abs(_wrapped_diff(
        series['quaternion_model_roll']))
    jump_at = int(np.argmax(jumps))
    adaptive_euler, times, ys = run_adaptive(euler_model, manoeuvre, points, rtol=1e-9, atol=1e-12, keep=True)
    adaptive_quaternion, _, _ = run_adaptive(quaternion_model, manoeuvre, points, rtol=1e-9, atol=1e-12)
    adaptive_euler_error = math.nan
    if adaptive_euler.final is not None:
        adaptive_euler_error = quaternion_angle_between(
            euler_model.quaternion(adaptive_euler.final), loop_reference(adaptive_euler.stopped_at))
    return {
        'series': series,
        'points': points,
        'quaternion_max_error_rad': float(np.nanmax(series['quaternion_error_rad'])),
        'quaternion_peak_pitch_deg': math.degrees(max(series['quaternion_model_pitch'])),
        'euler_flagged': not euler_run.completed,
        'euler_stopped_at_s': euler_run.stopped_at,
        'euler_flag_message': euler_run.note,
        'euler_max_error_before_flag_rad': float(np.nanmax(series['euler_error_rad'])),
        'euler_angle_jump_at_s': float(t[jump_at + 1]),
        'euler_angle_jump_deg': math.degrees(float(np.abs(_wrapped_diff(series['quaternion_model_yaw']))[jump_at])),
        'largest_smooth_step_deg': math.degrees(float(np.sort(jumps)[-3])),
        'adaptive_euler': {
            'completed': adaptive_euler.completed, 'message': adaptive_euler.note,
            'stopped_at_s': adaptive_euler.stopped_at, 'rhs_evaluations': adaptive_euler.evaluations,
            'final_error_rad': adaptive_euler_error,
        },
        'adaptive_quaternion': {'completed': adaptive_quaternion.completed,
                                'rhs_evaluations': adaptive_quaternion.evaluations},
    }


def near_misses(points: int, misses_deg: Sequence[float] = (1.0, 0.1, 0.01, 0.001)) -> list[dict]:
    """The loop with its axis tilted so the nose peaks `miss` short of vertical.

    Exactly through 90° with a constant body rate, the Euler kinematics' singular terms
    vanish identically (φ and ψ stay constant), so the hard case is passing close by: the
    roll and yaw rates peak near 1/cos θ and the integrator must resolve them.
    """
    params = VehicleParameters(inertia=(0.05, 0.05, 0.05), gravity=0.0)
    rows = []
    for miss in misses_deg:
        # A body-x component of the rate keeps the nose off the axis's normal plane.
        rate = (math.hypot(*LOOP_RATE) * math.sin(math.radians(miss)), LOOP_RATE[1], LOOP_RATE[2])
        manoeuvre = Manoeuvre('near_miss', f'the prescribed loop peaking {miss}° short of vertical', 2.0, params,
                              (0.0, 0.0, -10.0), LOOP_START, rate, lambda _t: (0.0,) * params.rotor_count)
        reference = quaternion_multiply(LOOP_START, quaternion_exp(tuple(w * manoeuvre.duration for w in rate)))
        for model in (QuaternionModel(params, ground=False), EulerModel(params, ground=False)):
            peak = [-math.pi]
            fixed = run_rk4(model, manoeuvre, points,
                            lambda _t, state, m=model, p=peak: p.__setitem__(0, max(p[0], m.euler(state)[1])))
            adaptive, _, _ = run_adaptive(model, manoeuvre, 1, rtol=1e-9, atol=1e-12)
            rows.append({
                'miss_deg': miss, 'model': model.representation, 'peak_pitch_deg': math.degrees(peak[0]),
                'rk4_points': points, 'rk4_completed': fixed.completed,
                'rk4_error_rad': (quaternion_angle_between(model.quaternion(fixed.final), reference)
                                  if fixed.completed else math.nan),
                'adaptive_rhs_evaluations': adaptive.evaluations, 'adaptive_completed': adaptive.completed,
                'adaptive_error_rad': (quaternion_angle_between(model.quaternion(adaptive.final), reference)
                                       if adaptive.final is not None else math.nan),
                'note': fixed.note or adaptive.note,
            })
    return rows


def _wrapped_diff(values: Sequence[float]) -> np.ndarray:
    return (np.diff(values) + math.pi) % (2.0 * math.pi) - math.pi


def gimbal_lock_dynamics(points: int = 1500) -> dict:
    """The full-dynamics pitch-over: what each model does, fixed RK4."""
    manoeuvre = pitch_over()
    quaternion_model = QuaternionModel(manoeuvre.params, ground=False)
    euler_model = EulerModel(manoeuvre.params, ground=False)
    series: dict[str, list] = {k: [] for k in ('t', 'roll', 'pitch', 'yaw', 'q0', 'q1', 'q2', 'q3')}

    def record(t: float, state: VehicleState) -> None:
        series['t'].append(t)
        for name, value in zip(('roll', 'pitch', 'yaw'), quaternion_to_euler(state.attitude)):
            series[name].append(value)
        for name, value in zip(('q0', 'q1', 'q2', 'q3'), state.attitude):
            series[name].append(value)

    quaternion_run = run_rk4(quaternion_model, manoeuvre, points, record)
    euler_run = run_rk4(euler_model, manoeuvre, points)
    return {
        'series': series,
        'points': points,
        'quaternion_completed': quaternion_run.completed,
        'quaternion_peak_pitch_deg': math.degrees(max(series['pitch'])),
        'euler_flagged': not euler_run.completed,
        'euler_stopped_at_s': euler_run.stopped_at,
        'euler_flag_message': euler_run.note,
    }


def observed_order(rows: Sequence[dict], model: str, integrator: str = 'rk4') -> float:
    """Slope of log(attitude error) against log(step), over the points well above round-off.

    Below about 1e-10 rad the error is the round-off that N steps accumulate, which grows
    with N, so those points would bend the fit.
    """
    chosen = [r for r in rows if r['model'] == model and r['integrator'] == integrator and r['completed']
              and r['attitude_error_rad'] > 1e-10]
    if len(chosen) < 3:
        return math.nan
    n = np.log([r['points'] for r in chosen])
    e = np.log([r['attitude_error_rad'] for r in chosen])
    return float(-np.polyfit(n, e, 1)[0])
