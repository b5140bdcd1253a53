"""Adaptive integration of a model with `scipy.integrate.solve_ivp`, for the bench.

The fixed-step RK4 lives in `MultirotorModel.step`; this is the other path the paper's
comparison needs: an ode45-style integrator that picks its own steps. Commands are held
constant over each call, or given as a function of time.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp

from hexa_dynamics.physics.model import EulerModel
from hexa_dynamics.physics.rigid_body import MultirotorModel
from hexa_dynamics.physics.state import VehicleState

CommandSource = Sequence[float] | Callable[[float], Sequence[float]]


@dataclass(frozen=True)
class AdaptiveResult:
    """What one adaptive integration returned."""

    model: MultirotorModel = field(repr=False)
    times: np.ndarray  # s, the requested output times that were reached
    flat_states: np.ndarray  # the model's flat state at each of times, one column each, as solve_ivp gave them
    rhs_evaluations: int  # right-hand-side calls solve_ivp made
    status: int  # solve_ivp's: 0 reached the end, 1 stopped by the singularity event, -1 failed
    message: str

    @property
    def completed(self) -> bool:
        """Reached the end, and finite there."""
        return self.status == 0 and self.final_is_finite

    @property
    def final_is_finite(self) -> bool:
        return self.flat_states.shape[1] > 0 and bool(np.all(np.isfinite(self.flat_states[:, -1])))

    def state(self, index: int) -> VehicleState:
        """The state at times[index], its attitude projected back onto its manifold."""
        y = self.flat_states[:, index].tolist()
        self.model.normalize_attitude(y)
        return self.model.from_flat(y)

    @property
    def states(self) -> list[VehicleState]:
        """One state per entry of times (built on demand: a long run returns many)."""
        return [self.state(i) for i in range(self.flat_states.shape[1])]


def solve_ivp_step(
    model: MultirotorModel, state: VehicleState, command: Sequence[float], dt: float,
    *, rtol: float = 1e-3, atol: float = 1e-6,
) -> VehicleState:
    """One step of dt with solve_ivp (RK45), the way simulators such as RotorPy step.

    The defaults are solve_ivp's own tolerances with a first step of dt, as RotorPy calls it.
    """
    u = model.clamp_command(command)
    y0 = model.to_flat(state)
    solution = solve_ivp(
        lambda _t, y: model.derivative(y, u), (0.0, dt), y0, method='RK45', rtol=rtol, atol=atol, first_step=dt,
    )
    if not solution.success:
        raise ArithmeticError(f'solve_ivp failed: {solution.message}')
    return model.finish_step(state, solution.y[:, -1].tolist())


def integrate_adaptive(
    model: MultirotorModel,
    state: VehicleState,
    command: CommandSource,
    t_eval: Sequence[float],
    *,
    method: str = 'RK45',
    rtol: float = 1e-9,
    atol: float = 1e-9,
    stop_at_singularity: bool = False,
) -> AdaptiveResult:
    """Integrate from t_eval[0] to t_eval[-1], returning the state at each t_eval.

    With stop_at_singularity and an Euler model, integration ends where θ reaches ±90°
    (cos θ changes sign; status 1): a band on |cos θ| could be stepped over whole.
    The ground constraint is not applied inside an adaptive run, so fly in the air.
    """
    times = np.asarray(t_eval, dtype=float)
    fixed = None if callable(command) else tuple(command)
    command_at = command if fixed is None else (lambda _t: fixed)
    evaluations = 0

    def rhs(t: float, y: np.ndarray) -> list[float]:
        nonlocal evaluations
        evaluations += 1
        return model.derivative(y.tolist(), model.clamp_command(command_at(t)))

    events = None
    if stop_at_singularity and isinstance(model, EulerModel):
        def singularity(_t: float, y: np.ndarray) -> float:
            return float(np.cos(y[7]))
        singularity.terminal = True  # type: ignore[attr-defined]
        events = [singularity]

    with np.errstate(all='ignore'):  # the Euler kinematics overflow near the singularity; the caller sees it
        solution = solve_ivp(
            rhs, (times[0], times[-1]), model.to_flat(state), method=method, t_eval=times,
            rtol=rtol, atol=atol, events=events,
        )
    return AdaptiveResult(
        model=model, times=solution.t, flat_states=solution.y, rhs_evaluations=evaluations,
        status=solution.status, message=solution.message,
    )
