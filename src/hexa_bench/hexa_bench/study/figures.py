"""The study's figures: the paper's Figs. 2, 3 and 4 from this run's results, and the convergence plot."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from hexa_bench.study.results import CostRow, PitchOver, PrescribedLoop


def plot_figures(folder: Path, rows: Sequence[CostRow], prescribed: PrescribedLoop, dynamics: PitchOver) -> list[str]:
    """timing.png (Fig. 2), euler_angles.png (Fig. 3), quaternion.png (Fig. 4), convergence.png; their names."""
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    written = []
    figure, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for axis, manoeuvre in zip(axes, ('ordinary', 'pitch_over')):
        for model, style in (('euler', '--'), ('quaternion', '-')):
            for integrator, marker in (('rk4', 'o'), ('solve_ivp RK45', 's')):
                chosen = [r for r in rows if r.manoeuvre == manoeuvre and r.model == model
                          and r.integrator == integrator and r.completed]
                if chosen:
                    axis.loglog([r.points for r in chosen], [r.wall_median_s for r in chosen], style,
                                marker=marker, label=f'{model}, {integrator}')
        axis.set(title=f'{manoeuvre}: execution time', xlabel='points N', ylabel='wall time [s]')
        axis.grid(True, which='both', alpha=0.3)
        axis.legend(fontsize=8)
    figure.tight_layout()
    figure.savefig(folder / 'timing.png', dpi=110)
    written.append('timing.png')

    series = prescribed.series
    t = np.array(series['t'])
    figure, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for name in ('roll', 'pitch', 'yaw'):
        axes[0].plot(t, np.degrees(series[f'quaternion_model_{name}']), label=f'{name} (quaternion model, converted)')
        axes[1].plot(t, np.degrees(series[f'euler_model_{name}']), label=f'{name} (Euler model)')
    axes[0].set(title='Euler angles through 90° pitch (prescribed body rate)', ylabel='deg')
    axes[1].set(xlabel='t [s]', ylabel='deg')
    for axis in axes:
        axis.grid(alpha=0.3)
        axis.legend(fontsize=8)
    if prescribed.euler_flagged:
        axes[1].axvline(prescribed.euler_stopped_at_s, color='k', linestyle=':')
        axes[1].annotate('Euler model flags gimbal lock', (prescribed.euler_stopped_at_s, 0), fontsize=8)
    figure.tight_layout()
    figure.savefig(folder / 'euler_angles.png', dpi=110)
    written.append('euler_angles.png')

    figure, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=False)
    for name in ('q0', 'q1', 'q2', 'q3'):
        axes[0].plot(t, series[name], label=name)
        axes[1].plot(dynamics.series['t'], dynamics.series[name], label=name)
    axes[0].set(title='Quaternion components, prescribed body rate', xlabel='t [s]')
    axes[1].set(title='Quaternion components, full-dynamics pitch-over', xlabel='t [s]')
    for axis in axes:
        axis.grid(alpha=0.3)
        axis.legend(fontsize=8, ncol=4)
    figure.tight_layout()
    figure.savefig(folder / 'quaternion.png', dpi=110)
    written.append('quaternion.png')

    figure, axis = plt.subplots(figsize=(7, 4.5))
    for model, style in (('euler', '--'), ('quaternion', '-')):
        for integrator, marker in (('rk4', 'o'), ('solve_ivp RK45', 's')):
            chosen = [r for r in rows if r.manoeuvre == 'ordinary' and r.model == model
                      and r.integrator == integrator and r.completed]
            axis.loglog([r.points for r in chosen], [max(r.attitude_error_rad, 1e-17) for r in chosen], style,
                        marker=marker, label=f'{model}, {integrator}')
    axis.set(title='Final attitude error against N (ordinary flight)', xlabel='points N', ylabel='error [rad]')
    axis.grid(True, which='both', alpha=0.3)
    axis.legend(fontsize=8)
    figure.tight_layout()
    figure.savefig(folder / 'convergence.png', dpi=110)
    written.append('convergence.png')
    plt.close('all')
    return written
