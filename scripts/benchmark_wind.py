"""The suite in moving air: tracking under turbulence, a rotor failure in it, and what the air costs a step.

All flights are the pure closed loop (`hexa_bench.study.closed_loop`, `hexa_control.control.loop`:
the controller code and compiled physics the nodes run, no ROS), seeded, so each figure is
reproduced exactly by running this again; only the per-step costs depend on the machine.

  tracking     hover at 2 m for 20 s and the 2 m square of `waypoints`, 3 m/s mean wind plus light
               and moderate Dryden turbulence (MIL-F-8785C), both layouts, beside still air (the
               baseline, same run); settled RMS position error: from 4 s on for the hover, over the
               last 2 s of each 4 s leg for the square (the transients of its 2 m jumps left out)
  rotor fault  rotor 1 stops at 8 s of a 2 m hover (the controller is not told: it finds it), in
               moderate turbulence, both layouts, 3 seeds each: peak altitude loss after the fault,
               and whether it holds (no ground contact, tilt under 60 degrees, back within 0.3 m)
  cost         one RK4 step, Python and compiled, without the air, with it, and the turbulence sample

A benchmark, not a test; the flights' bounds are asserted by the tests (test_controller_flight).
"""

from __future__ import annotations

import dataclasses
import math
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np
from benchmark_scale import head_commit

from hexa_bench.bringup.graph import vehicle_path
from hexa_bench.study.closed_loop import fly
from hexa_common.core.rotations import yaw_quaternion
from hexa_common.core.vehicle import load_vehicle_file
from hexa_control.control.controller import CascadedController, ControllerGains
from hexa_control.control.interfaces import FlightState, Setpoint
from hexa_control.control.loop import ControlLoop
from hexa_dynamics.physics.compiled_model import CompiledQuaternionModel
from hexa_dynamics.physics.compiled_turbulence import CompiledDrydenTurbulence
from hexa_dynamics.physics.cores import advance_in_air
from hexa_dynamics.physics.model import QuaternionModel
from hexa_dynamics.physics.turbulence import DrydenTurbulence
from hexa_dynamics.physics.wind import WindField, WindSettings, turbulence_level

ROOT = Path(__file__).resolve().parents[1]
LAYOUTS = ('firefly.yaml', 'firefly_ppnnpn.yaml')
LEVELS = ('still', 'light', 'moderate')
ALTITUDE = 2.0  # m
MEAN = (0.0, 3.0, 0.0)  # m/s NED: 3 m/s from the west (east-going), as the gusty scenario


def square(t: float) -> Setpoint:
    """The waypoints scenario's 2 m square at 2 m, NED, a corner every 4 s from 2 s."""
    corners = [(0.0, 0.0), (2.0, 0.0), (2.0, 2.0), (0.0, 2.0), (0.0, 0.0)]
    north, east = corners[min(len(corners) - 1, max(0, int((t - 2.0) // 4.0) + 1))] if t >= 2.0 else corners[0]
    return Setpoint((north, east, -ALTITUDE))


def tracking_rms(layout: str, level: str, setpoint_at, seconds: float, *, settled, seed: int = 1) -> float:
    """Settled RMS error (m) of one flight; level 'still' flies still air, unmodelled."""
    params = load_vehicle_file(str(vehicle_path(layout)))
    model = CompiledQuaternionModel(params)
    air = None if level == 'still' else WindField(
        WindSettings(mean=MEAN, turbulence=turbulence_level(level), seed=seed), '/hexa1', ALTITUDE)
    state = model.initial_state(position=(0.0, 0.0, -ALTITUDE), quaternion=yaw_quaternion(0.0),
                                rotor_speeds=[params.hover_rotor_speed] * params.rotor_count)
    samples = fly(model, CascadedController(params), state, setpoint_at, seconds, air=air)
    errors = [np.subtract(s.state.position, s.setpoint.position) for s in samples if settled(s.time)]
    return math.sqrt(float(np.mean(np.sum(np.square(errors), axis=1))))


def rotor_fault(layout: str, seed: int, fail_at: float = 8.0, end: float = 20.0) -> tuple[float, bool]:
    """(peak altitude loss after the fault, m; whether it holds), rotor 1 stopping at fail_at, not told."""
    params = load_vehicle_file(str(vehicle_path(layout)))
    faulty = dataclasses.replace(params, rotor_failed=[i == 0 for i in range(params.rotor_count)])
    healthy, broken = CompiledQuaternionModel(params), CompiledQuaternionModel(faulty)
    air = WindField(WindSettings(mean=MEAN, turbulence=turbulence_level('moderate'), seed=seed), '/hexa1',
                    ALTITUDE)
    loop = ControlLoop(params, ControllerGains(), 'position')
    loop.on_setpoint(Setpoint((0.0, 0.0, -ALTITUDE)), 0)
    state = healthy.initial_state(position=(0.0, 0.0, -ALTITUDE), rotor_speeds=[params.hover_rotor_speed] * 6)
    lowest, worst_tilt, final = -ALTITUDE, 0.0, state
    for period in range(round(end / 0.004)):
        stamp = period * 4_000_000
        t = stamp * 1e-9
        model = broken if t >= fail_at else healthy
        loop.on_rotor_speeds(state.rotor_speeds, stamp)
        output = loop.on_state(FlightState(state.position, state.velocity, model.quaternion(state),
                                           state.angular_velocity), stamp)
        for k in range(4):
            wind = air.step(t + k * 1e-3, -state.position[2], state.velocity, 1e-3)
            state, taken, error = model.advance(state, output.rotor_speeds, 1e-3, 1, wind)
            if error is not None or state.on_ground:
                return ALTITUDE, False
        if t >= fail_at:
            lowest = max(lowest, state.position[2])
            q = state.attitude
            worst_tilt = max(worst_tilt, math.degrees(math.acos(min(1.0, 1.0 - 2.0 * (q[1] ** 2 + q[2] ** 2)))))
        final = state
    back = abs(final.position[2] + ALTITUDE) < 0.3 and math.hypot(final.position[0], final.position[1]) < 0.3
    return lowest + ALTITUDE, worst_tilt < 60.0 and back


CONTROL_PERIOD_LOOP = 'one at a time (WindField.step, then model.step)'
CONTROL_PERIOD_KERNEL = 'in the kernel, 4 a call (advance_in_air, as the world and campaigns take them)'


def step_costs(repeats: int = 7, calls: int = 3000) -> dict[str, float]:
    """Median µs per call of one RK4 step, still air and modelled air, and of one turbulence sample."""
    costs = {}
    params = load_vehicle_file(str(vehicle_path('firefly.yaml')))
    for name, model in (('Python', QuaternionModel(params)), ('compiled', CompiledQuaternionModel(params))):
        state = model.initial_state(position=(0.0, 0.0, -5.0), velocity=(1.0, 0.5, 0.0),
                                    rotor_speeds=[params.hover_rotor_speed] * 6)
        command = [params.hover_rotor_speed] * 6
        for label, wind in (('still air', None), ('air modelled', (1.0, 2.0, 0.0))):
            samples = []
            for _ in range(repeats):
                start = time.perf_counter()
                for _ in range(calls):
                    model.step(state, command, 1e-3, wind)
                samples.append((time.perf_counter() - start) / calls * 1e6)
            costs[f'{name} RK4 step, {label}'] = statistics.median(samples)
    for name, turbulence_class in (('turbulence.py, the reference', DrydenTurbulence),
                                   ('compiled, stepped alone (WindField.step)', CompiledDrydenTurbulence)):
        turbulence = turbulence_class(turbulence_level('moderate'), 1.0, np.random.default_rng(0), ALTITUDE)
        samples = []
        for _ in range(repeats):
            start = time.perf_counter()
            for _ in range(calls):
                turbulence.step(ALTITUDE, 3.0, 1e-3)
            samples.append((time.perf_counter() - start) / calls * 1e6)
        costs[f'Dryden turbulence sample (three axes), {name}'] = statistics.median(samples)
    costs.update(turbulent_step_costs(params, repeats, calls))
    return costs


def turbulent_step_costs(params, repeats: int, calls: int) -> dict[str, float]:
    """Median µs per physics step of a compiled vehicle and its air in moderate turbulence, both ways the same
    floats come: a step at a time (the air's step, then the model's), and advance_in_air's kernel calls, a
    control period (4 steps) a call, as the world and campaigns take them."""
    model = CompiledQuaternionModel(params)
    start = model.initial_state(position=(0.0, 0.0, -ALTITUDE), rotor_speeds=[params.hover_rotor_speed] * 6)
    command = (params.hover_rotor_speed,) * 6
    settings = WindSettings(mean=(3.0, 0.0, 0.0), turbulence=turbulence_level('moderate'), seed=1)
    period, costs = 4, {}
    for label in (CONTROL_PERIOD_LOOP, CONTROL_PERIOD_KERNEL):
        air, samples = WindField(settings, '/hexa1', height=ALTITUDE), []
        for _ in range(repeats):
            state, begin = start, time.perf_counter()
            for _ in range(calls // period):
                if label == CONTROL_PERIOD_KERNEL:
                    state, _, _ = advance_in_air(model, state, command, 1e-3, period, air=air, time_at=lambda k: 0.0)
                    continue
                for _ in range(period):
                    state = model.step(state, command, 1e-3, air.step(0.0, -state.position[2], state.velocity, 1e-3))
            samples.append((time.perf_counter() - begin) / (calls // period * period) * 1e6)
        costs[f'compiled RK4 step and its air in moderate turbulence, {label}'] = statistics.median(samples)
    return costs


def main() -> int:
    commit = head_commit()
    print(f'Written by `bash scripts/benchmark.sh wind` at {commit} on {time.strftime("%Y-%m-%d")}, '
          f'{platform.machine()} with {os.cpu_count()} CPUs. Pure closed loop, compiled physics, 1 kHz physics, '
          f'250 Hz control, mean wind 3 m/s; seeded: the flight figures reproduce exactly.')
    print('| layout | air | hover settled RMS, cm | waypoints settled RMS, cm |')
    print('|---|---|---|---|')
    for layout in LAYOUTS:
        for level in LEVELS:
            hover = tracking_rms(layout, level, lambda t: Setpoint((0.0, 0.0, -ALTITUDE)), 20.0,
                                 settled=lambda t: t >= 4.0)
            square_rms = tracking_rms(layout, level, square, 22.0,
                                      settled=lambda t: t >= 2.0 and (t - 2.0) % 4.0 >= 2.0)
            label = 'still air (unmodelled)' if level == 'still' else f'3 m/s mean, {level}'
            print(f'| {layout} | {label} | {hover * 100:.2f} | {square_rms * 100:.2f} |', flush=True)
    print('Rotor 1 stops at 8 s of a 2 m hover in moderate turbulence (the controller finds it), seeds 1-3:')
    print('| layout | peak altitude loss, m (per seed) | holds |')
    print('|---|---|---|')
    for layout in LAYOUTS:
        runs = [rotor_fault(layout, seed) for seed in (1, 2, 3)]
        print(f'| {layout} | {", ".join(f"{loss:.3f}" for loss, _ in runs)} | '
              f'{", ".join("yes" if held else "no" for _, held in runs)} |', flush=True)
    print('What the air costs one step (median of 7 x 3000 calls, µs):')
    costs = step_costs()
    for name, cost in costs.items():
        print(f'  {name}: {cost:.2f}')
    for name in ('Python', 'compiled'):
        ratio = costs[f'{name} RK4 step, air modelled'] / costs[f'{name} RK4 step, still air']
        print(f'  {name}: the air costs {ratio:.2f}x the step without it')
    loop, kernel = (costs[f'compiled RK4 step and its air in moderate turbulence, {label}']
                    for label in (CONTROL_PERIOD_LOOP, CONTROL_PERIOD_KERNEL))
    print(f'  compiled in turbulence: the kernel takes a step and its air in {kernel / loop:.2f}x the time of the '
          'two one at a time')
    return 0


if __name__ == '__main__':
    sys.exit(main())
