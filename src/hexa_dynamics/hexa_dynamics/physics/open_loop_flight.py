"""A short open-loop flight of the physics core, printed as a table.

Take-off at 8 % over hover speed, a hover, a roll pulse from a left/right rotor difference,
and a yaw pulse from a spin-direction difference; both attitude models fly the same
commands, and the table shows where they end up and how far apart.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence

from hexa_common.core.vehicle import VehicleParameters, load_vehicle_file
from hexa_dynamics.physics.model import EulerModel, QuaternionModel
from hexa_dynamics.physics.rigid_body import MultirotorModel
from hexa_dynamics.physics.state import VehicleState


def flight_command(params: VehicleParameters, t: float) -> list[float]:
    """Rotor speeds of the scripted flight at time t, rad/s."""
    hover = params.hover_rotor_speed
    if t < 1.5:
        return [1.08 * hover] * params.rotor_count
    if 2.0 <= t < 2.1:
        # More thrust on the left arms (azimuth in (0, π)) rolls the vehicle right.
        return [hover * (1.0 + 0.02 * math.copysign(1.0, math.sin(a))) for a in params.rotor_angles]
    if 2.1 <= t < 2.2:
        return [hover * (1.0 - 0.02 * math.copysign(1.0, math.sin(a))) for a in params.rotor_angles]
    if 3.0 <= t < 3.5:
        # Clockwise rotors faster: their drag turns the body counter-clockwise seen from above.
        return [hover * (1.0 - 0.03 * d) for d in params.rotor_directions]
    return [hover] * params.rotor_count


def fly(model: MultirotorModel, duration: float, dt: float) -> list[tuple[float, VehicleState]]:
    state = model.initial_state()
    samples = [(0.0, state)]
    steps = round(duration / dt)
    for i in range(steps):
        t = i * dt
        state = model.step(state, flight_command(model.params, t), dt)
        samples.append(((i + 1) * dt, state))
    return samples


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--vehicle', help='vehicle parameter file (default: the Firefly figures)')
    parser.add_argument('--duration', type=float, default=4.0, help='flight time, s')
    parser.add_argument('--dt', type=float, default=1e-3, help='RK4 step, s')
    args = parser.parse_args(argv)
    try:
        params = load_vehicle_file(args.vehicle) if args.vehicle else VehicleParameters()
    except (OSError, ValueError) as error:
        print(f'open_loop_flight: {error}', file=sys.stderr)
        return 2

    quaternion_run = fly(QuaternionModel(params), args.duration, args.dt)
    euler_run = fly(EulerModel(params), args.duration, args.dt)
    print(f'Open-loop flight, {params.rotor_count} rotors, hover speed {params.hover_rotor_speed:.1f} rad/s, '
          f'RK4 dt = {args.dt:g} s (world NED: altitude = -z)')
    print(f'{"t [s]":>6} {"x [m]":>9} {"y [m]":>9} {"alt [m]":>9} {"roll [°]":>9} {"pitch [°]":>9} '
          f'{"yaw [°]":>9} {"ground":>6} {"|Δpos| q-vs-euler [m]":>22}')
    every = max(1, round(0.25 / args.dt))
    model = QuaternionModel(params)
    for (t, state), (_, euler_state) in list(zip(quaternion_run, euler_run))[::every]:
        roll, pitch, yaw = (math.degrees(a) for a in model.euler(state))
        gap = math.dist(state.position, euler_state.position)
        print(f'{t:6.2f} {state.position[0]:9.4f} {state.position[1]:9.4f} {0.0 - state.position[2]:9.4f} '
              f'{roll:9.3f} {pitch:9.3f} {yaw:9.3f} {str(state.on_ground):>6} {gap:22.3e}')
    final = quaternion_run[-1][1]
    print(f'Final altitude {-final.position[2]:.4f} m, speed {math.hypot(*final.velocity):.4f} m/s; '
          f'largest quaternion-vs-Euler position gap '
          f'{max(math.dist(a.position, b.position) for (_, a), (_, b) in zip(quaternion_run, euler_run)):.3e} m')
    return 0


if __name__ == '__main__':
    sys.exit(main())
