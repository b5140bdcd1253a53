"""One integration of one manoeuvre by one model: fixed-step RK4 or adaptive solve_ivp, timed.

The integrators themselves are the physics core's (`model.step_inputs`, its compiled kernel
`CompiledStep.run_schedule`, `integrators.integrate_adaptive`); this module times them and
judges the end state.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from hexa_bench.study.manoeuvres import LOOP_RATE, Manoeuvre, loop_reference
from hexa_common.core.rotations import quaternion_angle_between
from hexa_dynamics.physics.compiled_model import CompiledStep
from hexa_dynamics.physics.integrators import AdaptiveResult, integrate_adaptive
from hexa_dynamics.physics.model import QuaternionModel
from hexa_dynamics.physics.rigid_body import MultirotorModel
from hexa_dynamics.physics.state import GimbalLockError, VehicleState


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


def run_rk4_compiled(model: CompiledStep, manoeuvre: Manoeuvre, points: int) -> Run:
    """`run_rk4` in compiled code: the same steps, the command sampled at the same stage times, one kernel call."""
    dt = manoeuvre.duration / points
    schedule = manoeuvre.command
    n = model.rotor_count
    arrays = (np.array(schedule.base), np.array(schedule.gains, dtype=float).reshape(n, len(schedule.frequencies)),
              np.array(schedule.frequencies, dtype=float), np.array(schedule.phases, dtype=float))
    state = manoeuvre.initial_state(model)
    started = time.perf_counter()
    final, steps, error = model.run_schedule(state, arrays, dt, points)
    wall = time.perf_counter() - started
    if error is not None:
        return Run(model.representation, 'rk4 compiled', points, wall, 4 * steps, False, steps * dt, final, str(error))
    return Run(model.representation, 'rk4 compiled', points, wall, 4 * points, True, manoeuvre.duration, final)


def run_adaptive(model: MultirotorModel, manoeuvre: Manoeuvre, points: int, *, rtol: float = 1e-6,
                 atol: float = 1e-9, method: str = 'RK45') -> tuple[Run, AdaptiveResult]:
    """solve_ivp returning `points` evenly spaced outputs, as ode45 with a time vector does."""
    times = np.linspace(0.0, manoeuvre.duration, points + 1)
    start = manoeuvre.initial_state(model)
    started = time.perf_counter()
    result = integrate_adaptive(model, start, manoeuvre.command, times, method=method, rtol=rtol, atol=atol)
    wall = time.perf_counter() - started
    final = result.state(-1) if result.final_is_finite else None
    stopped = float(result.times[-1]) if result.times.size else 0.0
    run = Run(model.representation, f'solve_ivp {method}', points, wall, result.rhs_evaluations, result.completed,
              stopped, final, '' if result.completed else result.message)
    return run, result


def reference_final(manoeuvre: Manoeuvre) -> VehicleState:
    """The end state by DOP853 at rtol 1e-12 on the quaternion model (or the closed form)."""
    model = QuaternionModel(manoeuvre.params, ground=False)
    run, _ = run_adaptive(model, manoeuvre, 1, rtol=1e-12, atol=1e-12, method='DOP853')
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
