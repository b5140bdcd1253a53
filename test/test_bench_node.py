"""The bench node recording live lockstep flights of a quaternion vehicle and its Euler shadow."""

import os
import signal
import time
from collections import Counter

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState

from hexa_bench.recording.recorded_topics import bench_counts
from hexa_bench.recording.recorder import read_recording, recording_parts
from hexa_common.core.vehicle import VehicleParameters
from hexa_common.ros.conversions import command_to_msg, ns_from_time
from hexa_common.ros.diagnostics import diagnostic_values

STARTUP = 30.0
PERIOD_NS = 4_000_000
HOVER = VehicleParameters().hover_rotor_speed
STATE_TOPICS = ('odom', 'pose', 'imu', 'motor_speed')


def _start_pair(start_node, **extra):
    common = {'lockstep': True, 'initial_position': [0.0, 0.0, 5.0], **extra}
    return [
        start_node('hexa_dynamics', 'dynamics_node', parameters=common),
        start_node('hexa_dynamics', 'dynamics_node', ros_args=['-r', '__ns:=/euler'],
                   parameters={**common, 'attitude_representation': 'euler', 'publish_clock': False}),
    ]


def _stamps(messages):
    return Counter(m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in messages)


def _answer_each_state_once(probe, namespace, answers):
    """Answer the states stamped below answers periods, each exactly once, then stop answering."""
    prefix = f'{namespace}/' if namespace else ''
    publisher = probe.publisher(f'{prefix}command/motor_speed', JointState)
    answered = set()

    def answer(odometry):
        stamp = ns_from_time(odometry.header.stamp)
        if stamp < answers * PERIOD_NS and stamp not in answered:
            answered.add(stamp)
            publisher.publish(command_to_msg([HOVER * 1.01] * 3 + [HOVER] * 3, stamp))

    probe.subscribe(f'{prefix}odom', Odometry, callback=answer)


def test_lockstep_flight_is_recorded_whole(probe, start_node, tmp_path):
    output = tmp_path / 'bench'
    bench = start_node('hexa_bench', 'bench_node', parameters={'output_dir': str(output)})
    diagnostics = probe.subscribe('/diagnostics', DiagnosticArray)
    # A state is republished only after 2 s without its answer, so while this probe answers,
    # however loaded the machine, every state in between is published exactly once. The worlds
    # wait for the bench to hold each state too, as the suite's do: without that a bench that
    # the machine's load held back lost 15 of 201 states from the writers' history (fresh clone
    # at 3401013, with other work running).
    nodes = _start_pair(start_node, lockstep_republish_period=2.0, lockstep_recorders=['/hexa_bench'])
    answers = 200
    # Answer only once the bench hears both vehicles (their first state, republished), so it misses nothing.
    probe.spin_until(lambda: bench_counts(diagnostics).get('/euler/odom', 0) > 0
                     and bench_counts(diagnostics).get('/odom', 0) > 0, STARTUP, 'the bench hearing both vehicles',
                     watch=[bench, *nodes])
    for namespace in ('', '/euler'):
        _answer_each_state_once(probe, namespace, answers)
    expected = answers + 1
    probe.spin_until(lambda: min(bench_counts(diagnostics).get(f'{ns}/{t}', 0) for ns in ('', '/euler')
                                 for t in STATE_TOPICS) >= expected, STARTUP, 'the bench recording every state',
                     watch=[bench, *nodes])
    # With every state in and none coming (the worlds stopped: no republish either), the bench says how far it
    # holds twice a second all the same: a world that missed the word hears it again.
    from std_msgs.msg import Header

    from hexa_common.ros.interface import RECORDED_QOS, recorded_topic
    words = []
    for node in nodes:
        os.kill(node.process.pid, signal.SIGSTOP)
    try:
        probe.subscribe(recorded_topic('/hexa_bench'), Header, qos=RECORDED_QOS,
                        callback=lambda msg: words.append(ns_from_time(msg.stamp)), keep=False)
        probe.spin_until(lambda: len(words) >= 3, 5.0, 'the word said again without new states', watch=[bench])
    finally:
        for node in nodes:
            os.kill(node.process.pid, signal.SIGCONT)
    assert set(words) == {answers * PERIOD_NS}
    assert bench.stop(signal.SIGINT) == 0
    recorded = {}
    for topic, _time, message in read_recording(output / 'bag'):
        recorded.setdefault(topic, []).append(message)
    for namespace in ('', '/euler'):
        for name in STATE_TOPICS:
            stamps = _stamps(recorded[f'{namespace}/{name}'])
            # Every state is there; those in between were published once. The first and the
            # last waited for an answer, so the node republished them.
            assert sorted(stamps) == [k * PERIOD_NS for k in range(expected)], f'{namespace}/{name}'
            assert all(stamps[k * PERIOD_NS] == 1 for k in range(1, answers)), f'{namespace}/{name}'
        commands = _stamps(recorded[f'{namespace}/command/motor_speed'])
        assert commands == Counter({k * PERIOD_NS: 1 for k in range(answers)})
    clock = Counter(m.clock.sec * 10**9 + m.clock.nanosec for m in recorded['/clock'])
    assert sorted(clock) == [k * PERIOD_NS for k in range(expected)]
    print(f'bag: {sum(len(v) for v in recorded.values())} messages on {len(recorded)} topics, '
          f'{answers} commands per vehicle, states 0..{answers} all present')
    rows = np.genfromtxt(output / 'divergence.csv', delimiter=',', names=True, dtype=None, encoding=None)
    assert len(rows) == expected and set(rows['vehicle']) == {'/euler'}
    assert float(np.max(rows['position_m'])) < 1e-9  # same commands, no gimbal lock: the models agree
    assert (output / 'divergence.png').read_bytes()[:4] == b'\x89PNG'
    poses = np.genfromtxt(output / 'poses.csv', delimiter=',', names=True, dtype=None, encoding=None)
    assert len(poses) >= 2 * expected


def test_killed_bench_leaves_readable_bags(probe, start_node, tmp_path):
    diagnostics = probe.subscribe('/diagnostics', DiagnosticArray)
    for sig, split in ((signal.SIGTERM, 0.0), (signal.SIGKILL, 0.5)):
        output = tmp_path / f'bench_{sig.name}'
        diagnostics.clear()
        bench = start_node('hexa_bench', 'bench_node',
                           parameters={'output_dir': str(output), 'bag_split_seconds': split, 'vehicles': ['/']})
        node = start_node('hexa_dynamics', 'dynamics_node', parameters={'real_time_factor': 4.0})
        probe.spin_until(lambda: bench_counts(diagnostics).get('/odom', 0) > 1500, STARTUP, 'a while of recording',
                         watch=[bench, node])
        bench.stop(sig)
        node.stop()
        parts = recording_parts(output / 'bag')
        count = sum(1 for topic, _t, _m in read_recording(output / 'bag') if topic == '/odom')
        print(f'{sig.name}: {len(parts)} readable bag part(s), {count} odometry messages')
        assert parts and count > (1000 if sig is signal.SIGKILL else 1500)


def test_the_bench_says_which_command_publishers_it_is_matched_to(probe, start_node, tmp_path):
    """The suite starts the world only once the bench is matched to each controller (a bench that only
    saw the publisher in the graph lost the first 13 commands of an external controller in CI);
    a best-effort publisher, which the bench's reliable subscription never matches, stays at 0."""
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    from hexa_bench.recording.recorded_topics import matched_publishers

    bench = start_node('hexa_bench', 'bench_node', parameters={'output_dir': str(tmp_path / 'bench'),
                                                               'vehicles': ['/a', '/b']})
    diagnostics = probe.subscribe('/diagnostics', DiagnosticArray)
    probe.publisher('/a/command/motor_speed', JointState, QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
    probe.publisher('/b/command/motor_speed', JointState,
                    QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT))

    def said() -> dict[str, int]:
        values = [diagnostic_values(m, 'hexa_bench') for m in diagnostics]
        return matched_publishers(next((v for v in reversed(values) if v), {}))

    probe.spin_until(lambda: said().get('/a/command/motor_speed', 0) == 1, STARTUP, 'the bench matched to /a',
                     watch=[bench])
    diagnostics.clear()
    probe.spin_until(lambda: bool(said()), 10.0, 'one more bench status', watch=[bench])
    assert said() == {'/a/command/motor_speed': 1, '/b/command/motor_speed': 0}
    assert bench.stop() == 0


def test_unwritable_output_folder_stops_the_bench_at_start(start_node, tmp_path):
    blocker = tmp_path / 'a_file'
    blocker.write_text('')
    bench = start_node('hexa_bench', 'bench_node', parameters={'output_dir': str(blocker / 'results')})
    assert bench.wait(timeout=STARTUP) != 0
    assert 'cannot take a recording' in bench.output


def test_a_bench_that_hears_nothing_leaves_an_empty_bag_says_so_and_never_writes_over_an_earlier_run(
        start_node, tmp_path):
    output = tmp_path / 'quiet'
    bench = start_node('hexa_bench', 'bench_node', parameters={'output_dir': str(output), 'vehicles': ['/']})
    deadline = time.monotonic() + STARTUP
    while not (output / 'bag' / 'metadata.yaml').exists() and time.monotonic() < deadline and bench.poll() is None:
        time.sleep(0.05)  # polling the folder: the bag is made at start, before any message
    assert (output / 'bag' / 'metadata.yaml').exists(), bench.output
    assert bench.stop() == 0
    assert list(read_recording(output / 'bag')) == [] and 'heard no odometry of /' in bench.output
    written = {name: (output / name).read_bytes() for name in ('poses.csv', 'divergence.csv', 'divergence.png')}
    for leftover in ('bag', 'poses.csv', 'divergence.png'):  # an earlier run's results, whichever is left
        folder = tmp_path / f'again_{leftover}'
        folder.mkdir()
        (folder / leftover).write_bytes(b'an earlier run')
        again = start_node('hexa_bench', 'bench_node', parameters={'output_dir': str(folder), 'vehicles': ['/']})
        assert again.wait(timeout=STARTUP) != 0 and f'it holds {leftover} of an earlier run' in again.output
        assert (folder / leftover).read_bytes() == b'an earlier run'
    assert {name: (output / name).read_bytes() for name in written} == written


def test_recording_pauses_and_resumes_by_parameter_and_service(probe, start_node, tmp_path):
    from std_srvs.srv import Trigger

    bench = start_node('hexa_bench', 'bench_node', parameters={'output_dir': str(tmp_path / 'b'), 'vehicles': ['/']})
    diagnostics = probe.subscribe('/diagnostics', DiagnosticArray)
    node = start_node('hexa_dynamics', 'dynamics_node')
    probe.spin_until(lambda: bench_counts(diagnostics).get('/odom', 0) > 50, STARTUP, 'recording', watch=[bench, node])
    assert probe.set_parameter('/hexa_bench', 'recording', False).successful
    diagnostics.clear()

    def paused_counts():  # the world publishes /diagnostics too: only the bench's count
        return [bench_counts([m]).get('/odom', 0) for m in diagnostics if diagnostic_values(m, 'hexa_bench')]

    # Three of the bench's own: the first may have left before the pause took effect.
    probe.spin_until(lambda: len(paused_counts()) >= 3, 10.0, "three of the bench's /diagnostics while paused")
    paused = paused_counts()
    assert len(set(paused[-2:])) == 1  # nothing recorded while paused
    assert probe.call(Trigger, '/hexa_bench/start_recording', Trigger.Request(), timeout=10.0).success
    probe.spin_until(lambda: bench_counts(diagnostics).get('/odom', 0) > paused[-1] + 50, 10.0, 'recording again',
                     watch=[bench, node])
