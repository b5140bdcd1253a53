"""The study's results as typed values, and their CSV and JSON forms.

Each CSV file is one list of one dataclass (its fields are the columns, in order); the
summary is written to summary.json without the long time series, which have CSVs of their own.
"""

from __future__ import annotations

import csv
import dataclasses
import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

Series = dict[str, list[float]]  # column name -> values, one per sample time


@dataclass(frozen=True)
class CostRow:
    """One integration in the cost study: a line of timing.csv."""

    manoeuvre: str
    model: str
    integrator: str
    points: int
    wall_median_s: float
    wall_q1_s: float
    wall_q3_s: float
    repeats: int
    per_point_us: float
    rhs_evaluations: int
    completed: bool
    stopped_at_s: float
    final_x_m: float
    final_y_m: float
    final_z_m: float
    position_error_m: float
    attitude_error_rad: float
    note: str


@dataclass(frozen=True)
class NearMiss:
    """Both integrators on the loop tilted to peak `miss_deg` short of vertical: a line of near_miss.csv."""

    miss_deg: float
    model: str
    peak_pitch_deg: float
    rk4_points: int
    rk4_completed: bool
    rk4_error_rad: float
    adaptive_rhs_evaluations: int
    adaptive_completed: bool
    adaptive_error_rad: float
    note: str


@dataclass(frozen=True)
class AdaptiveOutcome:
    """How an adaptive solve_ivp run of the prescribed loop ended."""

    completed: bool
    rhs_evaluations: int
    message: str  # solve_ivp's, when it did not complete
    stopped_at_s: float  # s
    final_error_rad: float  # from the closed form where it stopped; NaN without a finite state


@dataclass(frozen=True)
class PassThroughVertical:
    """Both models through 90° pitch: the quaternion model's series, and where the fixed-step Euler model stopped."""

    series: Series = field(repr=False)
    points: int
    quaternion_peak_pitch_deg: float
    euler_flagged: bool
    euler_stopped_at_s: float
    euler_flag_message: str


@dataclass(frozen=True)
class PrescribedLoop(PassThroughVertical):
    """The prescribed loop (the paper's Figs. 3 and 4), against its closed form."""

    quaternion_max_error_rad: float
    euler_max_error_before_flag_rad: float
    euler_angle_jump_at_s: float
    euler_angle_jump_deg: float
    largest_smooth_step_deg: float
    adaptive_euler: AdaptiveOutcome
    adaptive_quaternion: AdaptiveOutcome


@dataclass(frozen=True)
class PitchOver(PassThroughVertical):
    """The full-dynamics pitch-over, fixed RK4."""

    quaternion_completed: bool


@dataclass
class StudySummary:
    """Every figure the report quotes; summary.json holds all of it but the series."""

    machine: str
    date: str
    points: list[int]
    repeats: int
    euler_over_quaternion_rk4_time: list[float]
    time_slope: dict[str, float]
    largest_model_gap_m: float
    observed_order: dict[str, float]
    adaptive_evaluations: dict[str, int]
    pitch_over_quaternion_error_at_max_n: float
    gimbal_lock_prescribed: PrescribedLoop
    gimbal_lock_dynamics: PitchOver
    near_miss: list[NearMiss]
    wall_time_s: float
    # The same fixed-step runs compiled (the C kernels), N to compiled_points[-1]: the claim judged again there.
    compiled_points: list[int] = field(default_factory=list)
    compiled_euler_over_quaternion_rk4_time: list[float] = field(default_factory=list)
    compiled_time_slope: dict[str, float] = field(default_factory=dict)
    compiled_wall_time_s: float = 0.0  # s the compiled sweep took
    figures: list[str] = field(default_factory=list)

    def to_json(self) -> str:
        return json.dumps(_without_series(dataclasses.asdict(self)), indent=2, default=_json_default) + '\n'


def find_row(rows: Sequence[CostRow], **keys: Any) -> CostRow:
    """The first row whose fields have the given values."""
    for row in rows:
        if all(getattr(row, k) == v for k, v in keys.items()):
            return row
    raise KeyError(keys)


def write_csv(path: Path, rows: Sequence[Any]) -> None:
    """Dataclass rows (or mappings) as CSV, one column per field."""
    dicts = [row if isinstance(row, Mapping) else dataclasses.asdict(row) for row in rows]
    with path.open('w', newline='') as stream:
        writer = csv.DictWriter(stream, fieldnames=list(dicts[0]))
        writer.writeheader()
        writer.writerows(dicts)


def series_rows(series: Series) -> list[dict[str, float]]:
    keys = list(series)
    return [dict(zip(keys, values)) for values in zip(*(series[k] for k in keys))]


def _without_series(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _without_series(v) for k, v in value.items() if k not in ('series', 'figures')}
    if isinstance(value, list):
        return [_without_series(v) for v in value]
    return value


def _json_default(value: object) -> object:
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    raise TypeError(f'cannot write {type(value).__name__} to JSON')
