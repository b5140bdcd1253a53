"""One world clock for every vehicle, and a record that loses nothing: hexa_suite as users run it.

The lockstep runs here share the machine's two cores with two busy loops, as CI shares
them with everything else: a count that must be exact is asserted exactly under load.
"""

import json
import os
import re
import signal
import subprocess
import time
from collections import defaultdict
from pathlib import Path

import pytest
from rosbags.highlevel import AnyReader

from hexa_bench.bringup.graph import BENCH_LAG, share
from hexa_bench.bringup.layouts import FOXGLOVE_FILE, RVIZ_FILE
from hexa_bench.bringup.probe import RosProbe
from hexa_bench.bringup.processes import executable_path
from hexa_bench.recording.recorder import TYPESTORE, recording_parts
from hexa_bench.testing.layout_check import missing
from hexa_common.ros.cdr.layout import serialized_stamp_ns
from hexa_common.ros.cdr.tf_message import serialized_tf_stamp_ns
from hexa_common.ros.domains import ros_environment
from hexa_common.ros.processes import child_running

SUITE = executable_path('hexa_bench', 'hexa_suite')
SCENARIOS = Path(executable_path('hexa_bench', 'hexa_suite')).parents[2] / 'share' / 'hexa_bench' / 'scenarios'
PERIOD_NS = 4_000_000  # 250 Hz publish rate
STATE_TOPICS = ('odom', 'pose', 'imu', 'motor_speed')


def _suite(domain_id, *args, timeout=900, figures=False):
    """hexa_suite as a script runs it; figures=False skips its figures (--no-figures) where a test reads none."""
    skip = [] if figures else ['--no-figures']
    return subprocess.run([SUITE, *args, '--domain-id', str(domain_id), '--quiet', *skip],
                          env=ros_environment(domain_id), capture_output=True, text=True, timeout=timeout, check=False)


def _bag(output):
    """Per topic: (stamp, log time, raw message) of every message in the run's bag."""
    found = defaultdict(list)
    with AnyReader(recording_parts(output / 'recording' / 'bag'), default_typestore=TYPESTORE) as reader:
        for connection, log_time, data in reader.messages():
            stamp_of = serialized_tf_stamp_ns if connection.topic == '/tf' else serialized_stamp_ns
            found[connection.topic].append((stamp_of(data), log_time, bytes(data)))
    return found


def _assert_every_state_recorded(output, namespaces, controlled, duration):
    """Each vehicle's every state, exactly once, topic by topic, and each controller's every answer."""
    bag = _bag(output)
    expected = [k * PERIOD_NS for k in range(round(duration * 1e9 / PERIOD_NS) + 1)]
    for namespace in namespaces:
        for name in STATE_TOPICS:
            stamps = [stamp for stamp, _, _ in bag[f'{namespace}/{name}']]
            assert stamps == expected, f'{namespace}/{name}: {len(stamps)} of {len(expected)} states'
    for namespace in controlled:
        assert [s for s, _, _ in bag[f'{namespace}/command/motor_speed']] == expected, namespace
    assert [s for s, _, _ in bag['/clock']] == expected
    assert [s for s, _, _ in bag['/tf']] == expected  # TF too is held whole, one message per period
    summary = json.loads((output / 'summary.json').read_text())
    assert summary['status'] == 'ok' and summary['problems'] == [] and summary['warnings'] == []
    for namespace in namespaces:
        vehicle = summary['vehicles'][namespace]
        assert vehicle['sim_time_s'] == duration and vehicle['first_state_s'] == 0.0, namespace
        assert vehicle['recorded']['odom'] == vehicle['published']['odom'] == len(expected), namespace
    return bag, summary


def test_demo_records_every_state_under_load_then_runs_the_study(busy_cores, domain_id, tmp_path, quick_demo):
    result = _suite(domain_id, str(quick_demo), '--output', str(tmp_path / 'demo'))
    print(result.stdout[-3000:])
    assert result.returncode == 0, result.stderr
    _, summary = _assert_every_state_recorded(tmp_path / 'demo', ['/hexa1', '/hexa1_euler'], ['/hexa1'], 12.0)
    assert summary['vehicles']['/hexa1']['final_position_error_m'] < 0.05
    report = (tmp_path / 'demo' / 'study' / 'report.md').read_text()
    assert 'Where the paper holds' in report
    # The run's own layouts, and the demo's in share/, name only what this run recorded.
    shipped = share('hexa_bench', 'layouts')
    for folder in (tmp_path / 'demo', shipped):
        assert missing((folder / RVIZ_FILE).read_text(), (folder / FOXGLOVE_FILE).read_text(),
                       tmp_path / 'demo' / 'recording' / 'bag') == [], folder
    assert (tmp_path / 'demo' / 'study' / 'timing.png').exists()


# Two legs of the waypoints square, 8 s: what the square tests here, in a third of its time.
SHORT_WAYPOINTS = '''description: two legs of a square at 2 m, for tests
duration: 8.0
mode: position
euler_shadow: true
setpoints:
  - {t: 0.0, position: [0.0, 0.0, 2.0]}
  - {t: 2.0, position: [1.0, 0.0, 2.0]}
  - {t: 4.0, position: [1.0, 1.0, 2.0]}
'''


@pytest.fixture(scope='module')
def two_runs_of_four(tmp_path_factory, shared_run_tools):
    """The short square flown twice by four vehicles and a shadow, under two busy loops: the tests that
    only read a run share these two (each flown on a private domain), a minute of flights here."""
    private_domain, busy_loops = shared_run_tools
    folder = tmp_path_factory.mktemp('four')
    scenario = folder / 'short_waypoints.yaml'
    scenario.write_text(SHORT_WAYPOINTS)
    with busy_loops():
        for run in ('first', 'second'):
            with private_domain() as domain_id:
                result = _suite(domain_id, str(scenario), '--vehicles', '4', '--output', str(folder / run))
            print(result.stdout)
            assert result.returncode == 0, result.stderr
    return folder / 'first', folder / 'second'


@pytest.mark.xdist_group('two_runs_of_four')
def test_four_vehicles_and_a_shadow_fly_one_clock_under_load(two_runs_of_four):
    output = two_runs_of_four[0]
    vehicles = [f'/hexa{k}' for k in (1, 2, 3, 4)]
    bag, summary = _assert_every_state_recorded(output, [*vehicles, '/hexa1_euler'], vehicles, 8.0)
    assert all(summary['vehicles'][v]['settled_rms_error_m'] < 0.05 for v in vehicles)
    # One clock: every vehicle's messages are logged at the world's sim time, near their stamps: the
    # bench's /clock and the states it takes each queue on their own, within the bench's lag.
    allowed = range(-BENCH_LAG * PERIOD_NS, BENCH_LAG * PERIOD_NS + 1, PERIOD_NS)
    for topic in [f'{namespace}/{name}' for namespace in [*vehicles, '/hexa1_euler'] for name in STATE_TOPICS]:
        offsets = {log_time - stamp for stamp, log_time, _ in bag[topic]}
        assert offsets <= set(allowed), f'{topic}: log times off their stamps by {sorted(offsets)} ns'


@pytest.mark.xdist_group('two_runs_of_four')
def test_two_runs_of_four_vehicles_and_a_shadow_record_identical_states(two_runs_of_four):
    recorded = []
    for output in two_runs_of_four:
        bag = _bag(output)
        recorded.append({topic: [(stamp, data) for stamp, _, data in messages] for topic, messages in bag.items()})
    assert sorted(recorded[0]) == sorted(recorded[1])
    for topic in recorded[0]:
        assert recorded[0][topic] == recorded[1][topic], f'{topic} differs between two runs'
    print(f'{len(recorded[0])} topics, {sum(len(v) for v in recorded[0].values())} messages, bit-identical')


def test_an_unexpected_euler_halt_fails_the_run_and_is_named(domain_id, tmp_path):
    flip = (SCENARIOS / 'flip.yaml').read_text().replace('expect_euler_halt: true', 'expect_euler_halt: false')
    scenario = tmp_path / 'flip_unexpected.yaml'
    scenario.write_text(flip)
    result = _suite(domain_id, str(scenario), '--output', str(tmp_path / 'flip'))
    assert result.returncode == 1
    assert 'hexa_suite: FAILED: /hexa1_euler: model halted' in result.stderr, result.stderr
    summary = json.loads((tmp_path / 'flip' / 'summary.json').read_text())
    assert summary['status'] == 'failed' and summary['vehicles']['/hexa1']['peak_tilt_deg'] > 170.0


STALL_S = 2.5  # s of wall time: at 250 Hz far more states than the writers' and DDS's buffers hold, even starved
STATE_LOSS = re.compile(rf'/hexa1/({"|".join(STATE_TOPICS)}): the bag holds')


def _fly_with_a_stalled_bench(domain_id, tmp_path, name, *extra):
    """A free-running hover of 3.5 s whose bench is stopped (SIGSTOP) for STALL_S of wall time mid-flight."""
    from rosgraph_msgs.msg import Clock

    scenario = tmp_path / 'short_hover.yaml'
    scenario.write_text('duration: 3.5\nmode: position\nsetpoints:\n  - {t: 0.0, position: [0.0, 0.0, 1.0]}\n')
    probe = RosProbe(domain_id)  # a probe of its own: nothing of an earlier flight waits in its queues
    clock = probe.subscribe('/clock', Clock)
    process = subprocess.Popen([SUITE, str(scenario), '--real-time', '--domain-id', str(domain_id), '--quiet',
                                '--output', str(tmp_path / name), *extra], env=ros_environment(domain_id),
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        probe.spin_until(lambda: clock and clock[-1].clock.sec >= 1, 60.0, 'one second of flight')
        bench = child_running(process.pid, 'bench_node')
        os.kill(bench, signal.SIGSTOP)
        deadline = time.monotonic() + STALL_S
        probe.spin_until(lambda: time.monotonic() > deadline, STALL_S + 5.0, 'the stall')  # spins; the wait is it
        os.kill(bench, signal.SIGCONT)
        _, stderr = process.communicate(timeout=120)
    finally:
        probe.close()
        if process.poll() is None:
            process.kill()
    return process.returncode, stderr, json.loads((tmp_path / name / 'summary.json').read_text())


def test_a_slow_recorder_free_running_is_reported_and_fails_strict(domain_id, tmp_path):
    """Which state topic's queue overflows first in the stall depends on the load (a starved world sends
    fewer states meanwhile, and DDS buffers some of them): the loss is asserted on whichever it was."""
    code, stderr, summary = _fly_with_a_stalled_bench(domain_id, tmp_path, 'lenient')
    assert code == 0, stderr
    losses = [w for w in summary['warnings'] if STATE_LOSS.match(w)]
    assert summary['status'] == 'warn' and losses, summary['warnings']  # what the run warned of instead
    held = summary['vehicles']['/hexa1']
    assert any(held['recorded'][name] < held['published'][name] for name in STATE_TOPICS)
    print(f"lenient: {summary['warnings']}")
    code, stderr, summary = _fly_with_a_stalled_bench(domain_id, tmp_path, 'strict', '--strict')
    assert code == 1 and re.search('hexa_suite: FAILED: .*' + STATE_LOSS.pattern, stderr), stderr
    assert summary['status'] == 'failed'


SLOW_DISK = '''# Loaded by every process of the run (PYTHONPATH); slows the bench's writes alone, as a slow disk would.
import os, sys, time
if os.path.basename(sys.argv[0]) == 'bench_node':
    from hexa_bench.recording import committed_file
    _write = committed_file.CommittedFile._write
    def _slow_write(self, data, offset):
        time.sleep({delay})
        return _write(self, data, offset)
    committed_file.CommittedFile._write = _slow_write
'''
LOSSLESS = 'duration: 6.0\nmode: position\nsetpoints:\n  - {t: 0.0, position: [0.0, 0.0, 1.0]}\n' \
           '  - {t: 3.0, position: [1.0, 0.0, 1.5]}\n'


def _fly_lossless(domain_id, tmp_path, name, environment=None, during=None):
    """A lockstep flight of two vehicles; during(bench_pid, probe) runs once the world passes 2 s of sim time."""
    from rosgraph_msgs.msg import Clock

    scenario = tmp_path / 'lossless.yaml'
    scenario.write_text(LOSSLESS)
    probe = RosProbe(domain_id)
    clock = probe.subscribe('/clock', Clock, qos=1)
    process = subprocess.Popen([SUITE, str(scenario), '--vehicles', '2', '--domain-id', str(domain_id), '--quiet',
                                '--output', str(tmp_path / name)], env=ros_environment(domain_id) | (environment or {}),
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        if during is not None:
            probe.spin_until(lambda: clock and clock[-1].clock.sec >= 2, 120.0, 'two seconds of flight')
            during(child_running(process.pid, 'bench_node'), probe)
        stdout, stderr = process.communicate(timeout=300)
    finally:
        probe.close()
        if process.poll() is None:
            process.kill()
    print(stdout[-1500:])
    assert process.returncode == 0, stderr[-3000:]
    return _assert_every_state_recorded(tmp_path / name, ['/hexa1', '/hexa2'], ['/hexa1', '/hexa2'], 6.0)


def test_a_bench_stopped_for_two_seconds_mid_flight_under_load_loses_no_state(busy_cores, domain_id, tmp_path):
    """SIGSTOP freezes the bench, its DDS threads too, with up to lockstep_recorder_lag states it has not
    taken; the world waits, and withholds the republishes that would push those out of the writers'
    history (World.may_publish). Every state is in the bag exactly once."""
    def stall(bench, probe):
        os.kill(bench, signal.SIGSTOP)
        deadline = time.monotonic() + 2.0
        try:
            probe.spin_until(lambda: time.monotonic() > deadline, 5.0, 'the stall')  # spins; the wait is the point
        finally:
            os.kill(bench, signal.SIGCONT)

    _fly_lossless(domain_id, tmp_path, 'stopped', during=stall)


def test_a_bench_on_a_slow_disk_slows_the_flight_and_loses_no_state(busy_cores, domain_id, tmp_path):
    """Every write of the bench's bag takes 20 ms (a sitecustomize in the run's PYTHONPATH slows it):
    the bench falls behind by its lag at every checkpoint, and the world waits for it, losslessly."""
    slow = tmp_path / 'slow_disk'
    slow.mkdir()
    (slow / 'sitecustomize.py').write_text(SLOW_DISK.format(delay=0.02))
    started = time.monotonic()
    _fly_lossless(domain_id, tmp_path, 'slow', {'PYTHONPATH': f'{slow}:{os.environ["PYTHONPATH"]}'})
    print(f'slow disk: flown in {time.monotonic() - started:.1f} s of wall time')
