"""fault.png of a run with faults: every vehicle around the first fault, from the bag.

One column per vehicle (the rotor-failure scenario flies both layouts side by side), four
panels over [t - 1 s, t + 5 s]: altitude, horizontal error from the setpoint, heading, and
the measured speed of every rotor, with the fault's time marked.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

from hexa_bench.bringup.flight_summary import target_at
from hexa_bench.bringup.scenario import FlownVehicle, Scenario
from hexa_bench.recording.recorded_topics import flown_odometry
from hexa_bench.recording.recorder import read_recording
from hexa_common.core.rotations import heading
from hexa_common.ros.conversions import ns_from_time, quaternion_from_msg
from hexa_common.ros.interface import MOTOR_SPEED

BEFORE, AFTER = 1.0, 5.0  # s of sim time shown around the fault


def plot_fault(path: Path, scenario: Scenario, vehicles: Sequence[FlownVehicle], bag: Path) -> Path | None:
    """Draw the figure into path; None when the scenario has no fault or the bag nothing around it."""
    if not scenario.faults or not vehicles:
        return None
    at = scenario.faults[0].t
    odometry: dict[str, dict[float, object]] = {v.namespace: {} for v in vehicles}
    speeds: dict[str, dict[float, list[float]]] = {v.namespace: {} for v in vehicles}
    judged = flown_odometry(bool(scenario.sensors))  # the truth
    wanted = {judged.under(v.namespace): odometry[v.namespace] for v in vehicles}
    wanted |= {MOTOR_SPEED.under(v.namespace): speeds[v.namespace] for v in vehicles}
    for topic, _time, message in read_recording(bag, topics=wanted):
        t = ns_from_time(message.header.stamp) * 1e-9
        if at - BEFORE <= t <= at + AFTER:
            wanted[topic].setdefault(t, message if topic.endswith(judged.name) else list(message.velocity))
    if not any(odometry.values()):
        return None
    import matplotlib  # here: the suite needs no plotting backend unless a fault is flown

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(4, len(vehicles), figsize=(8 * len(vehicles), 9), sharex=True, squeeze=False)
    fault = scenario.faults[0]
    figure.suptitle(f'{scenario.name}: {fault.kind} of rotor {fault.rotor} at {at:g} s')
    for column, vehicle in zip(axes.T, vehicles):
        _plot_vehicle(column, scenario, vehicle, odometry[vehicle.namespace], speeds[vehicle.namespace])
        for axis in column:
            axis.axvline(at, color='red', linestyle='--', linewidth=0.8)
            axis.grid(alpha=0.3)
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)
    return path


def _plot_vehicle(axes, scenario: Scenario, vehicle: FlownVehicle, odometry: dict, speeds: dict) -> None:
    times = sorted(odometry)
    positions = [odometry[t].pose.pose.position for t in times]
    targets = [target_at(scenario, vehicle.start, t) for t in times]
    headings = [math.degrees(heading(quaternion_from_msg(odometry[t].pose.pose.orientation))) for t in times]
    axes[0].plot(times, [p.z for p in positions])
    axes[0].set(ylabel='altitude [m]', title=f'{vehicle.namespace} ({vehicle.vehicle_file})')
    axes[1].plot(times, [math.hypot(p.x - g[0], p.y - g[1]) for p, g in zip(positions, targets)])
    axes[1].set(ylabel='horizontal error [m]')
    axes[2].plot(times, headings)
    axes[2].set(ylabel='heading [deg]')
    rotor_times = sorted(speeds)
    for rotor in range(len(speeds[rotor_times[0]]) if rotor_times else 0):
        axes[3].plot(rotor_times, [speeds[t][rotor] for t in rotor_times], label=f'rotor {rotor + 1}')
    axes[3].set(ylabel='rotor speed [rad/s]', xlabel='sim time [s]')
    axes[3].legend(ncol=3, fontsize='small')
