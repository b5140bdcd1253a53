"""The two attitude models with their RK4 step compiled (`compiled`): drop-in `DynamicsModel`s.

A compiled model is its Python model (states, conversions, checks, errors, ground contact
are the Python model's own) whose `step` runs the C kernel. A step the kernel cannot
finish as OK (a non-finite or out-of-bounds result, gimbal lock) is replayed on the Python
model, so the errors and their messages are the reference's; a step that ends on the
ground is settled by the Python model's ground constraint. `advance` takes many steps
under one command in a single kernel call (the world's publish period, the study's runs).
Quaternions scalar-first; frames NED/FRD, as in the core.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from hexa_common.core.rotations import Vector3
from hexa_common.core.vehicle import VehicleParameters
from hexa_dynamics.physics import compiled
from hexa_dynamics.physics.model import EULER_SINGULARITY_COS, EulerModel, QuaternionModel, make_model
from hexa_dynamics.physics.rigid_body import MultirotorModel
from hexa_dynamics.physics.state import (
    MAX_BODY_RATE,
    MAX_POSITION,
    MAX_SPEED,
    STATE_LAYOUT,
    GimbalLockError,
    NonFiniteStateError,
    VehicleState,
    state_from_parts,
)
from hexa_dynamics.physics.wind import KERNEL_FIGURES

if tuple(name.lower() for name in compiled.AIR_FIGURES) != KERNEL_FIGURES:
    raise ImportError(f'rk4_kernels.h\'s air figures {compiled.AIR_FIGURES} are not wind.py\'s {KERNEL_FIGURES}: '
                      'rebuild the workspace (bash scripts/bootstrap.sh) or mend the one that changed')


class CompiledStep(MultirotorModel):
    """The kernel's arrays of one vehicle, and the steps that use them."""

    kind = compiled.QUATERNION

    def __init__(self, params: VehicleParameters | None = None, *, ground: bool = True) -> None:
        super().__init__(params, ground=ground)
        self._constants = compiled.constant_array({
            'k_over_mass': self._k_over_mass, 'drag_over_mass': self._drag_over_mass, 'gravity': self._gravity,
            'rotor_inertia': self._rotor_inertia, 'ixx': self._ixx, 'iyy': self._iyy, 'izz': self._izz,
            'inv_tau': self._inv_tau, 'max_speed': self._max_speed, 'max_position': MAX_POSITION,
            'max_speed_linear': MAX_SPEED, 'max_body_rate': MAX_BODY_RATE, 'singular_cos': EULER_SINGULARITY_COS,
            'inv_mass': self._inv_mass, 'air': 0.0,
            **dict(zip(('body_drag_x', 'body_drag_y', 'body_drag_z', 'rotor_drag', 'rolling_moment', 'damping_x',
                        'damping_y', 'damping_z'), self.air.figures))})
        self._air_index = compiled.CONSTANTS.index('AIR')
        self._air_on = False  # constants[AIR], as _load_air last set it
        # The rotor coefficients (share of thrust, roll, pitch, yaw, spin), whether the motor stopped, and
        # its hub and direction.
        self._rotors = np.array([(*c, float(i in self._stopped), *hub) for i, (c, hub) in
                                 enumerate(zip(self._rotor_coefficients, self.air.rotors))])
        self._work = np.zeros((compiled.WORK_ROWS, self.state_size))
        # The wind's row of work as a buffer: three float stores, a quarter of numpy's slice assignment of a
        # tuple, which a flight in moving air pays every step.
        self._wind_row = memoryview(self._work[compiled.WIND])
        self._loaded_state: VehicleState | None = None
        self._loaded_command: Sequence[float] | None = None

    def _load(self, state: VehicleState, command: Sequence[float], dt: float) -> None:
        """Put state and command into the work array, unless they are the ones already there."""
        if not dt > 0.0 or not math.isfinite(dt):
            raise ValueError(f'dt must be a positive finite number of seconds, got {dt!r}')
        if command is not self._loaded_command or type(command) is not tuple:  # a simulator passes one tuple
            if len(command) != self.rotor_count:
                raise ValueError(f'command must have {self.rotor_count} rotor speeds, got {len(command)}')
            compiled.load_command(command, self._constants, self._rotors, self._work)
            self._loaded_command = command
        if state is not self._loaded_state:  # states are immutable: the one this model returned is in work[Y]
            compiled.load_state(state.position, state.velocity, state.attitude, state.angular_velocity,
                                state.rotor_speeds, self._work)

    def _kept(self) -> VehicleState:
        """The state in work[Y], remembered as the one loaded there. Built from the kernel's tuples
        (`state_parts`): a third of a compiled step went to `tolist()` and `from_flat`'s slices."""
        self._loaded_state = state = self._state_in_work()
        return state

    def _state_in_work(self) -> VehicleState:
        return state_from_parts(*compiled.state_parts(self._work, compiled.Y, self.attitude_size))

    def step(self, state: VehicleState, command: Sequence[float], dt: float,
             wind: Vector3 | None = None) -> VehicleState:
        """One RK4 step of dt seconds under a constant rotor speed command, in compiled code."""
        # The usual step, in flight and OK, without `advance`'s loop: a user's `state = model.step(...)`
        # loop pays for every call here. Any other end is `advance`'s (work[Y] still holds `state`).
        self._load_air(wind)
        self._load(state, command, dt)
        stepped = compiled.step_state(self.kind, dt, self._constants, self._rotors, self.ground, self._work,
                                      STATE_LAYOUT)
        if stepped is not None:  # made in C as state_from_parts makes it: 0.4 of the 2 us left after the kernel
            self._loaded_state = stepped
            return stepped
        current, _, error = self.advance(state, command, dt, 1, wind)
        if error is not None:
            raise error
        return current

    def turbulent_steps(self, state: VehicleState, command: Sequence[float], dt: float, steps: int, *,
                        figures: np.ndarray, filters: np.ndarray, noise: np.ndarray, at: int,
                        wind: Vector3) -> tuple[VehicleState, int, bool, Vector3]:
        """Up to `steps` steps in a mean wind and Dryden turbulence in one kernel call, each after the air's own
        step, as `WindField.step` and then `step` take them (`cores.advance_in_air` calls it): (the state after
        the last good step, the steps taken, whether all were, the wind of the last step whose air was taken).

        `figures` are the air's (wind.KERNEL_FIGURES), `filters` the turbulence's (stepped in place), noise[at:]
        its draws, and `wind` the wind of the step before. When a step does not end OK its air has been taken
        and the wind returned is that step's, for the caller to take the step on its own (`advance`).
        """
        self._load_air(wind)
        self._load(state, command, dt)
        taken, status = compiled.turbulent_steps(self.kind, dt, steps, self._constants, self._rotors, self.ground,
                                                 self._work, figures, filters, noise, at)
        row = self._wind_row
        return self._kept() if taken else state, taken, status == compiled.OK, (row[0], row[1], row[2])

    def _load_air(self, wind: Vector3 | None) -> None:
        if wind is None:
            if self._air_on:  # still air, the usual case, sets nothing: a numpy item store is 5 % of a step
                self._constants[self._air_index] = 0.0
                self._air_on = False
        else:
            self._constants[self._air_index] = 1.0
            self._air_on = True
            row = self._wind_row
            row[0], row[1], row[2] = wind

    def advance(self, state: VehicleState, command: Sequence[float], dt: float, steps: int,
                wind: Vector3 | None = None) -> tuple[VehicleState, int, ArithmeticError | None]:
        """`steps` steps under one command and one wind (m/s NED, None: still air unmodelled): (the state after
        the last good step, steps taken, the error or None).

        Fewer steps are taken only when one raises (gimbal lock, a blown-up state); the state
        returned is then the one before it, as a halted simulator keeps it.
        """
        self._load_air(wind)
        if steps == 1:  # one step (each step of a flight in moving air): step's kernel call, the state's parts back
            self._load(state, command, dt)
            stepped = compiled.step_state(self.kind, dt, self._constants, self._rotors, self.ground, self._work,
                                          STATE_LAYOUT)
            if stepped is not None:
                self._loaded_state = stepped
                return stepped, 1, None
            # any other end: work[Y] still holds `state`, and the loop below takes that step again, its way
        current, taken = state, 0
        while taken < steps:
            self._load(current, command, dt)
            done, status = compiled.steps(self.kind, dt, steps - taken, self._constants, self._rotors, self.ground,
                                          self._work)
            if done:
                current, taken = self._kept(), taken + done
            if status == compiled.OK:
                break
            self._loaded_state = None
            if status == compiled.ON_GROUND:  # work[OUT] is the step's end, checked; the ground settles it
                current, taken = self._constrain(self._work[compiled.OUT].tolist()), taken + 1
                continue
            try:  # the step the kernel would not end: the reference raises its error (or, near it, takes it)
                current = MultirotorModel.step(self, current, command, dt, wind)
            except (GimbalLockError, NonFiniteStateError) as error:
                return current, taken, error
            taken += 1
        return current, taken, None


    def run_schedule(self, state: VehicleState, schedule: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
                     dt: float, steps: int) -> tuple[VehicleState, int, ArithmeticError | None]:
        """`steps` steps from state at t = 0 under a command schedule (base, gains, frequencies, phases;
        `compiled.scheduled_command`) sampled at each RK4 stage: (the last good state, steps taken, the error).

        The study's fixed-step run in one call; the ground is not applied, as in the study's models.
        """
        compiled.load_state(state.position, state.velocity, state.attitude, state.angular_velocity,
                            state.rotor_speeds, self._work)
        self._loaded_state = None
        self._load_air(None)
        taken, status = compiled.scheduled_steps(self.kind, dt, steps, *schedule, self._constants, self._rotors,
                                                 self._work)
        last = self._state_in_work()
        if status == compiled.OK:
            return last, taken, None
        n = self.rotor_count
        start, middle, end = (self._work[row, :n].tolist() for row in (compiled.U, compiled.U_MIDDLE, compiled.U_END))
        try:  # the reference's error and message for the step the kernel would not end
            replayed = self.step_inputs(last, start, middle, end, dt)
        except (GimbalLockError, NonFiniteStateError) as error:
            return last, taken, error
        return replayed, taken + 1, ArithmeticError(
            f'the compiled kernel stopped at step {taken + 1} (status {status}) where the Python model goes on')


class CompiledQuaternionModel(CompiledStep, QuaternionModel):
    """The quaternion model, stepped in compiled code."""

    kind = compiled.QUATERNION


class CompiledEulerModel(CompiledStep, EulerModel):
    """The Euler-angle model, stepped in compiled code; gimbal lock raises as the Python model does."""

    kind = compiled.EULER


COMPILED_MODELS: dict[str, type[MultirotorModel]] = {
    'quaternion': CompiledQuaternionModel,
    'euler': CompiledEulerModel,
}


def check() -> None:
    """Step each compiled model once against its Python model: bootstrap runs this after the build."""
    for name, model_class in COMPILED_MODELS.items():
        compiled_model, reference = model_class(), make_model(name)
        state = reference.initial_state(position=(0.0, 0.0, -1.0), rotor_speeds=[400.0] * reference.rotor_count)
        command = [450.0] * reference.rotor_count
        if compiled_model.step(state, command, 1e-3) != reference.step(state, command, 1e-3):
            raise SystemExit(f'the compiled {name} model does not step as its Python model')
    print(f'the compiled kernels ({compiled.load_state.__module__}) load and step as the Python models')


if __name__ == '__main__':
    check()
