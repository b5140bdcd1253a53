"""Run the Euler-versus-quaternion study and write its results folder.

    bench_study --output results/study [--max-n 1e6] [--repeats 3]

The folder gets one CSV per figure, summary.json, PNG figures (timing against N as the
paper's Fig. 2, Euler angles as Fig. 3, quaternion components as Fig. 4, error against
N) and report.md, whose every number is read from the results of the same run.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import platform
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from hexa_bench import study
from hexa_bench.folders import ensure_writable


def write_csv(path: Path, rows: Sequence[dict]) -> None:
    with path.open('w', newline='') as stream:
        writer = csv.DictWriter(stream, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


def series_rows(series: dict[str, list]) -> list[dict]:
    keys = list(series)
    return [dict(zip(keys, values)) for values in zip(*(series[k] for k in keys))]


def _plots(folder: Path, rows: list[dict], prescribed: dict, dynamics: dict) -> list[str]:
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    written = []
    figure, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for axis, manoeuvre in zip(axes, ('ordinary', 'pitch_over')):
        for model, style in (('euler', '--'), ('quaternion', '-')):
            for integrator, marker in (('rk4', 'o'), ('solve_ivp RK45', 's')):
                chosen = [r for r in rows if r['manoeuvre'] == manoeuvre and r['model'] == model
                          and r['integrator'] == integrator and r['completed']]
                if chosen:
                    axis.loglog([r['points'] for r in chosen], [r['wall_median_s'] for r in chosen], style,
                                marker=marker, label=f'{model}, {integrator}')
        axis.set(title=f'{manoeuvre}: execution time', xlabel='points N', ylabel='wall time [s]')
        axis.grid(True, which='both', alpha=0.3)
        axis.legend(fontsize=8)
    figure.tight_layout()
    figure.savefig(folder / 'timing.png', dpi=110)
    written.append('timing.png')

    series = prescribed['series']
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
    if prescribed['euler_flagged']:
        axes[1].axvline(prescribed['euler_stopped_at_s'], color='k', linestyle=':')
        axes[1].annotate('Euler model flags gimbal lock', (prescribed['euler_stopped_at_s'], 0), fontsize=8)
    figure.tight_layout()
    figure.savefig(folder / 'euler_angles.png', dpi=110)
    written.append('euler_angles.png')

    figure, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=False)
    for name in ('q0', 'q1', 'q2', 'q3'):
        axes[0].plot(t, series[name], label=name)
        axes[1].plot(dynamics['series']['t'], dynamics['series'][name], label=name)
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
            chosen = [r for r in rows if r['manoeuvre'] == 'ordinary' and r['model'] == model
                      and r['integrator'] == integrator and r['completed']]
            axis.loglog([r['points'] for r in chosen], [max(r['attitude_error_rad'], 1e-17) for r in chosen], style,
                        marker=marker, label=f'{model}, {integrator}')
    axis.set(title='Final attitude error against N (ordinary flight)', xlabel='points N', ylabel='error [rad]')
    axis.grid(True, which='both', alpha=0.3)
    axis.legend(fontsize=8)
    figure.tight_layout()
    figure.savefig(folder / 'convergence.png', dpi=110)
    written.append('convergence.png')
    plt.close('all')
    return written


def _find(rows: list[dict], **keys) -> dict:
    for row in rows:
        if all(row[k] == v for k, v in keys.items()):
            return row
    raise KeyError(keys)


def _markdown(summary: dict, rows: list[dict], misses: list[dict]) -> str:
    n_max = max(r['points'] for r in rows)
    q_big = _find(rows, manoeuvre='ordinary', model='quaternion', integrator='rk4', points=n_max)
    e_big = _find(rows, manoeuvre='ordinary', model='euler', integrator='rk4', points=n_max)
    ratios = summary['euler_over_quaternion_rk4_time']
    prescribed, dynamics = summary['gimbal_lock_prescribed'], summary['gimbal_lock_dynamics']
    lines = [
        '# Euler angles against quaternions: the paper\'s comparison, in numbers',
        '',
        f'Produced by `bench_study` on {summary["machine"]}, {summary["date"]}; N from {min(summary["points"])} '
        f'to {n_max}, {summary["repeats"]} interleaved repeats per fixed-step figure. Every number below is '
        'read from `summary.json` and the CSV files beside this report.',
        '',
        '## Cost against the number of points (the paper\'s Fig. 2)',
        '',
        f'- Fixed-step RK4, ordinary flight, N = {n_max}: quaternion {q_big["per_point_us"]:.1f} µs per point, '
        f'Euler {e_big["per_point_us"]:.1f} µs per point. Euler/quaternion time ratio over all N: median '
        f'{np.median(ratios):.3f}, range {min(ratios):.3f}-{max(ratios):.3f}.',
        f'- Both costs grow linearly with N (log-log slopes: quaternion {summary["time_slope"]["quaternion"]:.3f}, '
        f'Euler {summary["time_slope"]["euler"]:.3f}).',
        f'- Adaptive solve_ivp (RK45, rtol 1e-6) returning the same N points picks its own steps: '
        f'{summary["adaptive_evaluations"]["quaternion"]} right-hand-side evaluations for the quaternion model and '
        f'{summary["adaptive_evaluations"]["euler"]} for the Euler model on the ordinary flight, whatever N is; '
        'its wall time grows with N only through output interpolation.',
        '- Per step the quaternion model integrates one state more but needs no trigonometry; the Euler model '
        'evaluates sines, cosines and a tangent. The table at the end says which way that came out here.',
        '',
        '## Accuracy and convergence',
        '',
        f'- Observed order of fixed-step RK4 (final attitude error against N, ordinary flight): quaternion '
        f'{summary["observed_order"]["quaternion"]:.2f}, Euler {summary["observed_order"]["euler"]:.2f}. Away from '
        f'the singularity the two models\' final positions differ by at most {summary["largest_model_gap_m"]:.1e} m '
        'at any N.',
        f'- Full-dynamics pitch-over (passes 90°): the quaternion model completes at every N with final attitude '
        f'error {summary["pitch_over_quaternion_error_at_max_n"]:.2e} rad at N = {n_max}; the fixed-step Euler '
        f'model stops at t = {dynamics["euler_stopped_at_s"]:.3f} s with its gimbal-lock flag.',
        '',
        '## Gimbal lock (the paper\'s Figs. 3 and 4)',
        '',
        f'- Prescribed body rate (0, 2, 0.5) rad/s through pitch {prescribed["quaternion_peak_pitch_deg"]:.3f}°, '
        f'{prescribed["points"]} RK4 steps: the quaternion model stays within '
        f'{prescribed["quaternion_max_error_rad"]:.1e} rad of the closed form q0 ⊗ exp(ωt/2) throughout.',
        f'- Converted to Euler angles, its roll and yaw jump by {prescribed["euler_angle_jump_deg"]:.1f}° in one step '
        f'at t = {prescribed["euler_angle_jump_at_s"]:.3f} s (the largest other step is '
        f'{prescribed["largest_smooth_step_deg"]:.1e}°), while its quaternion components stay smooth: this is '
        'Fig. 3 against Fig. 4.',
        f'- The fixed-step Euler model flags the singularity at t = {prescribed["euler_stopped_at_s"]:.3f} s: '
        f'"{prescribed["euler_flag_message"]}". Up to there its error was '
        f'{prescribed["euler_max_error_before_flag_rad"]:.1e} rad.',
        f'- Adaptive solve_ivp on the Euler model passes straight through '
        f'({prescribed["adaptive_euler"]["rhs_evaluations"]} evaluations, final error '
        f'{prescribed["adaptive_euler"]["final_error_rad"]:.1e} rad): on an exact pass with a '
        'constant body rate the singular terms of the Euler kinematics vanish identically. The trouble is passing '
        'close by, where roll and yaw rates scale as 1/cos θ:',
        '',
        '| miss | model | peak pitch [°] | RK4 error [rad] | adaptive evaluations | adaptive error [rad] |',
        '|---|---|---|---|---|---|',
    ]
    for row in misses:
        rk4 = f'{row["rk4_error_rad"]:.1e}' if row['rk4_completed'] else 'flagged'
        lines.append(f'| {row["miss_deg"]}° | {row["model"]} | {row["peak_pitch_deg"]:.3f} | {rk4} | '
                     f'{row["adaptive_rhs_evaluations"]} | {row["adaptive_error_rad"]:.1e} |')
    lines += [
        '',
        '- The closer the pass, the larger the Euler model\'s fixed-step error and the more steps the adaptive '
        'integrator spends (step-size collapse), while the quaternion model\'s cost and error do not change.',
        '',
        '## Where the paper holds',
        '',
        '| claim | here |',
        '|---|---|',
        *_verdicts(summary),
        '',
        'Figures: `timing.png` (Fig. 2), `euler_angles.png` (Fig. 3), `quaternion.png` (Fig. 4), '
        '`convergence.png`.',
    ]
    return '\n'.join(lines) + '\n'


def _verdicts(summary: dict) -> list[str]:
    """Each of the paper's claims against this run's numbers."""
    prescribed = summary['gimbal_lock_prescribed']
    ratio = float(np.median(summary['euler_over_quaternion_rk4_time']))
    slopes = summary['time_slope']
    smooth = prescribed['quaternion_max_error_rad'] < 1e-6
    jump = prescribed['euler_angle_jump_deg']
    cheaper = ratio > 1.05
    gains = slopes['quaternion'] < slopes['euler'] - 0.05

    def verdict(ok: bool) -> str:
        return 'holds' if ok else 'does not hold'

    return [
        f'| no gimbal lock with quaternions | {verdict(smooth)}: error {prescribed["quaternion_max_error_rad"]:.1e} '
        'rad through 90° pitch, smooth components |',
        f'| Euler angles jump near 90° pitch | {verdict(jump > 90.0)}: roll and yaw jump by {jump:.1f}° in one step |',
        f'| quaternions are computationally cheaper | {verdict(cheaper)}: Euler/quaternion time per step '
        f'{ratio:.3f} (median over N) |',
        f'| the gain grows with the number of points | {verdict(gains)}: log-log slopes of time against N, '
        f'quaternion {slopes["quaternion"]:.3f}, Euler {slopes["euler"]:.3f} |',
    ]


def run(folder: Path, max_points: float, repeats: int, min_points: float = 1e2, count: int = 9) -> dict:
    """Run everything and write the results folder; returns the summary."""
    folder.mkdir(parents=True, exist_ok=True)
    counts = study.point_counts(min_points, max_points, count)
    started = time.time()

    def log(message: str) -> None:
        print(f'[{time.time() - started:7.1f} s] {message}', flush=True)

    rows = study.cost_study(study.ordinary_flight(), counts, repeats, log)
    rows += study.cost_study(study.pitch_over(), counts, repeats, log)
    prescribed = study.gimbal_lock_prescribed()
    dynamics = study.gimbal_lock_dynamics()
    misses = study.near_misses(prescribed['points'])
    log('gimbal-lock cases done')

    write_csv(folder / 'timing.csv', rows)
    write_csv(folder / 'euler_angles.csv', series_rows(prescribed['series']))
    write_csv(folder / 'quaternion.csv', series_rows(dynamics['series']))
    write_csv(folder / 'near_miss.csv', misses)
    write_csv(folder / 'convergence.csv', [
        {k: r[k] for k in ('model', 'integrator', 'points', 'position_error_m', 'attitude_error_rad')}
        for r in rows if r['manoeuvre'] == 'ordinary'])

    def fixed(model: str) -> list[dict]:
        return [r for r in rows if r['manoeuvre'] == 'ordinary' and r['model'] == model and r['integrator'] == 'rk4']

    ratios = [e['wall_median_s'] / q['wall_median_s'] for q, e in zip(fixed('quaternion'), fixed('euler'))]
    corner = ('final_x_m', 'final_y_m', 'final_z_m')
    gaps = [math.dist([q[k] for k in corner], [e[k] for k in corner])
            for q, e in zip(fixed('quaternion'), fixed('euler'))]
    slopes = {m: float(np.polyfit(np.log([r['points'] for r in fixed(m)]), np.log([r['wall_median_s']
                                                                                  for r in fixed(m)]), 1)[0])
              for m in ('quaternion', 'euler')}
    n_max = max(counts)
    summary = {
        'machine': f'{platform.machine()}, Python {platform.python_version()}',
        'date': time.strftime('%Y-%m-%d'),
        'points': counts,
        'repeats': repeats,
        'euler_over_quaternion_rk4_time': ratios,
        'time_slope': slopes,
        'largest_model_gap_m': max(gaps),
        'observed_order': {m: study.observed_order(rows, m) for m in ('quaternion', 'euler')},
        'adaptive_evaluations': {m: _find(rows, manoeuvre='ordinary', model=m, integrator='solve_ivp RK45',
                                          points=n_max)['rhs_evaluations'] for m in ('quaternion', 'euler')},
        'pitch_over_quaternion_error_at_max_n': _find(rows, manoeuvre='pitch_over', model='quaternion',
                                                      integrator='rk4', points=n_max)['attitude_error_rad'],
        'gimbal_lock_prescribed': {k: v for k, v in prescribed.items() if k != 'series'},
        'gimbal_lock_dynamics': {k: v for k, v in dynamics.items() if k != 'series'},
        'near_miss': misses,
        'wall_time_s': time.time() - started,
    }
    (folder / 'summary.json').write_text(json.dumps(summary, indent=2, default=_json_default) + '\n')
    summary['figures'] = _plots(folder, rows, prescribed, dynamics)
    (folder / 'report.md').write_text(_markdown(summary, rows, misses))
    log(f'wrote {folder}')
    return summary


def _json_default(value: object) -> object:
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    raise TypeError(f'cannot write {type(value).__name__} to JSON')


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description='The seed paper\'s Euler-vs-quaternion study, in numbers.')
    parser.add_argument('--output', type=Path, default=Path('results/study'), help='results folder')
    parser.add_argument('--max-n', type=float, default=1e6, help='largest number of points')
    parser.add_argument('--min-n', type=float, default=1e2, help='smallest number of points')
    parser.add_argument('--count', type=int, default=9, help='how many N, log-spaced')
    parser.add_argument('--repeats', type=int, default=3, help='interleaved repeats of each fixed-step run')
    args = parser.parse_args(argv)
    if args.count < 2 or args.repeats < 1 or not args.min_n < args.max_n or not math.isfinite(args.max_n):
        parser.error('need --count >= 2, --repeats >= 1 and --min-n < --max-n')
    try:
        ensure_writable(args.output)
    except OSError as error:
        print(f'bench_study: cannot write the results folder {args.output}: {error}', file=sys.stderr)
        return 2
    run(args.output, args.max_n, args.repeats, args.min_n, args.count)
    print((args.output / 'report.md').read_text())
    return 0


if __name__ == '__main__':
    sys.exit(main())
