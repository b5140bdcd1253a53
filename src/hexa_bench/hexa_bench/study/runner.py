"""Run the whole study and write its results folder: CSVs, summary.json, figures, report.md."""

from __future__ import annotations

import math
import platform
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from hexa_bench.study.authority import layout_tables
from hexa_bench.study.cost import cost_study, observed_order, point_counts
from hexa_bench.study.failure_report import failure_markdown, failure_rows
from hexa_bench.study.figures import plot_figures
from hexa_bench.study.gimbal_lock import gimbal_lock_dynamics, gimbal_lock_prescribed, near_misses
from hexa_bench.study.manoeuvres import ordinary_flight, pitch_over
from hexa_bench.study.markdown import markdown_report
from hexa_bench.study.results import CostRow, StudySummary, find_row, series_rows, write_csv
from hexa_common.core.vehicle import VehicleParameters

MODELS = ('quaternion', 'euler')


COMPILED_REACH = 10.0  # the compiled sweep goes this many times further in N than the CPython one


def _cost_figures(rows: Sequence[CostRow], integrator: str) -> tuple[list[float], dict[str, float], list[float]]:
    """Of the ordinary flight's fixed-step runs by one integrator: the Euler/quaternion time ratio at each N,
    each model's log-log slope of time against N, and the two models' final-position gap at each N."""
    def fixed(model: str) -> list[CostRow]:
        return [r for r in rows if r.manoeuvre == 'ordinary' and r.model == model and r.integrator == integrator]

    pairs = list(zip(fixed('quaternion'), fixed('euler')))
    ratios = [e.wall_median_s / q.wall_median_s for q, e in pairs]
    gaps = [math.dist((q.final_x_m, q.final_y_m, q.final_z_m), (e.final_x_m, e.final_y_m, e.final_z_m))
            for q, e in pairs]
    slopes = {m: float(np.polyfit(np.log([r.points for r in fixed(m)]), np.log([r.wall_median_s for r in fixed(m)]),
                                  1)[0]) for m in MODELS}
    return ratios, slopes, gaps


def run(folder: Path, max_points: float, repeats: int, min_points: float = 1e2, count: int = 9, *,
        compiled_max_points: float | None = None) -> StudySummary:
    """Run everything and write the results folder; returns the summary.

    The compiled sweep reaches compiled_max_points (default COMPILED_REACH x max_points) at
    the same density of N per decade.
    """
    folder.mkdir(parents=True, exist_ok=True)
    counts = point_counts(min_points, max_points, count)
    compiled_max = compiled_max_points or COMPILED_REACH * max_points
    decades = math.log10(compiled_max / min_points) / math.log10(max_points / min_points)
    compiled_counts = point_counts(min_points, compiled_max, round((count - 1) * decades) + 1)
    started = time.time()

    def log(message: str) -> None:
        print(f'[{time.time() - started:7.1f} s] {message}', flush=True)

    rows = cost_study(ordinary_flight(), counts, repeats, log)
    rows += cost_study(pitch_over(), counts, repeats, log)
    compiled_started = time.time()
    # The cost claim is judged on the ordinary flight; compiled, the pitch-over would only repeat the CPython
    # runs' outcome (the Euler model stops at the same step, with the same flag: test_study checks it).
    compiled_rows = cost_study(ordinary_flight(), compiled_counts, repeats, log, 'compiled')
    compiled_wall = time.time() - compiled_started
    rows += compiled_rows
    prescribed = gimbal_lock_prescribed()
    dynamics = gimbal_lock_dynamics()
    misses = near_misses(prescribed.points)
    log('gimbal-lock cases done')

    write_csv(folder / 'timing.csv', rows)
    write_csv(folder / 'euler_angles.csv', series_rows(prescribed.series))
    write_csv(folder / 'quaternion.csv', series_rows(dynamics.series))
    write_csv(folder / 'near_miss.csv', misses)
    write_csv(folder / 'convergence.csv', [
        {'model': r.model, 'integrator': r.integrator, 'points': r.points, 'position_error_m': r.position_error_m,
         'attitude_error_rad': r.attitude_error_rad} for r in rows if r.manoeuvre == 'ordinary'])

    ratios, slopes, gaps = _cost_figures(rows, 'rk4')
    compiled_ratios, compiled_slopes, _ = _cost_figures(rows, 'rk4 compiled')
    n_max = max(counts)
    summary = StudySummary(
        machine=f'{platform.machine()}, Python {platform.python_version()}',
        date=time.strftime('%Y-%m-%d'),
        points=counts,
        repeats=repeats,
        euler_over_quaternion_rk4_time=ratios,
        time_slope=slopes,
        largest_model_gap_m=max(gaps),
        observed_order={m: observed_order(rows, m) for m in MODELS},
        adaptive_evaluations={m: find_row(rows, manoeuvre='ordinary', model=m, integrator='solve_ivp RK45',
                                          points=n_max).rhs_evaluations for m in MODELS},
        pitch_over_quaternion_error_at_max_n=find_row(rows, manoeuvre='pitch_over', model='quaternion',
                                                      integrator='rk4', points=n_max).attitude_error_rad,
        gimbal_lock_prescribed=prescribed,
        gimbal_lock_dynamics=dynamics,
        near_miss=misses,
        wall_time_s=time.time() - started,
        compiled_points=compiled_counts,
        compiled_euler_over_quaternion_rk4_time=compiled_ratios,
        compiled_time_slope=compiled_slopes,
        compiled_wall_time_s=compiled_wall,
    )
    (folder / 'summary.json').write_text(summary.to_json())
    summary.figures = plot_figures(folder, rows, prescribed, dynamics)
    vehicle = VehicleParameters()
    tables = layout_tables(vehicle)
    write_csv(folder / 'rotor_failures.csv', failure_rows(tables))
    (folder / 'report.md').write_text(markdown_report(summary, rows, misses)
                                      + '\n'.join(failure_markdown(tables, vehicle.inertia[2])))
    log(f'wrote {folder}')
    return summary
