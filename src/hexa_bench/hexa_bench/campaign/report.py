"""What a campaign found: per cell of its grid, the hold rate and the spread of altitude loss and
recovery time, beside the controllability (ACAI) prediction for that stop; summary.json, report.md
and the figures (a heat map of hold rates per rotor and wind, and the distributions).

A cell is one combination of the grid's axes; its samples are the repeats (and any drawn axes).
Medians and 95th percentiles are numpy's (linear interpolation); recovery times are of the flights
that held. Everything is read back from the table, so the report counts what was really flown.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from hexa_bench.campaign.spec import Campaign
from hexa_bench.study.authority import authority
from hexa_common.core.vehicle import VehicleParameters

CELL_FIGURES = ('flights', 'hold_rate', 'altitude_loss_median_m', 'altitude_loss_p95_m', 'recovery_median_s',
                'recovery_p95_s', 'acai', 'controllable')


def parsed(row: Mapping[str, str]) -> dict[str, Any]:
    """A table row as values: numbers as floats, True/False as booleans, names as they are."""
    out: dict[str, Any] = {}
    for key, text in row.items():
        if text in ('True', 'False'):
            out[key] = text == 'True'
            continue
        try:
            out[key] = float(text)
        except ValueError:
            out[key] = text
    return out


def cells(campaign: Campaign, rows: Sequence[Mapping[str, Any]],
          vehicles: Mapping[str, VehicleParameters]) -> list[dict[str, Any]]:
    """One entry per grid cell, in the grid's order: its axis values and its figures."""
    axes = list(campaign.grid)
    groups: dict[tuple[Any, ...], list[Mapping[str, Any]]] = {}
    for row in rows:
        groups.setdefault(tuple(row[a] for a in axes), []).append(row)
    predictions: dict[tuple[str, int, float], Any] = {}
    out = []
    for key, members in sorted(groups.items(), key=lambda item: min(r['index'] for r in item[1])):
        cell = dict(zip(axes, key))
        held = [r for r in members if r['held']]
        losses = [r['altitude_loss_m'] for r in members if not r['crashed']]
        recoveries = [r['recovery_time_s'] for r in held]
        rotor, kept = int(cell.get('rotor', 0)), float(cell.get('efficiency', 0.0))
        which = (cell['vehicle'], rotor, kept)
        if which not in predictions:
            vehicle = vehicles[cell['vehicle']]
            efficiency = None if not rotor or kept == 0.0 else [kept if k == rotor - 1 else 1.0
                                                                 for k in range(vehicle.rotor_count)]
            predictions[which] = authority(vehicle, (rotor,) if rotor and kept == 0.0 else (), efficiency)
        prediction = predictions[which]
        cell.update(flights=len(members), hold_rate=len(held) / len(members),
                    altitude_loss_median_m=_percentile(losses, 50), altitude_loss_p95_m=_percentile(losses, 95),
                    recovery_median_s=_percentile(recoveries, 50), recovery_p95_s=_percentile(recoveries, 95),
                    acai=prediction.acai, controllable=prediction.controllable)
        out.append(cell)
    return out


def _percentile(values: Sequence[float], q: float) -> float:
    return float(np.percentile(values, q)) if values else math.nan


def write(output: Path, campaign: Campaign, rows: Sequence[Mapping[str, Any]],
          vehicles: Mapping[str, VehicleParameters], timing: Mapping[str, float], *,
          figures: bool = True) -> list[dict]:
    """summary.json, report.md and (with figures) heatmap.png and distributions.png; the cells."""
    table = cells(campaign, rows, vehicles)
    summary = {'campaign': campaign.name, 'description': campaign.description, 'seed': campaign.seed,
               'flights': len(rows), 'samples': campaign.size, 'duration_s': campaign.duration,
               'timing': dict(timing), 'cells': table}
    (output / 'summary.json').write_text(json.dumps(summary, indent=2) + '\n')
    axes = [a for a in campaign.grid if len(campaign.grid[a]) > 1]  # the others are in the file
    head = [*axes, *CELL_FIGURES]
    lines = [f'# Campaign `{campaign.name}`', '', campaign.description, '',
             f'{len(rows)} flights of {campaign.duration:g} s (seed {campaign.seed}, {campaign.repeats} per cell), '
             f'in {timing.get("wall_s", 0.0):.1f} s of wall time; every figure from `flights.csv`. Hold: not crashed '
             'and back within 0.1 m of the altitude and 0.3 m horizontally by the end; ACAI: the controllability '
             'index of the stop at hover (Du et al.; > 0: the linearised hover, yaw included, is controllable). '
             'turbulence is W20 in m/s (MIL-F-8785C: light 7.72, moderate 15.4); recovery 0: it never left the band.',
             '',
             '| ' + ' | '.join(head) + ' |', '|' + '---|' * len(head)]
    for cell in table:
        lines.append('| ' + ' | '.join(_cell_text(cell[name]) for name in head) + ' |')
    (output / 'report.md').write_text('\n'.join(lines) + '\n')
    if figures:
        _figures(output, campaign, rows, table)
    return table


def _cell_text(value: Any) -> str:
    if isinstance(value, bool):
        return 'yes' if value else 'no'
    if isinstance(value, float):
        if abs(value) < 1e-9:  # e.g. an ACAI of -5.6e-17: the hover wrench on the boundary, to round-off
            return '0'
        return 'n/a' if math.isnan(value) else (f'{value:.0f}' if value == int(value) and abs(value) > 1 else
                                                f'{value:.3g}')
    return str(value)


def _figures(output: Path, campaign: Campaign, rows: Sequence[Mapping[str, Any]], table: Sequence[dict]) -> None:
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    vehicles = list(campaign.grid['vehicle'])
    rotors = sorted({int(c['rotor']) for c in table})
    winds = sorted({(c['wind_speed'], c['turbulence']) for c in table})
    figure, axes = plt.subplots(1, len(vehicles), figsize=(5.5 * len(vehicles), 4), squeeze=False,
                                constrained_layout=True)
    for axis, vehicle in zip(axes[0], vehicles):
        grid = np.full((len(winds), len(rotors)), np.nan)
        counts: dict[tuple[int, int], list[float]] = {}
        for c in table:
            if c['vehicle'] == vehicle:
                counts.setdefault((winds.index((c['wind_speed'], c['turbulence'])), rotors.index(int(c['rotor']))),
                                  []).append(c['hold_rate'] * c['flights'])
        for (i, j), held in counts.items():
            flown = sum(c['flights'] for c in table if c['vehicle'] == vehicle and int(c['rotor']) == rotors[j]
                        and (c['wind_speed'], c['turbulence']) == winds[i])
            grid[i, j] = sum(held) / flown
        image = axis.imshow(grid, vmin=0.0, vmax=1.0, cmap='RdYlGn', aspect='auto', origin='lower')
        axis.set(title=vehicle, xlabel='rotor stopped', ylabel='wind m/s, W20 m/s', xticks=range(len(rotors)),
                 xticklabels=[str(r) for r in rotors], yticks=range(len(winds)),
                 yticklabels=[f'{w:g}, {t:.3g}' for w, t in winds])
        for (i, j), value in np.ndenumerate(grid):
            if not math.isnan(value):
                axis.text(j, i, f'{value:.0%}', ha='center', va='center', fontsize=8)
    figure.colorbar(image, ax=axes[0].tolist(), label='hold rate')
    figure.suptitle(f'{campaign.name}: hold rate per rotor and wind')
    figure.savefig(output / 'heatmap.png', dpi=100)
    plt.close(figure)
    figure, (loss, recovery) = plt.subplots(1, 2, figsize=(11, 4))
    for vehicle in vehicles:
        mine = [r for r in rows if r['vehicle'] == vehicle]
        loss.hist([r['altitude_loss_m'] for r in mine if not r['crashed']], bins=30, alpha=0.6, label=vehicle)
        recovery.hist([r['recovery_time_s'] for r in mine if r['held']], bins=30, alpha=0.6, label=vehicle)
    loss.set(title='altitude loss after the failure', xlabel='m', ylabel='flights')
    recovery.set(title='recovery time (flights that held)', xlabel='s', ylabel='flights')
    for axis in (loss, recovery):
        axis.legend(fontsize=8)
        axis.grid(alpha=0.3)
    figure.tight_layout()
    figure.savefig(output / 'distributions.png', dpi=100)
    plt.close(figure)
