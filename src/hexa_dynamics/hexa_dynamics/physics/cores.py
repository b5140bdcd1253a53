"""Which core steps a model, and many steps of any model.

The compiled core is the C kernels of `compiled`, loaded only when asked for. Frames and
quaternions are the core's (NED/FRD, scalar-first).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from hexa_common.core.rotations import Vector3
from hexa_common.core.vehicle import VehicleParameters
from hexa_dynamics.physics.model import make_model
from hexa_dynamics.physics.rigid_body import MultirotorModel
from hexa_dynamics.physics.state import GimbalLockError, NonFiniteStateError, VehicleState
from hexa_dynamics.physics.wind import WindField
from hexa_dynamics.physics.world_parameters import CORES


def make_core_model(core: str, representation: str, params: VehicleParameters | None = None) -> MultirotorModel:
    """The model of an attitude representation, stepped by the core named ('compiled' or 'python')."""
    if core == 'python':
        return make_model(representation, params)
    if core != 'compiled':
        raise ValueError(f'physics_core must be one of {list(CORES)}, got {core!r}')
    make_model(representation)  # its error for an unknown representation
    from hexa_dynamics.physics.compiled_model import COMPILED_MODELS  # the extension module, only now

    return COMPILED_MODELS[representation](params)


def advance(model: MultirotorModel, state: VehicleState, command: Sequence[float], dt: float,
            steps: int, *, wind: Vector3 | None = None) -> tuple[VehicleState, int, ArithmeticError | None]:
    """`steps` steps under one command and wind (m/s NED; None: still air unmodelled): (the state after the
    last good step, steps taken, the error or None).

    A compiled model takes them in one kernel call (`CompiledStep.advance`); a Python model
    one step at a time.
    """
    batched = getattr(model, 'advance', None)
    if batched is not None:
        return batched(state, command, dt, steps, wind)
    for taken in range(steps):
        try:
            state = model.step(state, command, dt, wind)
        except (GimbalLockError, NonFiniteStateError) as error:
            return state, taken, error
    return state, steps, None


def advance_in_air(model: MultirotorModel, state: VehicleState, command: Sequence[float], dt: float, steps: int, *,
                   air: WindField, time_at: Callable[[int], float]) -> tuple[VehicleState, int, ArithmeticError | None]:
    """`steps` steps under one command in moving air, each in the wind of its own start (`air.step` at
    time_at(k) s for the k-th), held over the step: (the state after the last good step, steps taken, the
    error or None). The air has then moved on as many steps, and one more for a step that raised.

    The same floats whichever way they are taken: a steady wind is one `advance`; a compiled model in a
    mean wind and turbulence without gusts steps the air and itself in its kernel, a block of the
    turbulence's draws at a time (`CompiledStep.turbulent_steps`); anything else goes a step at a time.
    """
    if air.steady:
        return advance(model, state, command, dt, steps, wind=air.step(time_at(0), -state.position[2], state.velocity,
                                                                        dt))
    kernel = getattr(model, 'turbulent_steps', None) if air.kernel_figures is not None else None
    taken = 0
    while taken < steps:
        if kernel is not None:
            filters, noise, at, run = air.turbulence.kernel_draws(steps - taken)
            state, done, whole, air.wind = kernel(state, command, dt, run, figures=air.kernel_figures, filters=filters,
                                                  noise=noise, at=at, wind=air.wind)
            air.turbulence.took(done if whole else done + 1)
            taken += done
            if whole:
                continue
            # The step the kernel would not end, in the air it has taken: the model's own way (ground, errors).
            state, _, error = advance(model, state, command, dt, 1, wind=air.wind)
        else:
            wind = air.step(time_at(taken), -state.position[2], state.velocity, dt)
            state, _, error = advance(model, state, command, dt, 1, wind=wind)
        if error is not None:
            return state, taken, error
        taken += 1
    return state, taken, None
