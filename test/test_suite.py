"""The suite's front door: `hexa_suite` runs, stops, fails and refuses as documented."""

import contextlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock

from hexa_bench.bringup.probe import RosProbe
from hexa_bench.bringup.process_table import node_processes, program_of
from hexa_bench.bringup.processes import executable_path
from hexa_bench.bringup.session import running_suite
from hexa_bench.recording.recorder import read_raw, read_recording
from hexa_common.ros.conversions import ns_from_time
from hexa_common.ros.domains import ros_environment

SUITE = executable_path('hexa_bench', 'hexa_suite')


def _suite(domain_id, *args, timeout=600, figures=False):
    """hexa_suite as a script runs it; figures=False skips its figures (--no-figures) where a test reads none."""
    skip = [] if figures else ['--no-figures']
    return subprocess.run([SUITE, *args, '--domain-id', str(domain_id), '--quiet', *skip],
                          env=ros_environment(domain_id), capture_output=True, text=True, timeout=timeout, check=False)


def _summary(output):
    return json.loads((output / 'summary.json').read_text())['vehicles']


@pytest.fixture(scope='module')
def hover_of_three(tmp_path_factory, shared_run_tools):
    """The installed hover, flown by three vehicles once for the tests that only read it: (its output, stdout)."""
    private_domain, _busy_loops = shared_run_tools
    output = tmp_path_factory.mktemp('hover') / 'three'
    with private_domain() as domain_id:
        result = _suite(domain_id, 'hover', '--vehicles', '3', '--output', str(output))
    print(result.stdout)
    assert result.returncode == 0, result.stderr
    return output, result.stdout


@pytest.mark.xdist_group('hover_of_three')
def test_hover_scenario(hover_of_three):
    output, stdout = hover_of_three
    hexa1 = _summary(output)['/hexa1']
    assert hexa1['first_state_s'] == 0.0
    assert hexa1['settled_rms_error_m'] < 0.01 and hexa1['sim_time_s'] >= 10.0
    assert 'settled RMS' in stdout  # the summary table is printed


@pytest.mark.xdist_group('waypoints_of_two')
def test_waypoints_scenario(waypoints_of_two):
    """The installed square, read from the run two vehicles flew under load (conftest's waypoints_of_two)."""
    output, _stdout, _wall = waypoints_of_two
    summary = _summary(output)
    for namespace in ('/hexa1', '/hexa2'):
        vehicle = summary[namespace]
        assert vehicle['settled_rms_error_m'] < 0.02 and vehicle['final_position_error_m'] < 0.02, namespace
    report = (output / 'report.md').read_text()  # the square is shown, and what it was flown under
    assert '![the flight](flight.png)' in report and (output / 'flight.png').read_bytes()[:4] == b'\x89PNG'
    assert '0 dropped physics steps, 0 messages lost from the bag, 0 failsafes.' in report


def test_gusty_flies_in_the_wind_and_records_every_state_of_it(domain_id, tmp_path):
    """Two vehicles in the same wind, each with its own turbulence: every state and its wind in the bag,
    the wind drawn beside the track, and the flight held to a few centimetres."""
    result = _suite(domain_id, 'gusty', '--vehicles', '2', '--output', str(tmp_path / 'gusty'), figures=True)
    print(result.stdout)
    assert result.returncode == 0, result.stderr
    summary = _summary(tmp_path / 'gusty')
    states = round(16.0 * 250) + 1
    winds = {'/hexa1': [], '/hexa2': []}
    for topic, _time, msg in read_recording(tmp_path / 'gusty' / 'recording' / 'bag',
                                            topics=['/hexa1/wind', '/hexa2/wind']):
        winds[topic.removesuffix('/wind')].append((ns_from_time(msg.header.stamp), msg.vector.x, msg.vector.y))
    for namespace, felt in winds.items():
        assert summary[namespace]['settled_rms_error_m'] < 0.15
        assert len({stamp for stamp, _x, _y in felt}) == states, f'{namespace}: {len(felt)} wind messages'
        assert 2.0 < np.mean([x for _s, x, _y in felt]) < 4.0  # the 3 m/s mean from the west, and its gusts
    assert [w[1:] for w in winds['/hexa1']] != [w[1:] for w in winds['/hexa2']]  # a stream each
    assert (tmp_path / 'gusty' / 'flight.png').read_bytes()[:4] == b'\x89PNG'


def test_a_controller_of_your_own_flies_the_waypoints_through_controller_external(domain_id, start_node, tmp_path,
                                                                                  busy_cores):
    """hexa_suite starts no controller: it says what each vehicle needs and waits for one. Ours, started here
    by hand as a user would start theirs, flies the square to the same bounds as when the suite starts it,
    under two busy loops."""
    from hexa_bench.bringup.graph import share, vehicle_path

    start_node('hexa_control', 'controller_node', ros_args=[
        '-r', '__ns:=/hexa1', '--params-file', str(vehicle_path('firefly.yaml')),
        '--params-file', str(share('hexa_control', 'config', 'controller.yaml'))],
        parameters={'use_sim_time': True, 'frame_prefix': 'hexa1/'})
    result = _suite(domain_id, 'waypoints', '--controller', 'external', '--output', str(tmp_path / 'yours'))
    print(result.stdout)
    assert result.returncode == 0, result.stderr
    assert 'your own controller' in result.stdout
    assert '--controller external: for /hexa1, read /hexa1/odom' in result.stdout
    hexa1 = _summary(tmp_path / 'yours')['/hexa1']
    assert hexa1['settled_rms_error_m'] < 0.02 and hexa1['final_position_error_m'] < 0.02
    assert hexa1['recorded'] == hexa1['published'] == dict.fromkeys(
        ('odom', 'pose', 'imu', 'motor_speed', 'command/motor_speed'), round(22.0 * 250) + 1)


def test_figure_eight_is_sent_as_one_trajectory_recorded_beside_the_flight_and_tracked_within_5_cm(
        domain_id, tmp_path, busy_cores):
    """The scenario's `trajectory:` goes to the controller as one MultiDOFJointTrajectory on
    command/trajectory; the bench records it, the summary measures the flight against it, and with its
    velocity and acceleration fed forward the vehicle tracks it to within 5 cm RMS, under two busy loops."""
    from hexa_bench.bringup.graph import share
    from hexa_bench.bringup.scenario import load

    result = _suite(domain_id, 'figure-eight', '--output', str(tmp_path / 'eight'))
    print(result.stdout)
    assert result.returncode == 0, result.stderr
    assert 'tracking RMS' in result.stdout
    hexa1 = _summary(tmp_path / 'eight')['/hexa1']
    assert hexa1['tracking_rms_m'] <= 0.05
    states = round(27.0 * 250) + 1
    assert hexa1['recorded'] == hexa1['published'] == {
        **dict.fromkeys(('odom', 'pose', 'imu', 'motor_speed', 'command/motor_speed'), states),
        'command/trajectory': 1}
    sent = [m for topic, _t, m in read_recording(tmp_path / 'eight' / 'recording' / 'bag')
            if topic == '/hexa1/command/trajectory']
    reference = load(share('hexa_bench', 'scenarios') / 'figure-eight.yaml').trajectory
    assert len(sent) == 1 and len(sent[0].points) == len(reference.trajectory.points)
    assert ns_from_time(sent[0].header.stamp) == round(reference.t * 1e9)
    for point, expected in zip(sent[0].points[::50], reference.trajectory.points[::50]):
        translation = point.transforms[0].translation
        assert (translation.x, translation.y, translation.z) == expected.position  # the start is the origin
        assert (point.velocities[0].linear.x, point.velocities[0].linear.y) == expected.velocity[:2]


def test_on_measured_data_the_controller_flies_the_square_judged_by_the_truth_with_odometry_two_periods_late(
        domain_id, tmp_path, busy_cores):
    """sensors: the world measures. The IMU is RotorS's ADIS16448; the odometry is noiseless but 8 physics steps
    (two periods) late, so each odom, stamped with the period it goes out in, holds the truth of 8 ms before:
    the lockstep loop loses no step and no message, the bench holds the measurements and the truth, and the
    summary judges the flight by the truth. Under two busy loops."""
    scenario = (tmp_path / 'late.yaml')
    scenario.write_text('description: the square on late odometry\nduration: 10.0\nmode: position\n'
                        'sensors: {imu: default, odometry: {delay_steps: 8, position_sigma: 0.0, velocity_sigma: 0.0,'
                        ' attitude_sigma: 0.0, rate_sigma: 0.0}, seed: 4}\n'
                        'setpoints:\n  - {t: 0.0, position: [0.0, 0.0, 2.0]}\n'
                        '  - {t: 5.0, position: [1.0, 0.0, 2.0]}\n')
    result = _suite(domain_id, str(scenario), '--output', str(tmp_path / 'late'))
    print(result.stdout)
    assert result.returncode == 0, result.stderr
    hexa1 = _summary(tmp_path / 'late')['/hexa1']
    states = round(10.0 * 250) + 1
    names = ('odom', 'pose', 'imu', 'motor_speed', 'ground_truth/odom', 'ground_truth/pose', 'ground_truth/imu',
             'command/motor_speed')
    assert hexa1['recorded'] == hexa1['published'] == dict.fromkeys(names, states)
    assert hexa1['final_position_error_m'] < 0.05
    bag = tmp_path / 'late' / 'recording' / 'bag'
    by_topic = {}
    for topic, _t, msg in read_recording(bag, topics=['/hexa1/odom', '/hexa1/ground_truth/odom', '/hexa1/imu',
                                                      '/hexa1/ground_truth/imu']):
        by_topic.setdefault(topic, {})[ns_from_time(msg.header.stamp)] = msg
    measured, truth = by_topic['/hexa1/odom'], by_topic['/hexa1/ground_truth/odom']
    assert len(measured) == len(truth) == states
    for stamp in sorted(truth)[::50]:
        seen = truth[max(0, stamp - 8_000_000)].pose.pose.position  # two periods before, or t = 0 before that
        position = measured[stamp].pose.pose.position
        assert (position.x, position.y, position.z) == (seen.x, seen.y, seen.z)
    gyro = [by_topic['/hexa1/imu'][s].angular_velocity.x - by_topic['/hexa1/ground_truth/imu'][s].angular_velocity.x
            for s in sorted(truth)]
    assert 0.0 < np.std(gyro) < 0.1 and by_topic['/hexa1/imu'][0].orientation_covariance[0] == -1.0
    assert 'rate_source: imu' in (tmp_path / 'late' / 'logs' / 'hexa1_controller.params.yaml').read_text()
    # The same seed, the same flight, bit for bit: the noise is seeded and the gyroscope paired by stamp.
    again = _suite(domain_id, str(scenario), '--output', str(tmp_path / 'again'))
    assert again.returncode == 0, again.stderr
    for name in ('odom', 'imu', 'ground_truth/odom', 'command/motor_speed'):
        topic = f'/hexa1/{name}'
        first, second = (list(read_raw(tmp_path / run / 'recording' / 'bag', {topic})) for run in ('late', 'again'))
        assert [bytes(m[2]) for m in first] == [bytes(m[2]) for m in second] and len(first) == states, topic


def test_sensors_that_add_no_noise_fly_the_states_of_a_world_without_sensors_bit_for_bit(domain_id, tmp_path):
    """sensors: {imu: none, odometry: none}: the world measures, the controller's rate loop flies the gyroscope
    paired by stamp, and the truth, the measurements and the commands are what a world without sensors gives."""
    plain = 'duration: 3.0\nmode: position\nsetpoints:\n  - {t: 0.0, position: [0.5, 0.0, 1.0]}\n'
    for name, text in (('plain', plain), ('silent', plain + 'sensors: {imu: none, odometry: none}\n')):
        (tmp_path / f'{name}.yaml').write_text(text)
        result = _suite(domain_id, str(tmp_path / f'{name}.yaml'), '--output', str(tmp_path / name))
        assert result.returncode == 0, result.stderr

    def payloads(run, topic):
        return [bytes(m[2]) for m in read_raw(tmp_path / run / 'recording' / 'bag', {topic})]

    assert payloads('silent', '/hexa1/ground_truth/odom') == payloads('plain', '/hexa1/odom')
    assert payloads('silent', '/hexa1/command/motor_speed') == payloads('plain', '/hexa1/command/motor_speed')
    measured = [deserialize_message(m, Odometry) for m in payloads('silent', '/hexa1/odom')]
    truth = [deserialize_message(m, Odometry) for m in payloads('plain', '/hexa1/odom')]
    assert [(m.pose.pose, m.twist.twist) for m in measured] == [(m.pose.pose, m.twist.twist) for m in truth]


def test_attitude_steps_scenario(domain_id, tmp_path):
    result = _suite(domain_id, 'attitude-steps', '--output', str(tmp_path / 'steps'))
    print(result.stdout)
    assert result.returncode == 0, result.stderr
    hexa1 = _summary(tmp_path / 'steps')['/hexa1']
    assert hexa1['final_position_error_m'] < 0.05  # altitude held through the steps


def test_flip_scenario_recovers_and_records_the_euler_shadow(domain_id, tmp_path):
    result = _suite(domain_id, 'flip', '--output', str(tmp_path / 'flip'))
    print(result.stdout)
    assert result.returncode == 0, result.stderr
    hexa1 = _summary(tmp_path / 'flip')['/hexa1']
    notes = json.loads((tmp_path / 'flip' / 'summary.json').read_text())['notes']
    assert any(n.startswith('/hexa1_euler: model halted') and 'expected' in n for n in notes), notes
    assert hexa1['first_state_s'] == 0.0
    assert hexa1['peak_tilt_deg'] > 170.0 and hexa1['final_tilt_deg'] < 1.0  # a full flip, level again
    assert hexa1['final_position_error_m'] < 0.1
    topics = {topic for topic, _t, _m in read_recording(tmp_path / 'flip' / 'recording' / 'bag')}
    assert {'/hexa1/odom', '/hexa1_euler/odom', '/hexa1/command/motor_speed'} <= topics
    divergence = (tmp_path / 'flip' / 'recording' / 'divergence.csv').read_text().splitlines()
    assert len(divergence) > 1000 and divergence[0] == 'vehicle,stamp_s,position_m,attitude_rad'


def test_a_scenario_stops_a_rotor_on_time_and_the_summary_reports_the_flight_around_it(domain_id, tmp_path):
    """rotor-failure flies both layouts in one world: /hexa1 the Firefly, /hexa2 PPNNPN."""
    scenario = 'rotor-failure'
    result = _suite(domain_id, scenario, '--output', str(tmp_path / scenario), figures=True)
    print(result.stdout)
    assert result.returncode == 0, result.stderr
    summary = _summary(tmp_path / scenario)
    assert sorted(summary) == ['/hexa1', '/hexa2']
    for namespace, vehicle in summary.items():
        faults = vehicle['faults']
        assert faults['fault_at_s'] == 8.0 and 0.0 < faults['detection_latency_s'] < 0.5, namespace
        assert faults['peak_altitude_loss_m'] < 0.1 and vehicle['final_position_error_m'] < 0.05, namespace
        assert vehicle['final_tilt_deg'] < 2.0, namespace  # level, whatever the heading
    # PPNNPN keeps full control: its heading holds; the Firefly gives up yaw and turns.
    assert abs(summary['/hexa2']['faults']['mean_yaw_rate_after_rad_s']) < 0.01
    assert abs(summary['/hexa1']['faults']['mean_yaw_rate_after_rad_s']) > 0.05
    assert 'found by the controller after' in result.stdout
    measured = ('/hexa1/motor_speed', '/hexa2/motor_speed')
    speeds = {topic: m.velocity[0] for topic, _t, m in read_recording(tmp_path / scenario / 'recording' / 'bag')
              if topic in measured}  # the last of each
    assert speeds == pytest.approx({'/hexa1/motor_speed': 0.0, '/hexa2/motor_speed': 0.0}, abs=1e-6)
    assert (tmp_path / scenario / 'fault.png').read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    report = (tmp_path / scenario / 'report.md').read_text()
    assert '![around the fault](fault.png)' in report and 'Around the first fault, /hexa1, /hexa2' in report


@pytest.mark.xdist_group('hover_of_three')
def test_three_vehicles_fly_and_are_recorded(hover_of_three):
    output, _stdout = hover_of_three
    summary = _summary(output)
    assert sorted(summary) == ['/hexa1', '/hexa2', '/hexa3']
    assert all(v['settled_rms_error_m'] < 0.01 and v['first_state_s'] == 0.0 for v in summary.values())
    topics = {topic for topic, _t, _m in read_recording(output / 'recording' / 'bag')}
    assert {f'/hexa{k}/odom' for k in (1, 2, 3)} <= topics


def _start_in_background(domain_id, tmp_path, scenario='waypoints', output=None, vehicles=1):
    process = subprocess.Popen([SUITE, scenario, '--domain-id', str(domain_id), '--quiet', '--vehicles', str(vehicles),
                                '--output', str(output or tmp_path / 'run')], env=ros_environment(domain_id),
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60.0
    while len(node_processes(domain_id)) < 3:  # bench, the controller (or their host), and the dynamics world
        assert process.poll() is None, process.communicate()
        assert time.monotonic() < deadline, 'the suite did not start its nodes'
        time.sleep(0.1)  # polling /proc; nothing here synchronises on the sleep
    return process


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
def test_interrupt_mid_run_leaves_no_process(domain_id, tmp_path, sig):
    process = _start_in_background(domain_id, tmp_path, 'flip')
    assert node_processes(domain_id)
    process.send_signal(sig)
    _, stderr = process.communicate(timeout=60)
    assert process.returncode == 128 + sig, stderr  # 130 for SIGINT, 143 for SIGTERM
    assert 'interrupted' in stderr and 'Traceback' not in stderr
    assert node_processes(domain_id) == []


def test_a_suite_killed_at_random_moments_under_load_leaves_nothing_running_and_a_whole_bag(busy_cores, tmp_path,
                                                                                            test_domain):
    """SIGKILL mid-flight: every node follows within 2 s and the bag holds every state up to the end, for all."""
    import random

    seed = random.randrange(10**6)
    print(f'seed {seed}')  # a failure reproduces with random.Random(seed)
    moments = random.Random(seed)
    for attempt in range(3):
        with test_domain() as domain_id:
            output = tmp_path / f'run{attempt}'
            process = _start_in_background(domain_id, tmp_path, 'waypoints', output=output, vehicles=2)
            deadline = time.monotonic() + 60.0
            # The flight has begun once the bench holds a state of each vehicle: its metadata.yaml,
            # rewritten four times a second, says so. (The world's first state can go out a second
            # or more before the bench has matched it, under load: fresh-clone run at 4d0eb44.)
            while not _bench_holds_states(output, ['/hexa1/odom', '/hexa2/odom']):
                assert process.poll() is None and time.monotonic() < deadline, 'the flight never began'
                time.sleep(0.05)  # polling the file system
            if attempt == 0:
                _assert_the_suite_receives_over_loopback_udp_only(process.pid, domain_id)
            # Which sim time the world had reached when, in wall time: a probe follows /clock until the kill.
            probe, heard = RosProbe(domain_id), []
            probe.subscribe('/clock', Clock, qos=1000, keep=False,
                            callback=lambda msg, heard=heard: heard.append((time.monotonic(), ns_from_time(msg.clock))))
            moment = time.monotonic() + moments.uniform(0.5, 3.5)  # the random moment mid-flight
            try:
                probe.spin_until(lambda moment=moment: time.monotonic() > moment, 10.0, 'the moment to kill')
                process.kill()  # SIGKILL: the suite cannot clean up; its nodes must follow it by themselves
                killed_at = time.monotonic()
            finally:
                probe.close()
            # Every state the world had published a second of wall time before the kill must be in the bag.
            due = max([stamp for wall, stamp in heard if wall <= killed_at - 1.0], default=0)
            process.communicate(timeout=10)
            while node_processes(domain_id) and time.monotonic() < killed_at + 2.0:
                time.sleep(0.02)  # polling /proc
            all_gone_s = time.monotonic() - killed_at
            left = [f'{pid} {program_of(pid)}' for pid in node_processes(domain_id)]
            assert left == [], f'seed {seed}, kill {attempt}: still running 2 s after the SIGKILL'
        # An orphaned bench closes the bag and skips the derived files, so that it is gone in time.
        assert 'not written' in (output / 'logs' / 'bench.log').read_text(), f'seed {seed}, kill {attempt}'
        assert not (output / 'recording' / 'poses.csv').exists()
        stamps = {}
        for topic, _time, message in read_recording(output / 'recording' / 'bag'):
            if topic.endswith('/odom'):
                stamps.setdefault(topic, []).append(message.header.stamp.sec * 10**9 + message.header.stamp.nanosec)
        assert sorted(stamps) == ['/hexa1/odom', '/hexa2/odom'], f'seed {seed}, kill {attempt}'
        for topic, found in stamps.items():
            # In lockstep the world never outruns the bench: every state from t = 0, once, no gap.
            assert found == [k * 4_000_000 for k in range(len(found))], f'seed {seed}, kill {attempt}: {topic}'
            assert found[-1] >= due, f'seed {seed}, kill {attempt}: {topic} ends at {found[-1]} ns, before {due} ns'
        print(f'kill {attempt}: {len(stamps["/hexa1/odom"])} states of each vehicle in the bag, up to '
              f'{stamps["/hexa1/odom"][-1] * 1e-9:.3f} s of sim time (the world was at {due * 1e-9:.3f} s a second '
              f'before the kill); every node gone {all_gone_s:.2f} s after the SIGKILL')


def _udp_addresses_and_shared_memory(pid):
    """The local IPv4 addresses (hex, as /proc/net/udp has them) of pid's UDP sockets, and
    whether pid maps a Fast DDS shared-memory port."""
    inodes = set()
    for fd in Path(f'/proc/{pid}/fd').iterdir():
        with contextlib.suppress(OSError):
            target = os.readlink(fd)
            if target.startswith('socket:['):
                inodes.add(target[len('socket:['):-1])
    rows = [line.split() for line in Path('/proc/net/udp').read_text().splitlines()[1:]]
    addresses = {row[1].split(':')[0] for row in rows if row[9] in inodes}
    return addresses, '/dev/shm/fastrtps_port' in Path(f'/proc/{pid}/maps').read_text()


def _assert_the_suite_receives_over_loopback_udp_only(suite, domain_id):
    """A SIGKILLed suite must leave no shared-memory port whose lock a node's publish then waits on."""
    addresses, shared_memory = _udp_addresses_and_shared_memory(suite)
    assert addresses == {'0100007F'} and not shared_memory, (addresses, shared_memory)  # 127.0.0.1 only
    world = next(pid for pid in node_processes(domain_id) if program_of(pid) == 'dynamics_node')
    assert _udp_addresses_and_shared_memory(world)[1], 'the nodes keep shared memory among themselves'


def _bench_holds_states(output, topics):
    """Whether the bench's open bag already holds a message of each topic (from its metadata.yaml)."""
    import yaml

    try:
        metadata = yaml.safe_load((output / 'recording' / 'bag' / 'metadata.yaml').read_text())
    except (OSError, yaml.YAMLError):
        return False  # not there yet, or being replaced
    information = (metadata or {}).get('rosbag2_bagfile_information', {})
    counts = {entry['topic_metadata']['name']: entry['message_count']
              for entry in information.get('topics_with_message_count', [])}
    return all(counts.get(topic, 0) > 0 for topic in topics)


@pytest.mark.parametrize('vehicles, program, name', [(1, b'controller_node', 'hexa1_controller'),
                                                     (2, b'controller_host', 'controllers')])
def test_a_dead_node_fails_the_run_and_is_named(domain_id, tmp_path, vehicles, program, name):
    """One vehicle's controller is its own process; more vehicles' controllers share one, the host."""
    process = _start_in_background(domain_id, tmp_path, 'flip', vehicles=vehicles)
    controller = next(pid for pid in node_processes(domain_id) if program in Path(f'/proc/{pid}/cmdline').read_bytes())
    os.kill(controller, signal.SIGKILL)
    _, stderr = process.communicate(timeout=60)
    print(stderr)
    assert process.returncode == 1
    assert f'{name} ' in stderr
    assert node_processes(domain_id) == []


@pytest.mark.parametrize('content, message', [
    ('duration: 5.0\nmode: position\nsetpoints:\n  - {t: 0.0, position: [0.0, 0.0]}\n', 'line 4'),
    ('duration: 5.0\nmode: hover\nsetpoints: []\n', 'line 2'),
    ('duration: 5.0\nsetpoints:\n  - {t: 0.0, position: [0, 0, 1]\n', 'line 4'),
    ('duration: 5.0\nspeed: 3\nsetpoints:\n  - {t: 0.0, position: [0, 0, 1]}\n', "unknown key 'speed'"),
    ('duration: 5.0\nvehicle: [firefly.yaml, hexacopter.yaml]\nsetpoints:\n  - {t: 0.0, position: [0, 0, 1]}\n',
     "line 2: vehicle 'hexacopter.yaml': "),
    ('duration: 5.0\nsetpoints:\n  - {t: 0.0, position: [0, 0, 1]}\nfaults:\n  - {t: 1.0, rotor: 9, kind: stop}\n',
     'line 5: faults: rotor 9 at t = 1 s: the vehicle has rotors 1-6'),
])
def test_malformed_scenario_is_refused_before_anything_starts(domain_id, tmp_path, content, message):
    scenario = tmp_path / 'bad.yaml'
    scenario.write_text(content)
    result = _suite(domain_id, str(scenario), '--output', str(tmp_path / 'out'), timeout=60)
    assert result.returncode == 2 and message in result.stderr and 'bad.yaml' in result.stderr, result.stderr
    assert len(result.stderr.strip().splitlines()) == 1 and 'Traceback' not in result.stderr, result.stderr  # one line
    assert not (tmp_path / 'out' / 'logs').exists()


def test_unknown_scenario_and_unwritable_output_are_refused(domain_id, tmp_path):
    result = _suite(domain_id, 'barrel-roll', timeout=60)
    assert result.returncode == 2 and "unknown scenario 'barrel-roll'" in result.stderr and 'hover' in result.stderr
    blocker = tmp_path / 'file'
    blocker.write_text('')
    result = _suite(domain_id, 'hover', '--output', str(blocker / 'out'), timeout=60)
    assert result.returncode == 2 and 'cannot be written' in result.stderr


def test_users_harness_flies_the_suite_from_a_test():
    with running_suite() as suite:
        suite.publish_setpoint((0.0, 0.0, 1.0))
        reached = suite.wait_sim_time(6.0)
        z = suite.latest_odometry().pose.pose.position.z
        print(f'harness: at t = {reached:.2f} s the vehicle is at {z:.4f} m')
        assert abs(z - 1.0) < 0.01
        # It follows /clock, odometry and /diagnostics without keeping them: a session may last hours.
        assert suite.probe.messages and not any(suite.probe.messages.values())
        processes = [p.process.pid for p in suite.processes]
    assert all(not Path(f'/proc/{pid}').exists() or b'zombie' in Path(f'/proc/{pid}/status').read_bytes().lower()
               for pid in processes)


if __name__ == '__main__':
    sys.exit(pytest.main([__file__, '-v']))


def test_real_time_run_is_paced_by_the_wall_clock(domain_id, tmp_path):
    scenario = tmp_path / 'short.yaml'
    scenario.write_text('duration: 3.0\nmode: position\nsetpoints:\n  - {t: 0.0, position: [0.0, 0.0, 0.5]}\n')
    started = time.monotonic()
    result = _suite(domain_id, str(scenario), '--real-time', '--output', str(tmp_path / 'rt'))
    elapsed = time.monotonic() - started
    assert result.returncode == 0, result.stderr
    params = (tmp_path / 'rt' / 'logs' / 'dynamics.params.yaml').read_text()
    assert 'lockstep: false' in params
    # Sim time cannot outrun the wall clock when free-running at a real-time factor of 1.
    assert elapsed > 3.0 and _summary(tmp_path / 'rt')['/hexa1']['sim_time_s'] >= 3.0


def test_list_shows_every_installed_scenario_with_its_description():
    import yaml

    from hexa_bench.bringup.graph import share

    result = subprocess.run([SUITE, '--list'], capture_output=True, text=True, timeout=60, check=False)
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    installed = sorted(share('hexa_bench', 'scenarios').glob('*.yaml'))
    assert len(lines) == 2 * len(installed) >= 2 * 9
    for path, (head, where) in zip(installed, zip(lines[::2], lines[1::2])):
        description = yaml.safe_load(path.read_text())['description']
        assert head.split()[0] == path.stem and head.endswith(description) and where.strip() == str(path)
