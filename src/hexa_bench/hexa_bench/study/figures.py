"""The study's figures: the paper's Figs. 2, 3 and 4 from this run's results, and the convergence plot.

Each figure comes from a function that returns it (the tests read its lines, labels and
notes), and `plot_figures` saves them. A series keeps one colour and one marker in every
panel: the colour says the model, the line and marker the integrator.
"""

from __future__ import annotations

import textwrap
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from hexa_bench.study.results import CostRow, PitchOver, PrescribedLoop

MODELS = {'euler': 'tab:orange', 'quaternion': 'tab:blue'}  # colour per attitude model
# Line and marker per integrator: the CPython RK4, adaptive solve_ivp, and the compiled RK4.
INTEGRATORS = {'rk4': ('-', 'o'), 'solve_ivp RK45': ('--', 's'), 'rk4 compiled': (':', '^')}
COMPONENTS = {'q0': '-', 'q1': '--', 'q2': '-.', 'q3': ':'}  # so that equal components stay visible
REFERENCE = 'DOP853 at rtol 1e-12 on the quaternion model'  # what the convergence errors are against


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    return plt


def _series(axis: Any, rows: Sequence[CostRow], manoeuvre: str, value: Any) -> list[str]:
    """Plot every model and integrator of a manoeuvre; the labels of those with no completed run."""
    missing = []
    for model, colour in MODELS.items():
        for integrator, (style, marker) in INTEGRATORS.items():
            label = f'{model}, {integrator}'
            chosen = [r for r in rows if r.manoeuvre == manoeuvre and r.model == model
                      and r.integrator == integrator and r.completed]
            if chosen:
                axis.loglog([r.points for r in chosen], [value(r) for r in chosen], style, color=colour,
                            marker=marker, label=label)
            else:
                missing.append(label)
    if missing:  # a model that halted (the Euler one at gimbal lock) leaves no line: say so
        stopped = [r for r in rows if r.manoeuvre == manoeuvre and not r.completed and r.note]
        why = min(stopped, key=lambda r: r.points).note.split(' (')[0] if stopped else ''
        axis.text(0.98, 0.02, textwrap.fill(f'no completed run: {"; ".join(missing)}' + (f' ({why})' if why else ''),
                                            48), transform=axis.transAxes, fontsize=7, va='bottom', ha='right',
                  bbox={'facecolor': 'white', 'alpha': 0.85, 'edgecolor': 'none'})
    return missing


def timing_figure(rows: Sequence[CostRow]) -> Any:
    """Fig. 2: wall time against N, ordinary flight and pitch-over; CPython and compiled RK4 on one axis."""
    figure, axes = _pyplot().subplots(1, 2, figsize=(11, 4.2))
    for axis, manoeuvre in zip(axes, ('ordinary', 'pitch_over')):
        _series(axis, rows, manoeuvre, lambda r: r.wall_median_s)
        axis.set(title=f'{manoeuvre}: execution time', xlabel='points N', ylabel='wall time [s]')
        axis.grid(True, which='both', alpha=0.3)
        axis.legend(fontsize=8)
    figure.tight_layout()
    return figure


def euler_angles_figure(prescribed: PrescribedLoop) -> Any:
    """Fig. 3: the Euler angles through 90 degrees of pitch, from both models."""
    series = prescribed.series
    t = np.array(series['t'])
    figure, axes = _pyplot().subplots(2, 1, figsize=(9, 6), sharex=True)
    for name in ('roll', 'pitch', 'yaw'):
        axes[0].plot(t, np.degrees(series[f'quaternion_model_{name}']), label=f'{name} (quaternion model, converted)')
        axes[1].plot(t, np.degrees(series[f'euler_model_{name}']), label=f'{name} (Euler model)')
    axes[0].set(title='Euler angles through 90° pitch (prescribed body rate)', ylabel='ZYX Euler angle [deg]')
    axes[1].set(xlabel='t [s]', ylabel='ZYX Euler angle [deg]')
    for axis in axes:
        axis.grid(alpha=0.3)
        axis.legend(fontsize=8)
    if prescribed.euler_flagged:
        axes[1].axvline(prescribed.euler_stopped_at_s, color='k', linestyle=':')
        axes[1].annotate('Euler model flags gimbal lock', (prescribed.euler_stopped_at_s, 0), fontsize=8)
    figure.tight_layout()
    return figure


def quaternion_figure(prescribed: PrescribedLoop, dynamics: PitchOver) -> Any:
    """Fig. 4: the quaternion components, prescribed rate and full-dynamics pitch-over."""
    figure, axes = _pyplot().subplots(2, 1, figsize=(9, 6), sharex=False)
    for name, style in COMPONENTS.items():
        axes[0].plot(prescribed.series['t'], prescribed.series[name], style, label=name)
        axes[1].plot(dynamics.series['t'], dynamics.series[name], style, label=name)
    axes[0].set(title='Quaternion components, prescribed body rate', xlabel='t [s]', ylabel='component')
    axes[1].set(title='Quaternion components, full-dynamics pitch-over', xlabel='t [s]', ylabel='component')
    for axis in axes:
        axis.grid(alpha=0.3)
        axis.legend(fontsize=8, ncol=4)
    figure.tight_layout()
    return figure


def convergence_figure(rows: Sequence[CostRow]) -> Any:
    """The final attitude error against N, ordinary flight, against the reference solution."""
    figure, axis = _pyplot().subplots(figsize=(7, 4.5))
    _series(axis, rows, 'ordinary', lambda r: max(r.attitude_error_rad, 1e-17))
    axis.set(title=f'Final attitude error against N (ordinary flight)\nreference: {REFERENCE}',
             xlabel='points N', ylabel='error [rad]')
    axis.grid(True, which='both', alpha=0.3)
    axis.legend(fontsize=8)
    figure.tight_layout()
    return figure


def plot_figures(folder: Path, rows: Sequence[CostRow], prescribed: PrescribedLoop, dynamics: PitchOver) -> list[str]:
    """timing.png (Fig. 2), euler_angles.png (Fig. 3), quaternion.png (Fig. 4), convergence.png; their names."""
    figures = {'timing.png': timing_figure(rows), 'euler_angles.png': euler_angles_figure(prescribed),
               'quaternion.png': quaternion_figure(prescribed, dynamics), 'convergence.png': convergence_figure(rows)}
    for name, figure in figures.items():
        figure.savefig(folder / name, dpi=110)
    _pyplot().close('all')
    return list(figures)
