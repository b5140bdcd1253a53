"""The report of a run: the summary table a person reads, and summary.json and report.md in its folder."""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import asdict
from pathlib import Path

from hexa_bench.bringup.flight_summary import RunSummary
from hexa_bench.bringup.scenario import Scenario


def summary_table(summary: RunSummary) -> str:
    header = (f'{"vehicle":<13} {"sim s":>7} {"final err m":>12} {"settled RMS m":>14} {"max err m":>10} '
              f'{"peak tilt °":>13} {"final tilt °":>13} {"odom in bag":>13}')
    rows = [header, '-' * len(header)]
    for name, r in summary.vehicles.items():
        recorded = f'{r.recorded.get("odom", 0)}/{r.published.get("odom")}'
        rows.append(f'{name:<13} {r.sim_time_s:7.2f} {r.final_position_error_m:12.4f} '
                    f'{r.settled_rms_error_m:14.4f} {r.max_error_m:10.3f} {r.peak_tilt_deg:13.1f} '
                    f'{r.final_tilt_deg:13.2f} {recorded:>13}')
    for name, r in summary.vehicles.items():
        if not math.isnan(r.tracking_rms_m):
            rows.append(f'{name}: tracking RMS {r.tracking_rms_m:.4f} m over the trajectory')
        if r.faults:
            f = r.faults
            rows.append(f'{name}: fault at {f["fault_at_s"]:g} s, found by the controller after '
                        f'{f["detection_latency_s"]:.3f} s, peak altitude loss {f["peak_altitude_loss_m"]:.3f} m, '
                        f'mean yaw rate after it {f["mean_yaw_rate_after_rad_s"]:+.3f} rad/s')
    for label, lines in (('FAILED', summary.problems), ('WARN', summary.warnings), ('note', summary.notes)):
        rows += [f'{label}: {line}' for line in lines]
    return '\n'.join(rows)


def write_results(output: Path, scenario: Scenario, summary: RunSummary, wall: float, *, mode: str,
                  timing: Mapping[str, float]) -> None:
    """summary.json and report.md in the results folder; timing: wall s of start-up, flight and teardown."""
    document = {'scenario': scenario.name, 'description': scenario.description, 'duration_s': scenario.duration,
                'mode': mode, 'wall_time_s': wall, 'timing_s': dict(timing), 'status': 'failed' if summary.failed else (
                    'warn' if summary.warnings else 'ok'),
                'problems': summary.problems, 'warnings': summary.warnings, 'notes': summary.notes,
                'vehicles': {name: asdict(result) for name, result in summary.vehicles.items()}}
    (output / 'summary.json').write_text(json.dumps(document, indent=2) + '\n')
    lines = [f'# Scenario `{scenario.name}`', '', scenario.description, '',
             f'Flown {mode} for {scenario.duration:g} s of sim time in {wall:.1f} s of wall time (start-up '
             f'{timing.get("startup", 0.0):.1f} s, flight {timing.get("flight", 0.0):.1f} s, teardown '
             f'{timing.get("teardown", 0.0):.1f} s). Figures and '
             'counts from the recorded bag (`summary.json`), against what the dynamics world published; the bag, '
             'poses and divergence are in `recording/`.', '', conditions_line(scenario, summary, timing), '',
             '```', summary_table(summary), '```', '']
    (output / 'report.md').write_text('\n'.join(lines))


def conditions_line(scenario: Scenario, summary: RunSummary, timing: Mapping[str, float]) -> str:
    """The run's conditions, every vehicle together: pace, dropped steps, lost messages, failsafes."""
    results = summary.vehicles.values()
    lost = sum(max(0, (published or 0) - r.recorded.get(name, 0)) for r in results
               for name, published in r.published.items() if published is not None)
    flight = timing.get('flight', 0.0)
    pace = f'{scenario.duration / flight:.2f}' if flight > 0.0 else 'n/a'
    return (f'Conditions: real-time factor {pace} (sim s per wall s of flight), '
            f'{sum(r.dropped_steps for r in results)} dropped physics steps, {lost} messages lost from the bag, '
            f'{sum(r.failsafe_events for r in results)} failsafes.')
