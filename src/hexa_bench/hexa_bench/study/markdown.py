"""report.md of the study: the paper's claims, each set against this run's numbers."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from hexa_bench.study.results import CostRow, NearMiss, StudySummary, find_row

CHEAPER_RATIO = 1.05  # Euler over quaternion time per step above which quaternions count as cheaper
SLOPE_MARGIN = 0.05  # by how much the quaternion log-log slope must be lower for the gain to grow with N


def markdown_report(summary: StudySummary, rows: Sequence[CostRow], misses: Sequence[NearMiss]) -> str:
    """report.md: every number read from this run's results."""
    n_max = max(summary.points)
    q_big = find_row(rows, manoeuvre='ordinary', model='quaternion', integrator='rk4', points=n_max)
    e_big = find_row(rows, manoeuvre='ordinary', model='euler', integrator='rk4', points=n_max)
    ratios = summary.euler_over_quaternion_rk4_time
    prescribed, dynamics = summary.gimbal_lock_prescribed, summary.gimbal_lock_dynamics
    lines = [
        '# Euler angles against quaternions: the paper\'s comparison, in numbers',
        '',
        f'Produced by `bench_study` on {summary.machine}, {summary.date}; N from {min(summary.points)} '
        f'to {n_max}, {summary.repeats} interleaved repeats per fixed-step figure. Every number below is '
        'read from `summary.json` and the CSV files beside this report.',
        '',
        '## Cost against the number of points (the paper\'s Fig. 2)',
        '',
        f'- Fixed-step RK4, ordinary flight, N = {n_max}: quaternion {q_big.per_point_us:.1f} µs per point, '
        f'Euler {e_big.per_point_us:.1f} µs per point. Euler/quaternion time ratio over all N: median '
        f'{np.median(ratios):.3f}, range {min(ratios):.3f}-{max(ratios):.3f}.',
        f'- Both costs grow linearly with N (log-log slopes: quaternion {summary.time_slope["quaternion"]:.3f}, '
        f'Euler {summary.time_slope["euler"]:.3f}).',
        f'- Adaptive solve_ivp (RK45, rtol 1e-6) returning the same N points picks its own steps: '
        f'{summary.adaptive_evaluations["quaternion"]} right-hand-side evaluations for the quaternion model and '
        f'{summary.adaptive_evaluations["euler"]} for the Euler model on the ordinary flight, whatever N is; '
        'its wall time grows with N only through output interpolation.',
        '- Per step the quaternion model integrates one state more but needs no trigonometry; the Euler model '
        'evaluates sines, cosines and a tangent. The table at the end says which way that came out here.',
        *_compiled_lines(summary, rows),
        '',
        '## Accuracy and convergence',
        '',
        f'- Observed order of fixed-step RK4 (final attitude error against N, ordinary flight): quaternion '
        f'{summary.observed_order["quaternion"]:.2f}, Euler {summary.observed_order["euler"]:.2f}. Away from '
        f'the singularity the two models\' final positions differ by at most {summary.largest_model_gap_m:.1e} m '
        'at any N.',
        f'- Full-dynamics pitch-over (passes 90°): the quaternion model completes at every N with final attitude '
        f'error {summary.pitch_over_quaternion_error_at_max_n:.2e} rad at N = {n_max}; the fixed-step Euler '
        f'model stops at t = {dynamics.euler_stopped_at_s:.3f} s with its gimbal-lock flag.',
        '',
        '## Gimbal lock (the paper\'s Figs. 3 and 4)',
        '',
        f'- Prescribed body rate (0, 2, 0.5) rad/s through pitch {prescribed.quaternion_peak_pitch_deg:.3f}°, '
        f'{prescribed.points} RK4 steps: the quaternion model stays within '
        f'{prescribed.quaternion_max_error_rad:.1e} rad of the closed form q0 ⊗ exp(ωt/2) throughout.',
        f'- Converted to Euler angles, its roll and yaw jump by {prescribed.euler_angle_jump_deg:.1f}° in one step '
        f'at t = {prescribed.euler_angle_jump_at_s:.3f} s (the largest other step is '
        f'{prescribed.largest_smooth_step_deg:.1e}°), while its quaternion components stay smooth: this is '
        'Fig. 3 against Fig. 4.',
        f'- The fixed-step Euler model flags the singularity at t = {prescribed.euler_stopped_at_s:.3f} s: '
        f'"{prescribed.euler_flag_message}". Up to there its error was '
        f'{prescribed.euler_max_error_before_flag_rad:.1e} rad.',
        f'- Adaptive solve_ivp on the Euler model passes straight through '
        f'({prescribed.adaptive_euler.rhs_evaluations} evaluations, final error '
        f'{prescribed.adaptive_euler.final_error_rad:.1e} rad): on an exact pass with a '
        'constant body rate the singular terms of the Euler kinematics vanish identically. The trouble is passing '
        'close by, where roll and yaw rates scale as 1/cos θ:',
        '',
        '| miss | model | peak pitch [°] | RK4 error [rad] | adaptive evaluations | adaptive error [rad] |',
        '|---|---|---|---|---|---|',
    ]
    for row in misses:
        rk4 = f'{row.rk4_error_rad:.1e}' if row.rk4_completed else 'flagged'
        lines.append(f'| {row.miss_deg}° | {row.model} | {row.peak_pitch_deg:.3f} | {rk4} | '
                     f'{row.adaptive_rhs_evaluations} | {row.adaptive_error_rad:.1e} |')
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


def _spread(ratios: Sequence[float]) -> str:
    q1, median, q3 = np.percentile(ratios, [25, 50, 75])
    return f'median {median:.3f}, quartiles {q1:.3f}-{q3:.3f}, range {min(ratios):.3f}-{max(ratios):.3f} over N'


def _compiled_lines(summary: StudySummary, rows: Sequence[CostRow]) -> list[str]:
    if not summary.compiled_points:
        return []
    n_max = max(summary.compiled_points)
    q_big = find_row(rows, manoeuvre='ordinary', model='quaternion', integrator='rk4 compiled', points=n_max)
    e_big = find_row(rows, manoeuvre='ordinary', model='euler', integrator='rk4 compiled', points=n_max)
    q_py = find_row(rows, manoeuvre='ordinary', model='quaternion', integrator='rk4', points=max(summary.points))
    return [
        f'- The ordinary flight\'s fixed-step runs compiled (C, the same operations step for step), N from '
        f'{min(summary.compiled_points)} to {n_max}, in {summary.compiled_wall_time_s:.1f} s: at N = {n_max} the '
        f'quaternion model costs {1e3 * q_big.per_point_us:.0f} ns per point and the Euler model '
        f'{1e3 * e_big.per_point_us:.0f} ns ({q_py.per_point_us / q_big.per_point_us:.0f}x cheaper than CPython\'s '
        f'{q_py.per_point_us:.1f} µs). Euler/quaternion time ratio: '
        f'{_spread(summary.compiled_euler_over_quaternion_rk4_time)} (CPython: '
        f'{_spread(summary.euler_over_quaternion_rk4_time)}). In CPython each operation costs the same whatever '
        'it computes, so the interpreter\'s overhead, not the arithmetic, sets the price of a step; compiled, the '
        'Euler model\'s sines, cosines and division show.',
    ]


def _verdicts(summary: StudySummary) -> list[str]:
    """Each of the paper's claims against this run's numbers."""
    prescribed = summary.gimbal_lock_prescribed
    ratio = float(np.median(summary.euler_over_quaternion_rk4_time))
    slopes = summary.time_slope
    smooth = prescribed.quaternion_max_error_rad < 1e-6
    jump = prescribed.euler_angle_jump_deg
    cheaper = ratio > CHEAPER_RATIO
    gains = slopes['quaternion'] < slopes['euler'] - SLOPE_MARGIN

    def verdict(ok: bool) -> str:
        return 'holds' if ok else 'does not hold'

    compiled = []
    if summary.compiled_points:
        c_ratio = float(np.median(summary.compiled_euler_over_quaternion_rk4_time))
        c_slopes = summary.compiled_time_slope
        compiled = [
            f'| quaternions are computationally cheaper (compiled) | {verdict(c_ratio > CHEAPER_RATIO)}: '
            f'Euler/quaternion time per step {c_ratio:.3f} '
            f'({_spread(summary.compiled_euler_over_quaternion_rk4_time)}) |',
            f'| the gain grows with the number of points (compiled) | '
            f'{verdict(c_slopes["quaternion"] < c_slopes["euler"] - SLOPE_MARGIN)}: slopes quaternion '
            f'{c_slopes["quaternion"]:.3f}, Euler {c_slopes["euler"]:.3f} |',
        ]
    return [
        f'| no gimbal lock with quaternions | {verdict(smooth)}: error {prescribed.quaternion_max_error_rad:.1e} '
        'rad through 90° pitch, smooth components |',
        f'| Euler angles jump near 90° pitch | {verdict(jump > 90.0)}: roll and yaw jump by {jump:.1f}° in one step |',
        f'| quaternions are computationally cheaper (CPython) | {verdict(cheaper)}: Euler/quaternion time per step '
        f'{ratio:.3f} (median over N; it holds above {CHEAPER_RATIO:g}, a margin for timing noise) |',
        f'| the gain grows with the number of points (CPython) | {verdict(gains)}: log-log slopes of time against N, '
        f'quaternion {slopes["quaternion"]:.3f}, Euler {slopes["euler"]:.3f} (it holds when the quaternion\'s is '
        f'lower by more than {SLOPE_MARGIN:g}) |',
        *compiled,
    ]
