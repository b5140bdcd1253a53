"""Gimbal lock (the paper's Figs. 3 and 4): both models through 90° pitch, and passing close by.

The prescribed loop has a closed-form attitude to judge both models against; the pitch-over is
the same passage flown by the full dynamics; the near misses show what the Euler model's
1/cos θ costs an integrator just short of the singularity.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from hexa_bench.study.manoeuvres import (
    LOOP_RATE,
    LOOP_START,
    Manoeuvre,
    Schedule,
    loop_reference,
    pitch_over,
    prescribed_loop,
)
from hexa_bench.study.results import AdaptiveOutcome, NearMiss, PitchOver, PrescribedLoop
from hexa_bench.study.runs import Run, run_adaptive, run_rk4
from hexa_common.core.rotations import (
    euler_to_quaternion,
    quaternion_angle_between,
    quaternion_exp,
    quaternion_multiply,
    quaternion_to_euler,
)
from hexa_common.core.vehicle import VehicleParameters
from hexa_dynamics.physics.model import EulerModel, QuaternionModel
from hexa_dynamics.physics.rigid_body import MultirotorModel
from hexa_dynamics.physics.state import VehicleState


def gimbal_lock_prescribed(points: int = 2000) -> PrescribedLoop:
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
    adaptive_euler, _ = run_adaptive(euler_model, manoeuvre, points, rtol=1e-9, atol=1e-12)
    adaptive_quaternion, _ = run_adaptive(quaternion_model, manoeuvre, points, rtol=1e-9, atol=1e-12)
    return PrescribedLoop(
        series=series,
        points=points,
        quaternion_max_error_rad=float(np.nanmax(series['quaternion_error_rad'])),
        quaternion_peak_pitch_deg=math.degrees(max(series['quaternion_model_pitch'])),
        euler_flagged=not euler_run.completed,
        euler_stopped_at_s=euler_run.stopped_at,
        euler_flag_message=euler_run.note,
        euler_max_error_before_flag_rad=float(np.nanmax(series['euler_error_rad'])),
        euler_angle_jump_at_s=float(t[jump_at + 1]),
        euler_angle_jump_deg=math.degrees(float(np.abs(_wrapped_diff(series['quaternion_model_yaw']))[jump_at])),
        largest_smooth_step_deg=math.degrees(float(np.sort(jumps)[-3])),
        adaptive_euler=_outcome(euler_model, adaptive_euler),
        adaptive_quaternion=_outcome(quaternion_model, adaptive_quaternion),
    )


def _outcome(model: MultirotorModel, run: Run) -> AdaptiveOutcome:
    """How an adaptive run of the prescribed loop ended, and how far it was from the closed form there."""
    error = math.nan if run.final is None else quaternion_angle_between(model.quaternion(run.final),
                                                                      loop_reference(run.stopped_at))
    return AdaptiveOutcome(completed=run.completed, rhs_evaluations=run.evaluations, message=run.note,
                           stopped_at_s=run.stopped_at, final_error_rad=error)


def near_misses(points: int, misses_deg: Sequence[float] = (1.0, 0.1, 0.01, 0.001)) -> list[NearMiss]:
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
                              (0.0, 0.0, -10.0), LOOP_START, rate, Schedule.constant([0.0] * params.rotor_count))
        reference = quaternion_multiply(LOOP_START, quaternion_exp(tuple(w * manoeuvre.duration for w in rate)))
        for model in (QuaternionModel(params, ground=False), EulerModel(params, ground=False)):
            peak = [-math.pi]
            fixed = run_rk4(model, manoeuvre, points,
                            lambda _t, state, m=model, p=peak: p.__setitem__(0, max(p[0], m.euler(state)[1])))
            adaptive, _ = run_adaptive(model, manoeuvre, 1, rtol=1e-9, atol=1e-12)
            rows.append(NearMiss(
                miss_deg=miss, model=model.representation, peak_pitch_deg=math.degrees(peak[0]),
                rk4_points=points, rk4_completed=fixed.completed,
                rk4_error_rad=(quaternion_angle_between(model.quaternion(fixed.final), reference)
                               if fixed.completed else math.nan),
                adaptive_rhs_evaluations=adaptive.evaluations, adaptive_completed=adaptive.completed,
                adaptive_error_rad=(quaternion_angle_between(model.quaternion(adaptive.final), reference)
                                    if adaptive.final is not None else math.nan),
                note=fixed.note or adaptive.note,
            ))
    return rows


def _wrapped_diff(values: Sequence[float]) -> np.ndarray:
    return (np.diff(values) + math.pi) % (2.0 * math.pi) - math.pi


def gimbal_lock_dynamics(points: int = 1500) -> PitchOver:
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
    return PitchOver(
        series=series,
        points=points,
        quaternion_completed=quaternion_run.completed,
        quaternion_peak_pitch_deg=math.degrees(max(series['pitch'])),
        euler_flagged=not euler_run.completed,
        euler_stopped_at_s=euler_run.stopped_at,
        euler_flag_message=euler_run.note,
    )
