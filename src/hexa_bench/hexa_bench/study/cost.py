"""The paper's cost claim (its Fig. 2): wall time and final error against the number of points N.

Fixed-step RK4 runs of both models are interleaved and repeated (medians and quartiles), in
one of two implementations: CPython (the readable models, each followed by one adaptive
solve_ivp run returning the same N points) or compiled (the C kernel, `rk4 compiled`).
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Callable, Sequence

import numpy as np

from hexa_bench.study.manoeuvres import Manoeuvre
from hexa_bench.study.results import CostRow
from hexa_bench.study.runs import Errors, Run, final_errors, reference_final, run_adaptive, run_rk4, run_rk4_compiled
from hexa_dynamics.physics.compiled_model import CompiledEulerModel, CompiledQuaternionModel
from hexa_dynamics.physics.model import EulerModel, QuaternionModel


def point_counts(minimum: float = 1e2, maximum: float = 1e6, count: int = 9) -> list[int]:
    """N log-spaced from minimum to maximum, as integers."""
    return sorted({int(round(n)) for n in np.logspace(math.log10(minimum), math.log10(maximum), count)})


IMPLEMENTATIONS = ('cpython', 'compiled')  # the RK4 runs as readable Python, or as the C kernel


def cost_study(manoeuvre: Manoeuvre, counts: Sequence[int], repeats: int,
               progress: Callable[[str], None] = lambda _m: None, implementation: str = 'cpython') -> list[CostRow]:
    """Wall time and error against N for both models: fixed-step RK4 in one implementation, and (in
    CPython) adaptive solve_ivp, which has no compiled counterpart here."""
    compiled = implementation == 'compiled'
    models = ((CompiledQuaternionModel(manoeuvre.params, ground=False), CompiledEulerModel(manoeuvre.params,
                                                                                            ground=False))
              if compiled else (QuaternionModel(manoeuvre.params, ground=False),
                                EulerModel(manoeuvre.params, ground=False)))
    fixed_step = run_rk4_compiled if compiled else run_rk4
    for model in models if compiled else ():
        fixed_step(model, manoeuvre, 10)  # the kernels' first call (module load, page faults) is not timed
    reference = reference_final(manoeuvre)
    rows = []
    for points in counts:
        timings: dict[str, list[float]] = {m.representation: [] for m in models}
        last: dict[str, Run] = {}
        # Interleave the models, so slow drifts of the machine hit both alike.
        for _ in range(repeats):
            for model in models:
                run = fixed_step(model, manoeuvre, points)
                timings[model.representation].append(run.wall_time)
                last[model.representation] = run
        for model in models:
            run = last[model.representation]
            errors = final_errors(model, run, reference)
            samples = timings[model.representation]
            rows.append(_row(manoeuvre, run, errors, samples))
        for model in models if not compiled else ():
            adaptive, _ = run_adaptive(model, manoeuvre, points)
            rows.append(_row(manoeuvre, adaptive, final_errors(model, adaptive, reference), [adaptive.wall_time]))
        progress(f'{manoeuvre.name} ({implementation}): N = {points} done')
    return rows


def _row(manoeuvre: Manoeuvre, run: Run, errors: Errors | None, samples: Sequence[float]) -> CostRow:
    q1, median, q3 = (statistics.quantiles(samples, n=4) if len(samples) > 1 else (samples[0],) * 3)
    final = run.final.position if run.final and run.completed else (math.nan,) * 3
    return CostRow(
        manoeuvre=manoeuvre.name, model=run.model, integrator=run.integrator, points=run.points,
        wall_median_s=median, wall_q1_s=q1, wall_q3_s=q3, repeats=len(samples),
        per_point_us=median / run.points * 1e6, rhs_evaluations=run.evaluations,
        completed=run.completed, stopped_at_s=run.stopped_at,
        final_x_m=final[0], final_y_m=final[1], final_z_m=final[2],
        position_error_m=errors.position if errors else math.nan,
        attitude_error_rad=errors.attitude if errors else math.nan,
        note=run.note,
    )


def observed_order(rows: Sequence[CostRow], model: str, integrator: str = 'rk4') -> float:
    """Slope of log(attitude error) against log(step), over the points well above round-off.

    Below about 1e-10 rad the error is the round-off that N steps accumulate, which grows
    with N, so those points would bend the fit.
    """
    chosen = [r for r in rows if r.model == model and r.integrator == integrator and r.completed
              and r.attitude_error_rad > 1e-10]
    if len(chosen) < 3:
        return math.nan
    n = np.log([r.points for r in chosen])
    e = np.log([r.attitude_error_rad for r in chosen])
    return float(-np.polyfit(n, e, 1)[0])
