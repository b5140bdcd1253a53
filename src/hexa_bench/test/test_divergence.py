"""How far a recorded vehicle drifted from the first: matched by stamp, each stamp once, both files written."""

import csv
import math

import pytest

from hexa_bench.recording.divergence import divergence_rows, write_divergence, write_poses
from hexa_common.core.rotations import quaternion_exp

IDENTITY = (1.0, 0.0, 0.0, 0.0)


def test_vehicles_are_compared_at_the_stamps_they_share_each_once():
    poses = {
        '/a': [(0, (0.0, 0.0, 0.0), IDENTITY), (4, (1.0, 0.0, 0.0), IDENTITY), (8, (2.0, 0.0, 0.0), IDENTITY)],
        '/b': [(0, (0.0, 3.0, 4.0), quaternion_exp((0.0, 0.0, 0.25))),  # 5 m away, 0.25 rad of yaw
               (4, (1.0, 0.0, 0.0), IDENTITY), (4, (9.0, 9.0, 9.0), IDENTITY),  # a repeat: the first counts
               (12, (0.0, 0.0, 0.0), IDENTITY)],  # no reference state at 12
    }
    rows = divergence_rows(poses, ('/a', '/b'))
    assert [(v, t) for v, t, _, _ in rows] == [('/b', 0.0), ('/b', 4e-9)]
    assert rows[0][2] == 5.0 and math.isclose(rows[0][3], 0.25, rel_tol=1e-12)
    assert rows[1][2:] == (0.0, 0.0)


def test_pose_and_divergence_files_keep_the_messages_quaternion_order(tmp_path):
    q = quaternion_exp((0.1, 0.0, 0.0))
    poses = {'/a': [(1_000_000_000, (1.0, 2.0, 3.0), IDENTITY)], '/b': [(1_000_000_000, (1.0, 2.0, 3.0), q)]}
    write_poses(tmp_path / 'poses.csv', poses)
    with (tmp_path / 'poses.csv').open() as stream:
        rows = list(csv.DictReader(stream))
    assert rows[1]['stamp_s'] == '1.000000000' and float(rows[1]['qw']) == q[0] and float(rows[1]['qx']) == q[1]
    write_divergence(tmp_path, poses, ('/a', '/b'))
    with (tmp_path / 'divergence.csv').open() as stream:
        (row,) = list(csv.DictReader(stream))
    assert math.isclose(float(row['attitude_rad']), 0.1, rel_tol=1e-12) and float(row['position_m']) == 0.0
    assert (tmp_path / 'divergence.png').read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'


def test_a_vehicle_whose_states_stop_early_is_marked_where_they_stop():
    from hexa_bench.recording.divergence import divergence_figure

    rows = [('/hexa1_euler', 0.004 * k, 0.0, 0.001 * k) for k in range(100)]  # halted at 0.396 s of 1 s
    marked = divergence_figure(rows, ['/hexa1', '/hexa1_euler'], 1.0)
    assert [t.get_text() for t in marked.axes[0].texts] == ['/hexa1_euler: no state after 0.396 s']
    assert all(any(list(line.get_xdata()) == pytest.approx([0.396, 0.396]) for line in axis.get_lines())
               for axis in marked.axes)
    whole = divergence_figure(rows, ['/hexa1', '/hexa1_euler'], 0.396)
    assert len(whole.axes[0].texts) == 0 and len(whole.axes[0].get_lines()) == 1


def test_a_long_divergence_file_is_drawn_from_a_bounded_copy_that_keeps_its_last_state(tmp_path, monkeypatch):
    from hexa_bench.recording import divergence
    from hexa_bench.thinning import MAX_POINTS

    with (tmp_path / 'divergence.csv').open('w') as stream:
        stream.write('vehicle,stamp_s,position_m,attitude_rad\n')
        for k in range(50_000):  # 200 s at 250 Hz
            stream.write(f'/b,{0.004 * k:.3f},{1e-6 * k},0.0\n')
    drawn = {}
    monkeypatch.setattr(divergence, 'divergence_figure', lambda rows, vehicles, end: drawn.setdefault('rows', rows))
    monkeypatch.setattr(divergence, '_save', lambda figure, path: None)
    divergence.draw_divergence(tmp_path, ['/a', '/b'], 200.0)
    rows = drawn['rows']
    assert len(rows) <= 2 * MAX_POINTS + 1 and rows[0] == ('/b', 0.0, 0.0, 0.0)
    assert rows[-1] == ('/b', 199.996, 1e-6 * 49_999, 0.0)
