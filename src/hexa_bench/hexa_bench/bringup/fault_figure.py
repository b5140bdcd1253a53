"""fault.png of a run with faults: the first vehicle around its first fault, from the bag.

Four panels over [t - 1 s, t + 5 s]: altitude, horizontal error from the setpoint, heading,
and the measured speed of every rotor, with the fault's time marked.
"""

from __future__ import annotations

import math
from pathlib import Path

from hexa_bench.bringup.flight_summary import FlownVehicle, target_at
from hexa_bench.bringup.scenario import Scenario
from hexa_bench.recording.recorder import read_recording
from hexa_bench.recording.topics import topic_in
from hexa_dynamics.physics.rotations import quaternion_to_euler
from hexa_dynamics.ros.conversions import ns_from_time, quaternion_from_msg

BEFORE, AFTER = 1.0, 5.0  # s of sim time shown around the fault


def plot_fault(path: Path, scenario: Scenario, vehicle: FlownVehicle, bag: Path) -> Path | None:
    """Draw the figure into path; None when the scenario has no fault or the bag nothing around it."""
    if not scenario.faults:
        return None
    at = scenario.faults[0].t
    odometry, speeds = {}, {}
    wanted = {topic_in(vehicle.namespace, 'odom'): odometry, topic_in(vehicle.namespace, 'motor_speed'): speeds}
    for topic, _time, message in read_recording(bag):
        if topic not in wanted:
            continue
        t = ns_from_time(message.header.stamp) * 1e-9
        if at - BEFORE <= t <= at + AFTER:
            wanted[topic].setdefault(t, message if topic.endswith('odom') else list(message.velocity))
    if not odometry:
        return None
    import matplotlib  # here: the suite needs no plotting backend unless a fault is flown

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    times = sorted(odometry)
    positions = [odometry[t].pose.pose.position for t in times]
    targets = [target_at(scenario, vehicle.start, t) for t in times]
    heading = [math.degrees(quaternion_to_euler(quaternion_from_msg(odometry[t].pose.pose.orientation))[2])
               for t in times]
    figure, axes = plt.subplots(4, 1, figsize=(8, 9), sharex=True)
    axes[0].plot(times, [p.z for p in positions])
    axes[0].set(ylabel='altitude [m]', title=f'{scenario.name}: {scenario.faults[0].kind} of rotor '
                                             f'{scenario.faults[0].rotor} at {at:g} s ({scenario.vehicle})')
    axes[1].plot(times, [math.hypot(p.x - g[0], p.y - g[1]) for p, g in zip(positions, targets)])
    axes[1].set(ylabel='horizontal error [m]')
    axes[2].plot(times, heading)
    axes[2].set(ylabel='heading [deg]')
    rotor_times = sorted(speeds)
    for rotor in range(len(speeds[rotor_times[0]]) if rotor_times else 0):
        axes[3].plot(rotor_times, [speeds[t][rotor] for t in rotor_times], label=f'rotor {rotor + 1}')
    axes[3].set(ylabel='rotor speed [rad/s]', xlabel='sim time [s]')
    axes[3].legend(ncol=3, fontsize='small')
    for axis in axes:
        axis.axvline(at, color='red', linestyle='--', linewidth=0.8)
        axis.grid(alpha=0.3)
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)
    return path
