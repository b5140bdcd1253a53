"""Which core steps a model, and many steps of any model.

The compiled core is the C kernels of `compiled`, loaded only when asked for. Frames and
quaternions are the core's (NED/FRD, scalar-first).
"""

from __future__ import annotations

from collections.abc import Sequence

from hexa_common.core.rotations import Vector3
from hexa_common.core.vehicle import VehicleParameters
from hexa_dynamics.physics.model import make_model
from hexa_dynamics.physics.rigid_body import MultirotorModel
from hexa_dynamics.physics.state import GimbalLockError, NonFiniteStateError, VehicleState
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
