"""flight.png of every run: what each vehicle flew, from the bag, against its setpoints.

Four panels, one colour per vehicle: the xy track seen from above with the setpoint positions
marked, and altitude, heading and position error against sim time (setpoints dashed).
Attitude mode holds only the altitude, so there the error is the vertical one, as in the
summary.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

from hexa_bench.bringup.flight_summary import FlownVehicle, setpoint_error, target_at
from hexa_bench.bringup.scenario import Scenario
from hexa_bench.recording.recorder import read_recording
from hexa_bench.recording.topics import topic_in
from hexa_dynamics.physics.rotations import heading
from hexa_dynamics.ros.conversions import ns_from_time, quaternion_from_msg


def plot_flight(path: Path, scenario: Scenario, vehicles: Sequence[FlownVehicle], bag: Path) -> Path | None:
    """Draw the figure into path; None when the bag holds no odometry of these vehicles."""
    tracks: dict[str, dict[float, object]] = {v.namespace: {} for v in vehicles}
    wanted = {topic_in(v.namespace, 'odom'): tracks[v.namespace] for v in vehicles}
    for topic, _time, message in read_recording(bag, topics=wanted):
        wanted[topic].setdefault(ns_from_time(message.header.stamp) * 1e-9, message)
    if not any(tracks.values()):
        return None
    import matplotlib  # here: the suite needs no plotting backend until the run is over

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(2, 2, figsize=(12, 8))
    track, altitude, yaw, error = axes.flat
    for vehicle in vehicles:
        states = tracks[vehicle.namespace]
        times = sorted(states)
        if not times:
            continue
        positions = [states[t].pose.pose.position for t in times]
        targets = [target_at(scenario, vehicle.start, t) for t in times]
        line = track.plot([p.x for p in positions], [p.y for p in positions], label=vehicle.namespace)[0]
        colour = line.get_color()
        marks = [target_at(scenario, vehicle.start, s.t) for s in scenario.setpoints]
        track.plot([m[0] for m in marks], [m[1] for m in marks], 'x', color=colour, markersize=8)
        altitude.plot(times, [p.z for p in positions], color=colour, label=vehicle.namespace)
        altitude.plot(times, [g[2] for g in targets], '--', color=colour, linewidth=0.8)
        yaw.plot(times, [math.degrees(heading(quaternion_from_msg(states[t].pose.pose.orientation))) for t in times],
                 color=colour, label=vehicle.namespace)
        errors = [setpoint_error(scenario, (p.x, p.y, p.z), g) for p, g in zip(positions, targets)]
        error.plot(times, errors, color=colour, label=vehicle.namespace)
    track.set(title=f'{scenario.name}: track seen from above (x: setpoints)', xlabel='x east [m]',
              ylabel='y north [m]')
    _square_limits(track)
    altitude.set(title='altitude (dashed: setpoint)', xlabel='sim time [s]', ylabel='z up [m]')
    yaw.set(title='heading', xlabel='sim time [s]', ylabel='yaw, ENU from east [deg]')
    error.set(title='vertical error' if scenario.mode == 'attitude' else 'position error', xlabel='sim time [s]',
              ylabel='error [m]')
    for axis in axes.flat:
        axis.grid(alpha=0.3)
        axis.legend(fontsize=8)
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)
    return path


def _square_limits(axis) -> None:
    """Equal scales on both axes, and at least 1 m of span: a hover's track is a point, and an
    axis of zero span cannot be laid out."""
    (x0, x1), (y0, y1) = axis.get_xlim(), axis.get_ylim()
    half = max(x1 - x0, y1 - y0, 1.0) / 2.0
    cx, cy = (x0 + x1) / 2.0, (y0 + y1) / 2.0
    axis.set_xlim(cx - half, cx + half)
    axis.set_ylim(cy - half, cy + half)
    axis.set_aspect('equal', adjustable='box')
