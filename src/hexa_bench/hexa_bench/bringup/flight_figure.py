"""flight.png of every run: what each vehicle flew, from the bag, against its setpoints.

Four panels, one colour per vehicle: the xy track seen from above with the setpoint positions
marked, and altitude, heading and position error against sim time (setpoints dashed); in moving
air a fifth, the wind the first vehicle felt, and the mean wind's direction beside the track.
Attitude mode holds only the altitude, so there the error is the vertical one, as in the
summary.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

from hexa_bench.bringup.flight_summary import setpoint_error, target_at
from hexa_bench.bringup.scenario import FlownVehicle, Scenario
from hexa_bench.recording.recorded_topics import flown_odometry
from hexa_bench.recording.recorder import read_raw, read_recording
from hexa_bench.thinning import Thinned
from hexa_common.core.rotations import heading
from hexa_common.ros.cdr.stamped import serialized_odometry
from hexa_common.ros.interface import WIND


def plot_flight(path: Path, scenario: Scenario, vehicles: Sequence[FlownVehicle], bag: Path) -> Path | None:
    """Draw the figure into path; None when the bag holds no odometry of these vehicles. The bag is read
    a message at a time, each vehicle's track thinned to MAX_POINTS or so."""
    tracks = {flown_odometry(bool(scenario.sensors)).under(v.namespace): (v, Thinned()) for v in vehicles}
    last: dict[str, float] = {}
    for topic, _time, data in read_raw(bag, topics=tracks):
        odometry = serialized_odometry(data)
        t = odometry.stamp_ns * 1e-9
        if t <= last.get(topic, -math.inf):
            continue  # a republished copy
        last[topic] = t
        vehicle, points = tracks[topic]
        position = odometry.position
        target = target_at(scenario, vehicle.start, t)
        points.add((t, *position, *target, math.degrees(heading(odometry.orientation)),
                    setpoint_error(scenario, position, target)))
    if not last:
        return None
    import matplotlib  # here: the suite needs no plotting backend until the run is over

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    winds = _winds(bag, vehicles[0]) if scenario.wind else []
    if winds:  # a third row: the wind the first vehicle felt, beside its track
        figure = plt.figure(figsize=(12, 11))
        grid = figure.add_gridspec(3, 2)
        track, altitude, yaw, error = (figure.add_subplot(grid[r, c]) for r in range(2) for c in range(2))
        wind = figure.add_subplot(grid[2, :])
        times = [w[0] for w in winds]
        for k, name in enumerate(('east', 'north', 'up')):
            wind.plot(times, [w[k + 1] for w in winds], label=name, linewidth=0.8)
        wind.set(title=f'wind felt by {vehicles[0].namespace}', xlabel='sim time [s]', ylabel='wind, ENU [m/s]')
        east, north, _up = scenario.wind['wind_mean']
        speed = math.hypot(east, north)
        if speed:  # the mean wind's direction, beside the track
            track.annotate('', xy=(0.9 + 0.08 * east / speed, 0.1 + 0.08 * north / speed), xytext=(0.9, 0.1),
                           xycoords='axes fraction', arrowprops={'arrowstyle': '->'})
            track.text(0.9, 0.02, f'mean wind {speed:.1f} m/s', transform=track.transAxes, ha='center', fontsize=8)
        axes = [track, altitude, yaw, error, wind]
    else:
        figure, grid_axes = plt.subplots(2, 2, figsize=(12, 8))
        axes = list(grid_axes.flat)
        track, altitude, yaw, error = axes
    for vehicle, thinned in tracks.values():
        if not thinned.points:
            continue
        times, x, y, z, _gx, _gy, gz, headings, errors = zip(*thinned.points)
        line = track.plot(x, y, label=vehicle.namespace)[0]
        colour = line.get_color()
        marks = [target_at(scenario, vehicle.start, s.t) for s in scenario.setpoints]
        track.plot([m[0] for m in marks], [m[1] for m in marks], 'x', color=colour, markersize=8)
        if scenario.trajectory is not None:  # the reference it was sent, dashed under its track
            points = scenario.trajectory.trajectory.points
            track.plot([vehicle.start[0] + p.position[0] for p in points],
                       [vehicle.start[1] + p.position[1] for p in points], '--', color='0.4', linewidth=0.8)
        altitude.plot(times, z, color=colour, label=vehicle.namespace)
        altitude.plot(times, gz, '--', color=colour, linewidth=0.8)
        yaw.plot(times, headings, color=colour, label=vehicle.namespace)
        error.plot(times, errors, color=colour, label=vehicle.namespace)
    what = 'x: setpoints, dashed: reference' if scenario.trajectory is not None else 'x: setpoints'
    track.set(title=f'{scenario.name}: track seen from above ({what})', xlabel='x east [m]',
              ylabel='y north [m]')
    _square_limits(track)
    altitude.set(title='altitude (dashed: setpoint)', xlabel='sim time [s]', ylabel='z up [m]')
    yaw.set(title='heading', xlabel='sim time [s]', ylabel='yaw, ENU from east [deg]')
    error.set(title='vertical error' if scenario.mode == 'attitude' else 'position error', xlabel='sim time [s]',
              ylabel='error [m]')
    for axis in axes:
        axis.grid(alpha=0.3)
        axis.legend(fontsize=8)
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)
    return path


def _winds(bag: Path, vehicle: FlownVehicle) -> list[tuple[float, float, float, float]]:
    """(t, east, north, up) of each wind message the bag holds of the vehicle, thinned as a track."""
    thinned, last = Thinned(), -math.inf
    for _topic, _time, msg in read_recording(bag, topics=[WIND.under(vehicle.namespace)]):
        t = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        if t > last:
            last = t
            thinned.add((t, msg.vector.x, msg.vector.y, msg.vector.z))
    return list(thinned.points)


def _square_limits(axis) -> None:
    """Equal scales on both axes, and at least 1 m of span: a hover's track is a point, and an
    axis of zero span cannot be laid out."""
    (x0, x1), (y0, y1) = axis.get_xlim(), axis.get_ylim()
    half = max(x1 - x0, y1 - y0, 1.0) / 2.0
    cx, cy = (x0 + x1) / 2.0, (y0 + y1) / 2.0
    axis.set_xlim(cx - half, cx + half)
    axis.set_ylim(cy - half, cy + half)
    axis.set_aspect('equal', adjustable='box')
