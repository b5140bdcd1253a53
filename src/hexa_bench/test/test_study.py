"""The Euler-versus-quaternion study: its numbers against closed forms, its files against their readers."""

import csv
import json
import math

import pytest

from hexa_bench.study import cli
from hexa_bench.study.cost import cost_study, observed_order
from hexa_bench.study.gimbal_lock import gimbal_lock_prescribed, near_misses
from hexa_bench.study.manoeuvres import LOOP_RATE, ordinary_flight, pitch_over
from hexa_bench.study.runner import run


def test_prescribed_gimbal_lock_quaternion_exact_euler_flagged():
    result = gimbal_lock_prescribed(points=2000)
    print(f'quaternion error {result.quaternion_max_error_rad:.2e} rad through pitch '
          f'{result.quaternion_peak_pitch_deg:.3f}°; Euler model: {result.euler_flag_message}')
    assert result.quaternion_peak_pitch_deg > 89.9
    assert result.quaternion_max_error_rad < 1e-6
    # This project's fixed-step Euler model flags the singularity rather than return garbage.
    assert result.euler_flagged
    assert result.euler_stopped_at_s == pytest.approx((math.pi / 2) / math.hypot(*LOOP_RATE), abs=2e-3)
    assert result.euler_angle_jump_deg == pytest.approx(180.0, abs=1.0)


def test_near_misses_cost_the_euler_model_and_not_the_quaternion_model():
    rows = {(r.miss_deg, r.model): r for r in near_misses(2000, (1.0, 0.1))}
    assert rows[(0.1, 'euler')].rk4_error_rad > 100 * rows[(1.0, 'euler')].rk4_error_rad
    assert rows[(0.1, 'quaternion')].rk4_error_rad < 1e-12
    assert rows[(0.1, 'euler')].adaptive_rhs_evaluations > 2 * rows[(0.1, 'quaternion')].adaptive_rhs_evaluations


def test_rk4_converges_at_fourth_order_on_the_ordinary_flight():
    rows = cost_study(ordinary_flight(), [400, 800, 1600], repeats=1)
    for model in ('quaternion', 'euler'):
        order = observed_order(rows, model)
        print(f'{model}: observed order {order:.2f}')
        assert 3.5 < order < 5.0  # a held command would give 1, a wrong stage 2 or 3


def test_the_compiled_runs_fly_the_cpython_runs_step_for_step():
    rows = cost_study(ordinary_flight(), [400, 1600], repeats=1)
    compiled = cost_study(ordinary_flight(), [400, 1600], repeats=1, implementation='compiled')
    for python in (r for r in rows if r.integrator == 'rk4'):
        twin = next(c for c in compiled if (c.model, c.points) == (python.model, python.points))
        assert twin.completed and twin.integrator == 'rk4 compiled'
        assert math.dist((twin.final_x_m, twin.final_y_m, twin.final_z_m),
                         (python.final_x_m, python.final_y_m, python.final_z_m)) < 1e-9
        assert twin.attitude_error_rad == pytest.approx(python.attitude_error_rad, rel=1e-6, abs=1e-13)
    python, compiled = (next(r for r in cost_study(pitch_over(), [400], repeats=1, implementation=i)
                             if r.model == 'euler' and r.integrator.startswith('rk4')) for i in ('cpython', 'compiled'))
    assert not compiled.completed and compiled.note == python.note  # the Python model's own flag, same step
    # Exact on purpose: a step the kernel cannot end is replayed on the Python model (compiled_model), so the
    # same check stops both at the same step index, and the time is that index times dt.
    assert compiled.stopped_at_s == python.stopped_at_s


def test_small_sweep_writes_every_file_with_its_columns(tmp_path):
    summary = run(tmp_path, max_points=400, repeats=2, min_points=100, count=3)
    with (tmp_path / 'timing.csv').open() as stream:
        timing = list(csv.DictReader(stream))
    assert {'manoeuvre', 'model', 'integrator', 'points', 'wall_median_s', 'wall_q1_s', 'wall_q3_s',
            'rhs_evaluations', 'position_error_m', 'attitude_error_rad', 'completed'} <= set(timing[0])
    assert {(r['manoeuvre'], r['model'], r['integrator']) for r in timing} == {
        (m, model, i) for m in ('ordinary', 'pitch_over') for model in ('quaternion', 'euler')
        for i in ('rk4', 'solve_ivp RK45', 'rk4 compiled') if m == 'ordinary' or i != 'rk4 compiled'}
    assert sorted({int(r['points']) for r in timing if r['integrator'] != 'rk4 compiled'}) == [100, 200, 400]
    # The compiled sweep goes ten times further at the same density: 100 to 4000, two N per doubling.
    assert summary.compiled_points == sorted({int(r['points']) for r in timing if r['integrator'] == 'rk4 compiled'})
    assert summary.compiled_points[0] == 100 and summary.compiled_points[-1] == 4000
    assert len(summary.compiled_euler_over_quaternion_rk4_time) == len(summary.compiled_points)
    assert all(math.isfinite(r) and r > 0.0 for r in summary.compiled_euler_over_quaternion_rk4_time)
    with (tmp_path / 'euler_angles.csv').open() as stream:
        angles = list(csv.DictReader(stream))
    assert {'t', 'euler_model_pitch', 'quaternion_model_pitch', 'q0', 'q3', 'quaternion_error_rad'} <= set(angles[0])
    for name in ('quaternion.csv', 'near_miss.csv', 'convergence.csv'):
        with (tmp_path / name).open() as stream:
            assert len(list(csv.DictReader(stream))) > 0
    loaded = json.loads((tmp_path / 'summary.json').read_text())
    assert loaded['points'] == [100, 200, 400] and loaded['gimbal_lock_prescribed']['euler_flagged']
    for figure in ('timing.png', 'euler_angles.png', 'quaternion.png', 'convergence.png'):
        assert (tmp_path / figure).read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    text = (tmp_path / 'report.md').read_text()
    assert f'{summary.gimbal_lock_prescribed.quaternion_max_error_rad:.1e}' in text
    assert 'Where the paper holds' in text
    assert 'it holds above 1.05, a margin for timing noise' in text and 'lower by more than 0.05' in text
    assert '| quaternions are computationally cheaper (CPython) |' in text
    assert '| quaternions are computationally cheaper (compiled) |' in text and 'quartiles' in text
    with (tmp_path / 'rotor_failures.csv').open() as stream:
        failures = list(csv.DictReader(stream))
    assert len(failures) == 2 * (1 + 6 + 15) and {r['layout'] for r in failures} == {'PNPNPN', 'PPNNPN'}
    assert '## Rotor failures' in text and '| PPNNPN keeps positive authority for some single stops' in text
    # What is left after the stops that lose full control, as the closed-loop tests fly it.
    assert '- PPNNPN, rotor 5 stopped: [-0.1921, -0.0433]; level hover needs 0.0433 N m' in text
    assert 'at 0.444 rad/s² or more' in text and text.count('zero yaw torque is on the edge') == 6


def test_unwritable_output_is_a_clear_error(tmp_path, capsys):
    blocker = tmp_path / 'file'
    blocker.write_text('')
    assert cli.main(['--output', str(blocker / 'results'), '--max-n', '200', '--count', '2']) == 2
    assert 'cannot write the results folder' in capsys.readouterr().err


def test_the_figures_keep_one_style_per_series_and_name_what_is_missing():
    from hexa_bench.study import figures
    from hexa_bench.study.gimbal_lock import gimbal_lock_dynamics
    from hexa_bench.study.manoeuvres import pitch_over

    rows = cost_study(ordinary_flight(), [100, 200], 1, lambda _m: None)
    rows += cost_study(pitch_over(), [100, 200], 1, lambda _m: None)
    timing = figures.timing_figure(rows)
    panels = [{line.get_label(): line for line in axis.get_lines()} for axis in timing.axes]
    for label in set(panels[0]) & set(panels[1]):  # a series looks the same in both panels
        assert panels[0][label].get_color() == panels[1][label].get_color(), label
        assert panels[0][label].get_marker() == panels[1][label].get_marker(), label
    assert panels[0]['euler, rk4'].get_color() != panels[0]['quaternion, rk4'].get_color()
    for axis, drawn in zip(timing.axes, panels):
        missing = {f'{m}, {i}' for m in figures.MODELS for i in figures.INTEGRATORS} - set(drawn)
        notes = ' '.join(' '.join(text.get_text().split()) for text in axis.texts)  # wrapped lines joined
        assert all(label in notes for label in missing), (axis.get_title(), missing, notes)
    prescribed, dynamics = gimbal_lock_prescribed(), gimbal_lock_dynamics()
    quaternion = figures.quaternion_figure(prescribed, dynamics)
    assert len({line.get_linestyle() for line in quaternion.axes[0].get_lines()}) == 4  # q1 = q3 = 0 both show
    assert all(axis.get_ylabel() == 'ZYX Euler angle [deg]' for axis in figures.euler_angles_figure(prescribed).axes)
    assert 'reference: DOP853 at rtol 1e-12' in figures.convergence_figure(rows).axes[0].get_title()


def test_the_compiled_kernels_run_once_untimed_before_the_first_timed_run(monkeypatch):
    """The first call of a kernel pays the module's load and its page faults (N = 100 once measured that): each
    model's first run is a short untimed one. Asserted on the calls, not on times, which a loaded CI machine
    spreads tenfold (a bound of 10x on the Euler/quaternion ratio failed under load)."""
    from hexa_bench.study import cost

    calls = []
    real = cost.run_rk4_compiled

    def recording(model, manoeuvre, points):
        calls.append((model.representation, points))
        return real(model, manoeuvre, points)

    monkeypatch.setattr(cost, 'run_rk4_compiled', recording)
    cost_study(ordinary_flight(), [100, 200], 1, implementation='compiled')
    for representation in ('quaternion', 'euler'):
        own = [points for model, points in calls if model == representation]
        assert own[0] == 10 and own[1:] == [100, 200]
    assert calls[:2] == [('quaternion', 10), ('euler', 10)]  # both warm before either is timed
