"""How far each recorded vehicle drifted from the first: poses.csv, divergence.csv, divergence.png.

Pure Python, no rclpy. A pose sample is (stamp ns, position, scalar-first quaternion), in the
frames the vehicles publish; vehicles are matched by stamp, each stamp counted once.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from hexa_bench.thinning import Thinned
from hexa_common.core.rotations import Quaternion, Vector3, quaternion_angle_between

PoseSample = tuple[int, Vector3, Quaternion]
# (vehicle, sim time s, position distance m, attitude angle rad)
DivergenceRow = tuple[str, float, float, float]


def write_poses(path: Path, poses: Mapping[str, Sequence[PoseSample]]) -> None:
    """Every vehicle's poses, one row per sample; the quaternion in the messages' x, y, z, w order."""
    with path.open('w', newline='') as stream:
        writer = csv.writer(stream)
        writer.writerow(['vehicle', 'stamp_s', 'x', 'y', 'z', 'qx', 'qy', 'qz', 'qw'])
        for vehicle, samples in poses.items():
            for stamp, position, (qw, qx, qy, qz) in samples:
                writer.writerow([vehicle, f'{stamp * 1e-9:.9f}', *(repr(v) for v in (*position, qx, qy, qz, qw))])


def divergence_rows(poses: Mapping[str, Sequence[PoseSample]], vehicles: Sequence[str]) -> list[DivergenceRow]:
    """Position and attitude distance of each vehicle from the first, at every stamp both have."""
    reference = {stamp: (position, attitude) for stamp, position, attitude in poses[vehicles[0]]}
    rows = []
    for vehicle in vehicles[1:]:
        seen = set()
        for stamp, position, attitude in poses[vehicle]:
            base = reference.get(stamp)
            if base is None or stamp in seen:
                continue
            seen.add(stamp)
            rows.append((vehicle, stamp * 1e-9, math.dist(base[0], position),
                         quaternion_angle_between(base[1], attitude)))
    return rows


def write_divergence(folder: Path, poses: Mapping[str, Sequence[PoseSample]], vehicles: Sequence[str],
                     draw: bool = True) -> None:
    """divergence.csv in folder, and divergence.png if `draw` (else `draw_divergence` can make it later)."""
    rows = divergence_rows(poses, vehicles)
    with (folder / 'divergence.csv').open('w', newline='') as stream:
        writer = csv.writer(stream)
        writer.writerow(['vehicle', 'stamp_s', 'position_m', 'attitude_rad'])
        writer.writerows(rows)
    if draw:
        reference = poses[vehicles[0]]
        _save(divergence_figure(rows, vehicles, reference[-1][0] * 1e-9 if reference else 0.0),
              folder / 'divergence.png')


def draw_divergence(folder: Path, vehicles: Sequence[str], reference_end_s: float) -> Path:
    """divergence.png from the divergence.csv in folder: what the bench draws when it stops, drawn later
    by a process that has matplotlib loaded anyway (hexa_suite, for its report)."""
    # Read a row at a time, each vehicle's thinned: the file grows with vehicles x flight length, and held
    # whole it was most of hexa_suite's memory at the end of a long flight of many vehicles.
    kept: dict[str, Thinned] = {}
    with (folder / 'divergence.csv').open(newline='') as stream:
        for row in csv.DictReader(stream):
            kept.setdefault(row['vehicle'], Thinned()).add(
                (float(row['stamp_s']), float(row['position_m']), float(row['attitude_rad'])))
    rows = [(vehicle, *point) for vehicle, points in kept.items() for point in points.points]
    _save(divergence_figure(rows, vehicles, reference_end_s), folder / 'divergence.png')
    return folder / 'divergence.png'


def _save(figure: Any, path: Path) -> None:
    figure.savefig(path, dpi=100)
    import matplotlib.pyplot as plt

    plt.close(figure)


def divergence_figure(rows: Sequence[DivergenceRow], vehicles: Sequence[str], reference_end_s: float) -> Any:
    """The figure: each vehicle's distance from the first; a vehicle whose states stop before the
    first's (an Euler shadow halted at gimbal lock) is marked where its last state is."""
    import matplotlib  # here, so that importing the module needs no plotting backend

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    for vehicle in vehicles[1:]:
        chosen = [r for r in rows if r[0] == vehicle]
        lines = [axes[0].plot([r[1] for r in chosen], [r[2] for r in chosen], label=vehicle)[0],
                 axes[1].plot([r[1] for r in chosen], [r[3] for r in chosen], label=vehicle)[0]]
        if chosen and chosen[-1][1] < reference_end_s - 1e-9:
            last = chosen[-1][1]
            for axis, line in zip(axes, lines):
                axis.axvline(last, color=line.get_color(), linestyle=':')
            axes[0].annotate(f'{vehicle}: no state after {last:.3f} s', (last, chosen[-1][2]),
                             fontsize=8)
    axes[0].set(title=f'Divergence from {vehicles[0]}', ylabel='position [m]')
    axes[1].set(xlabel='sim time [s]', ylabel='attitude [rad]')
    for axis in axes:
        axis.grid(alpha=0.3)
        if len(vehicles) > 1:
            axis.legend(fontsize=8)
    figure.tight_layout()
    return figure
