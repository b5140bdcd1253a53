"""The RK4 step of both attitude models, compiled from C: the same equations as `rigid_body` and `model`.

The kernels are `rk4_kernels.c` beside this file, built by setup.py (with the package, by
colcon) into the extension module `hexa_dynamics_rk4`; `rk4_kernels.h` is the one source of
their layout, which this module re-exports by name. The readable Python models stay the
reference (test_compiled checks the kernels against them to 1e-12 per step and over whole
flights). Frames and layout are theirs: world NED, body FRD, quaternions scalar-first, flat
state [x, y, z, vx, vy, vz, <attitude>, p, q, r, ω_1 .. ω_n]. A kernel reads the vehicle
from two float64 arrays, which `CompiledStep` builds once:

    constants: the vehicle's figures named in CONSTANTS, in that order (`constant_array`);
    rotors[i]: the columns named in ROTOR_COLUMNS (share of thrust, roll, pitch and yaw
               torque per ω², spin sign about z_B (FRD), 1 if its motor has stopped, its hub
               and spin direction for the air's terms),

and works in one scratch array (WORK_ROWS rows of the state's size), so a step allocates
nothing. Each call checks the arrays' types and shapes, and raises on a mismatch.

Why C rather than a JIT: the kernels are a few hundred lines, and numba's LLVM costs every
process that loads it about 125 MB of resident memory and a compile cache to keep warm.
The C is built once, with the package, without fast-math or contraction into fused
multiply-adds, so its results are the reference's IEEE results on every run.

    load_state(position, velocity, attitude, angular_velocity, rotor_speeds, work)
    load_command(command, constants, rotors, work)
    steps(kind, dt, count, constants, rotors, ground, work) -> (taken, status)
    scheduled_steps(kind, dt, count, base, gains, frequencies, phases, constants, rotors, work)
        -> (taken, status)
    state_parts(work, row, attitude) -> (position, velocity, attitude, angular_velocity, rotor_speeds)
    step_state(kind, dt, constants, rotors, ground, work, layout) -> the VehicleState after one OK step (made as
        state_from_parts makes one; layout: state.STATE_LAYOUT), or None
    turbulent_steps(kind, dt, count, constants, rotors, ground, work, air, filters, noise, at) -> (taken, status)
        as `steps`, each step after the air's own (a mean wind, AIR_FIGURES, and Dryden turbulence: the filters
        of `compiled_turbulence`, DRAWS of noise a step), the wind in work[WIND]
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from hexa_dynamics_rk4 import (  # noqa: F401 - re-exported: the kernels and their layout
    AIR_FIGURES,
    COMPILER,
    CONSTANTS,
    DRAWS,
    EULER,
    GIMBAL_LOCK,
    NOT_FINITE,
    OK,
    ON_GROUND,
    OUT,
    OUT_OF_BOUNDS,
    QUATERNION,
    ROTOR_COLUMNS,
    U_END,
    U_MIDDLE,
    WIND,
    WORK_ROWS,
    U,
    Y,
    load_command,
    load_state,
    scheduled_steps,
    state_parts,
    step_state,
    steps,
    turbulent_steps,
)


def constant_array(values: Mapping[str, float]) -> np.ndarray:
    """The kernels' `constants` from the figures by name (CONSTANTS, in lower case); a missing one: KeyError."""
    return np.array([float(values[name.lower()]) for name in CONSTANTS])
