"""The dynamics node as a user meets it: the real executable, over real topics.

Each test runs `dynamics_node` as its own process on a private ROS_DOMAIN_ID. Lockstep
tests answer every state they receive; free-running tests publish from a probe timer.
Every wait is bounded and polls for its condition.
"""

import math
import pathlib
import signal
import time

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from scipy.spatial.transform import Rotation
from sensor_msgs.msg import Imu, JointState

from hexa_bench.testing.flood import CommandFlood
from hexa_bench.testing.lockstep import LockstepResponder
from hexa_common.core.vehicle import VehicleParameters
from hexa_common.ros.conversions import command_to_msg, ns_from_time
from hexa_common.ros.diagnostics import diagnostic_values
from hexa_dynamics.physics.simulation import CommandRefusal

VEHICLE = VehicleParameters()
HOVER = VEHICLE.hover_rotor_speed
PERIOD_NS = 4_000_000  # 250 Hz publishing
STARTUP = 30.0  # s allowed for a node to come up and be discovered


def _hover(_odometry=None):
    return [HOVER] * 6


def _position(odometry):
    p = odometry.pose.pose.position
    return np.array([p.x, p.y, p.z])


def _lockstep(start_node, **parameters):
    return start_node('hexa_dynamics', 'dynamics_node', parameters={'lockstep': True, **parameters})


def _latest_diagnostics(probe, node, condition=lambda values: True, timeout=10.0):
    """Wait for a /diagnostics status of the dynamics node that satisfies condition."""
    received = probe.messages.get('/diagnostics')
    if received is None:
        received = probe.subscribe('/diagnostics', DiagnosticArray)
    found = {}

    def matches():
        for msg in reversed(received):
            values = diagnostic_values(msg, 'hexa_dynamics')
            if values and condition(values):
                found.update(values)
                return True
        return False

    probe.spin_until(matches, timeout, 'matching /diagnostics', watch=[node])
    return found


def test_hover_command_holds_altitude(probe, start_node):
    node = _lockstep(start_node, initial_position=[1.0, -2.0, 3.0])
    responder = LockstepResponder(probe, _hover)
    probe.spin_for_messages('odom', 1251, STARTUP, watch=[node])  # 5 s of sim time
    positions = np.array([_position(m) for m in responder.states])
    drift = np.abs(positions - [1.0, -2.0, 3.0]).max()
    print(f'hover: largest deviation over {ns_from_time(responder.states[-1].header.stamp) / 1e9:.2f} s = '
          f'{drift:.3e} m')
    assert drift < 1e-6


def test_ground_truth_is_published_always_and_is_the_state_itself_without_sensors(probe, start_node):
    """INTERFACE.md: ground_truth/odom, /pose and /imu carry the exact state, always; with the sensors off odom, pose
    and imu are that state too, so each pair holds the same message."""
    node = _lockstep(start_node, initial_position=[0.0, 0.0, 2.0])
    truth = {name: probe.subscribe(f'ground_truth/{name}', kind) for name, kind in
             (('odom', Odometry), ('pose', PoseStamped), ('imu', Imu))}
    outputs = {name: probe.subscribe(name, kind) for name, kind in
               (('pose', PoseStamped), ('imu', Imu))}
    responder = LockstepResponder(probe, _hover)
    probe.spin_until(lambda: min(len(m) for m in truth.values()) >= 50, STARTUP, 'ground truth', watch=[node])
    stamps = {ns_from_time(m.header.stamp): m for m in responder.states}
    for message in truth['odom'][:50]:
        assert message == stamps[ns_from_time(message.header.stamp)]
    for name in ('pose', 'imu'):
        by_stamp = {ns_from_time(m.header.stamp): m for m in outputs[name]}
        assert all(m == by_stamp[ns_from_time(m.header.stamp)] for m in truth[name][:40]), name


def _rates_after(probe, start_node, command, seconds=0.4):
    node = _lockstep(start_node, initial_position=[0.0, 0.0, 10.0], motor_time_constant=0.0)
    responder = LockstepResponder(probe, lambda _odometry: command)
    probe.spin_for_messages('odom', round(seconds * 250) + 1, STARTUP, watch=[node])
    angular = responder.states[-1].twist.twist.angular
    return angular.x, angular.y, angular.z


def test_left_rotors_faster_roll_right(probe, start_node):
    roll_rate, pitch_rate, _ = _rates_after(probe, start_node, [HOVER * 1.02] * 3 + [HOVER] * 3)
    print(f'left rotors +2 %: body rates FLU roll {roll_rate:.4f}, pitch {pitch_rate:.4f} rad/s')
    # FLU: positive roll about x forward lifts the left arm, i.e. the vehicle banks right.
    assert roll_rate > 0.1 and abs(pitch_rate) < 1e-3 * roll_rate


def test_counter_clockwise_rotors_faster_yaw_clockwise(probe, start_node):
    _, _, yaw_rate = _rates_after(probe, start_node, [HOVER * 1.03, HOVER] * 3)
    print(f'counter-clockwise rotors +3 %: FLU yaw rate {yaw_rate:.4f} rad/s')
    assert yaw_rate < -0.01  # clockwise seen from above is negative about z up


def _scripted(odometry):
    """A command that depends only on the stamp, so two vehicles can be fed alike."""
    t = ns_from_time(odometry.header.stamp) * 1e-9
    return [HOVER * (1.02 + 0.01 * math.sin(3 * t) * s + 0.004 * d)
            for s, d in zip((1, 1, 1, -1, -1, -1), VEHICLE.rotor_directions)]


def test_enu_and_ned_outputs_describe_the_same_motion(probe, start_node):
    nodes = [
        _lockstep(start_node, frame_convention='enu', initial_position=[1.0, 2.0, 5.0]),
        start_node('hexa_dynamics', 'dynamics_node', ros_args=['-r', '__ns:=/ned'], parameters={
            'lockstep': True, 'frame_convention': 'ned', 'initial_position': [2.0, 1.0, -5.0],
            'initial_yaw': math.pi / 2, 'publish_clock': False}),
    ]
    enu = LockstepResponder(probe, _scripted)
    ned = LockstepResponder(probe, _scripted, namespace='/ned')
    probe.spin_until(lambda: len(enu.states) > 500 and len(ned.states) > 500, STARTUP, '500 states of each',
                     watch=nodes)
    enu_by_stamp = {ns_from_time(m.header.stamp): m for m in enu.states}
    compared = 0
    for msg in ned.states:
        other = enu_by_stamp.get(ns_from_time(msg.header.stamp))
        if other is None:
            continue
        assert other.header.frame_id == 'odom' and msg.header.frame_id == 'odom_ned'
        assert msg.child_frame_id == 'base_link_frd'
        assert msg.pose.pose.orientation.w >= 0.0 and other.pose.pose.orientation.w >= 0.0  # canonical
        p_ned, p_enu = _position(msg), _position(other)
        np.testing.assert_allclose(p_enu, [p_ned[1], p_ned[0], -p_ned[2]], atol=1e-9)
        q_ned, q_enu = (Rotation.from_quat([o.x, o.y, o.z, o.w]) for o in
                        (msg.pose.pose.orientation, other.pose.pose.orientation))
        ned_to_enu = np.array([[0, 1, 0], [1, 0, 0], [0, 0, -1]])
        np.testing.assert_allclose(q_enu.as_matrix(), ned_to_enu @ q_ned.as_matrix() @ np.diag([1, -1, -1]),
                                   atol=1e-9)
        w_ned, w_enu = msg.twist.twist.angular, other.twist.twist.angular
        np.testing.assert_allclose([w_enu.x, w_enu.y, w_enu.z], [w_ned.x, -w_ned.y, -w_ned.z], atol=1e-9)
        compared += 1
    moved = np.linalg.norm(_position(enu.states[-1]) - [1.0, 2.0, 5.0])
    print(f'ENU and NED agree on {compared} states; the vehicle moved {moved:.3f} m')
    assert compared > 400 and moved > 0.05


def _lockstep_record(probe, start_node, count):
    node = _lockstep(start_node, initial_position=[0.0, 0.0, 2.0])
    recorded = {topic: probe.subscribe(topic, kind) for topic, kind in
                (('pose', PoseStamped), ('imu', Imu), ('motor_speed', JointState))}
    responder = LockstepResponder(probe, _scripted)
    streams = [responder.states, *recorded.values()]
    probe.spin_until(lambda: all(len({ns_from_time(m.header.stamp) for m in s}) >= count for s in streams),
                     STARTUP, f'{count} distinct states on every topic', watch=[node])
    node.stop()

    def distinct(messages):
        seen, out = set(), []
        for msg in messages:
            stamp = ns_from_time(msg.header.stamp)
            if stamp not in seen and stamp < count * PERIOD_NS:
                seen.add(stamp)
                # repr prints every float exactly (and -0.0 apart from 0.0); serialised bytes would
                # not do, as CDR alignment padding is left uninitialised.
                out.append(repr(msg))
        return out

    return [distinct(responder.states)] + [distinct(recorded[t]) for t in sorted(recorded)]


def test_lockstep_runs_are_bit_identical(domain_id, tmp_path):
    """Two runs on the compiled core (the default) give the same bytes; so does a third on the Python core,
    as the kernels do the reference's operations in the same order (built without contraction into FMAs)."""
    from hexa_bench.bringup.probe import RosProbe
    from hexa_bench.bringup.processes import NodeProcess
    runs = []
    for run, core in enumerate(('compiled', 'compiled', 'python')):
        probe = RosProbe(domain_id)
        started = []

        def start(package, executable, started=started, log=tmp_path / f'run{run}.log', core=core, **kwargs):
            kwargs['parameters'] = {**kwargs.get('parameters', {}), 'physics_core': core}
            process = NodeProcess(package, executable, domain_id, log_path=log, **kwargs)
            started.append(process)
            return process

        try:
            runs.append(_lockstep_record(probe, start, 500))
        finally:
            for process in started:
                process.stop()
            probe.close()
    for first, second, python in zip(*runs):
        assert len(first) == len(second) == len(python) == 500
        assert first == second
        assert python == first
    print('three lockstep runs, two compiled and one Python: 500 states of odom, imu, motor_speed and pose, '
          'byte for byte identical')


def test_clock_is_monotonic_and_period_exact_in_lockstep(probe, start_node):
    node = _lockstep(start_node, initial_position=[0.0, 0.0, 1.0])
    clock = probe.subscribe('/clock', Clock)
    responder = LockstepResponder(probe, _hover)
    probe.spin_until(lambda: len(clock) > 600, STARTUP, '600 /clock messages', watch=[node])
    ticks = [ns_from_time(m.clock) for m in clock]
    assert all(b >= a for a, b in zip(ticks, ticks[1:]))
    distinct = sorted(set(ticks))
    assert distinct[0] == 0
    assert set(np.diff(distinct)) == {PERIOD_NS}
    stamps = sorted(set(responder.stamps_ns()))
    assert stamps[0] == 0 and set(np.diff(stamps)) == {PERIOD_NS}


def test_late_subscriber_and_lost_answer_do_not_deadlock(probe, start_node):
    node = _lockstep(start_node, initial_position=[0.0, 0.0, 1.0])
    # Join only once the node has published its first state and is republishing it.
    _latest_diagnostics(probe, node, lambda v: int(v['lockstep_republishes']) > 0)
    publisher = probe.publisher('command/motor_speed', JointState)
    dropped = []

    def answer(odometry):
        stamp = ns_from_time(odometry.header.stamp)
        if stamp == 2 * PERIOD_NS and not dropped:
            dropped.append(stamp)  # this answer is "lost"; the republished state is answered instead
            return
        publisher.publish(command_to_msg(_hover(), stamp))

    states = probe.subscribe('odom', Odometry, callback=answer)
    probe.spin_until(lambda: len({ns_from_time(m.header.stamp) for m in states}) > 50, STARTUP, '50 states',
                     watch=[node])
    stamps = [ns_from_time(m.header.stamp) for m in states]
    distinct = sorted(set(stamps))
    assert distinct[0] == 0 and set(np.diff(distinct)) == {PERIOD_NS}
    assert dropped and stamps.count(2 * PERIOD_NS) >= 2  # the state whose answer was lost came again
    print(f'late join and a dropped answer: {len(stamps)} messages, {len(distinct)} distinct stamps, none missing')


def test_paused_start_holds_time_until_resumed(probe, start_node):
    node = _lockstep(start_node, initial_position=[0.0, 0.0, 1.0], paused=True)
    responder = LockstepResponder(probe, _hover)
    # Held at t = 0: the answered state keeps coming back, and the node says it is paused.
    values = _latest_diagnostics(probe, node, lambda v: v['paused'] == 'True' and int(v['lockstep_republishes']) >= 5
                                 and int(v['commands_accepted']) == 1, timeout=STARTUP)
    assert values['sim_time'] == '0.000000000' and set(responder.stamps_ns()) == {0}
    held = len(responder.states)
    assert probe.set_parameter('hexa_dynamics', 'paused', False).successful
    probe.spin_until(lambda: len(set(responder.stamps_ns())) > 100, STARTUP, '100 states after resuming',
                     watch=[node])
    distinct = sorted(set(responder.stamps_ns()))
    assert distinct[0] == 0 and set(np.diff(distinct)) == {PERIOD_NS}
    print(f'paused start: {held} copies of the t = 0 state while held, then {len(distinct)} distinct states')
    assert probe.set_parameter('hexa_dynamics', 'paused', True).successful
    values = _latest_diagnostics(probe, node, lambda v: v['paused'] == 'True' and float(v['sim_time']) > 0.0)
    stopped_at = values['sim_time']
    republished = int(values['lockstep_republishes'])
    _latest_diagnostics(probe, node, lambda v: int(v['lockstep_republishes']) >= republished + 5)
    assert _latest_diagnostics(probe, node)['sim_time'] == stopped_at


def test_pause_holds_free_running_time_and_resume_goes_on(probe, start_node):
    node = start_node('hexa_dynamics', 'dynamics_node')
    _latest_diagnostics(probe, node, lambda v: float(v['sim_time']) > 0.5, timeout=STARTUP)
    assert probe.set_parameter('hexa_dynamics', 'paused', True).successful
    held = _latest_diagnostics(probe, node, lambda v: v['paused'] == 'True')['sim_time']
    count = len(probe.messages['/diagnostics'])
    probe.spin_until(lambda: len(probe.messages['/diagnostics']) >= count + 3, 10.0, 'three more /diagnostics')
    assert _latest_diagnostics(probe, node)['sim_time'] == held
    assert probe.set_parameter('hexa_dynamics', 'paused', False).successful
    _latest_diagnostics(probe, node, lambda v: float(v['sim_time']) > float(held) + 0.5)


def test_command_timeout_spins_motors_down_and_control_returns(probe, start_node):
    node = start_node('hexa_dynamics', 'dynamics_node', parameters={'command_timeout': 0.3})
    motors = probe.subscribe('motor_speed', JointState)
    # Before the first command nothing flies the vehicle: the failsafe holds, and the status is WARN, not OK.
    first = _latest_diagnostics(probe, node, timeout=STARTUP)
    assert first['failsafe_active'] == 'True' and first['_level'] == '1'  # DiagnosticStatus.WARN
    assert 'waiting for the first command' in first['_message']
    sending = {'on': True}
    publisher = probe.publisher('command/motor_speed', JointState)
    probe.node.create_timer(0.01, lambda: sending['on'] and publisher.publish(command_to_msg([300.0] * 6, 0)))
    probe.spin_until(lambda: motors and min(motors[-1].velocity) > 299.0, STARTUP, 'motors at 300 rad/s',
                     watch=[node])
    sending['on'] = False
    probe.spin_until(lambda: max(motors[-1].velocity) < 1.0, 10.0, 'motors spun down', watch=[node])
    values = _latest_diagnostics(probe, node, lambda v: v['failsafe_active'] == 'True')
    assert int(values['failsafe_events']) >= 1 and 'failsafe' in values['_message']
    sending['on'] = True
    probe.spin_until(lambda: min(motors[-1].velocity) > 299.0, 10.0, 'motors back at 300 rad/s', watch=[node])
    _latest_diagnostics(probe, node, lambda v: v['failsafe_active'] == 'False')


@pytest.mark.parametrize('parameter, value, message', [
    ('mass', -1.0, 'mass'),
    ('inertia', [0.03, -0.04, 0.09], 'inertia'),
    ('publish_rate', 300.0, 'publish_rate'),
    ('thrust_coefficient', -1e-6, 'thrust_coefficient'),
    ('frame_convention', 'nwu', 'frame_convention'),
])
def test_invalid_parameter_at_start_up_exits_non_zero_naming_it(start_node, parameter, value, message):
    node = start_node('hexa_dynamics', 'dynamics_node', parameters={parameter: value})
    code = node.wait(timeout=STARTUP)
    assert code != 0
    assert message in node.output


def _set_parameter(probe, name, value):
    return probe.set_parameter('/hexa_dynamics', name, value)


def _get_parameter(probe, name):
    return probe.get_parameter('/hexa_dynamics', name)


def test_invalid_parameter_at_run_time_is_refused_and_old_value_kept(probe, start_node):
    start_node('hexa_dynamics', 'dynamics_node')
    refused = _set_parameter(probe, 'mass', -2.0)
    assert not refused.successful and 'mass' in refused.reason
    assert _get_parameter(probe, 'mass') == 1.5
    refused = _set_parameter(probe, 'attitude_representation', 'rodrigues')
    assert not refused.successful and 'attitude_representation' in refused.reason
    refused = _set_parameter(probe, 'physics_rate', 500.0)
    assert not refused.successful  # read-only: fixed for the node's lifetime
    for stiff in (1e-12, 1e-4):  # inside the field's range, but faster than the 1 ms step can integrate
        refused = _set_parameter(probe, 'motor_time_constant', stiff)
        assert not refused.successful and 'motor_time_constant' in refused.reason and 'physics step' in refused.reason
    accepted = _set_parameter(probe, 'mass', 1.6)
    assert accepted.successful and _get_parameter(probe, 'mass') == 1.6
    accepted = _set_parameter(probe, 'attitude_representation', 'euler')
    assert accepted.successful and _get_parameter(probe, 'attitude_representation') == 'euler'


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
def test_signal_stops_the_node_within_two_seconds(probe, start_node, sig):
    node = start_node('hexa_dynamics', 'dynamics_node')
    probe.subscribe('odom', Odometry)
    probe.spin_for_messages('odom', 10, STARTUP, watch=[node])
    started = time.monotonic()
    code = node.stop(sig, timeout=2.0)
    elapsed = time.monotonic() - started
    print(f'{signal.Signals(sig).name}: exit code {code} after {elapsed:.2f} s')
    assert code == 0 and elapsed < 2.0


BAD_COMMANDS = {
    'nan': ([], [math.nan] + [HOVER] * 5, 'rejected_non_finite'),
    'inf': ([], [math.inf] * 6, 'rejected_non_finite'),
    'minus_inf': ([], [HOVER] * 5 + [-math.inf], 'rejected_non_finite'),
    'empty': ([], [], 'rejected_wrong_length'),
    'five': ([], [HOVER] * 5, 'rejected_wrong_length'),
    'seven': ([], [HOVER] * 7, 'rejected_wrong_length'),
    'hundred': ([], [HOVER] * 100, 'rejected_wrong_length'),
    'unknown_names': ([f'motor_{i}' for i in range(1, 7)], [HOVER] * 6, 'rejected_unknown_rotor_name'),
    'negative': ([], [-100.0] * 6, 'clamped_speeds'),
    'above_max': ([], [5000.0] * 6, 'clamped_speeds'),
}


@pytest.mark.parametrize('case', sorted(BAD_COMMANDS))
def test_bad_command_is_counted_and_state_stays_finite(probe, start_node, case):
    names, speeds, counter = BAD_COMMANDS[case]
    node = _lockstep(start_node, initial_position=[0.0, 0.0, 5.0])
    good = _hover()
    publisher = probe.publisher('command/motor_speed', JointState)
    motors = probe.subscribe('motor_speed', JointState)

    def answer(odometry):
        stamp = ns_from_time(odometry.header.stamp)
        bad = command_to_msg(speeds, stamp, names)
        publisher.publish(bad)  # first the bad one, with the awaited stamp ...
        if counter != 'clamped_speeds':
            publisher.publish(command_to_msg(good, stamp))  # ... then a good one, which must still count

    states = probe.subscribe('odom', Odometry, callback=answer)
    probe.spin_until(lambda: len({ns_from_time(m.header.stamp) for m in states}) > 100, STARTUP, '100 states',
                     watch=[node])
    values = _latest_diagnostics(probe, node, lambda v: int(v[counter]) > 0)
    assert node.poll() is None
    for msg in states:
        p, q = msg.pose.pose.position, msg.pose.pose.orientation
        assert all(math.isfinite(v) for v in (p.x, p.y, p.z, q.x, q.y, q.z, q.w))
    for msg in motors:
        assert all(0.0 <= w <= VEHICLE.max_rotor_speed for w in msg.velocity)
    print(f'{case}: {counter} = {values[counter]}, node alive, {len(states)} finite states')


def test_stale_and_repeated_stamps_are_rejected_in_lockstep(probe, start_node):
    node = _lockstep(start_node, initial_position=[0.0, 0.0, 5.0])
    publisher = probe.publisher('command/motor_speed', JointState)

    def answer(odometry):
        stamp = ns_from_time(odometry.header.stamp)
        publisher.publish(command_to_msg([HOVER * 2] * 6, stamp - 7 * PERIOD_NS))  # stale
        publisher.publish(command_to_msg([HOVER * 2] * 6, stamp + 3 * PERIOD_NS))  # from the future
        publisher.publish(command_to_msg(_hover(), stamp))
        publisher.publish(command_to_msg([0.0] * 6, stamp))  # repeated: only the first counts

    states = probe.subscribe('odom', Odometry, callback=answer)
    probe.spin_until(lambda: len({ns_from_time(m.header.stamp) for m in states}) > 250, STARTUP, '250 states',
                     watch=[node])
    values = _latest_diagnostics(probe, node, lambda v: int(v['duplicate_answer']) > 100)
    assert int(values['rejected_stale_stamp']) > 100 and int(values['rejected_future_stamp']) > 100
    altitudes = [m.pose.pose.position.z for m in states]
    assert max(abs(z - 5.0) for z in altitudes) < 1e-6  # only the hover answers were applied


def test_command_flood_at_ten_kilohertz(probe, start_node):
    node = start_node('hexa_dynamics', 'dynamics_node', parameters={'initial_position': [0.0, 0.0, 5.0]})
    publisher = probe.publisher('command/motor_speed', JointState)
    states = probe.subscribe('odom', Odometry)
    probe.spin_for_messages('odom', 5, STARTUP, watch=[node])
    message = command_to_msg(_hover(), 0)
    sent = 0
    started = time.monotonic()
    while time.monotonic() - started < 2.0:
        # 10 kHz for 2 s: publish every 100 µs of wall time, spinning to keep up with the node.
        target = int((time.monotonic() - started) * 10_000)
        while sent < target:
            publisher.publish(message)
            sent += 1
        probe.executor.spin_once(timeout_sec=0)
    before = len(states)
    probe.spin_for_messages('odom', before + 50, 10.0, watch=[node])
    values = _latest_diagnostics(probe, node, lambda v: int(v['commands_accepted']) > 1000)
    assert node.poll() is None
    assert all(math.isfinite(m.pose.pose.position.z) for m in states)
    print(f'flood: {sent} commands in 2 s, {values["commands_accepted"]} accepted by the node, still publishing')


def test_a_flood_of_stale_commands_is_counted_and_starves_neither_the_loop_nor_its_diagnostics(
        probe, start_node, domain_id):
    # busy_wait polls the subscription: before FULL_PASS_PERIOD a flood kept its timers waiting
    # and /diagnostics fell from 2 Hz to 0.4-0.6 Hz.
    node = _lockstep(start_node, initial_position=[0.0, 0.0, 5.0], busy_wait=0.002)
    responder = LockstepResponder(probe, _hover)
    diagnostics = probe.subscribe('/diagnostics', DiagnosticArray)
    probe.spin_until(lambda: len(responder.states) > 250, STARTUP, '250 states', watch=[node])
    flood = CommandFlood(domain_id, 'command/motor_speed', _hover(), rate=20_000, seconds=3.0, stamp_ns=1)
    try:
        flood.wait_started()
        first_diagnostics, first_state = len(diagnostics), len(responder.states)
        probe.spin_until(flood.done, 30.0, 'the end of the flood', watch=[node])
        statuses = [m for m in diagnostics[first_diagnostics:] if diagnostic_values(m, 'hexa_dynamics')]
        states_during = len(responder.states) - first_state
        sent = flood.sent()
    finally:
        flood.close()
    settled = time.monotonic()  # what is still in flight lands, then one more /diagnostics counts it
    probe.spin_until(lambda: time.monotonic() - settled > 1.0, 5.0, 'the flood to settle', watch=[node])
    values = _latest_diagnostics(probe, node, lambda v: int(v['rejected_stale_stamp']) > 0)
    rejections = sum(int(values[r.value]) for r in CommandRefusal)
    log = node.output
    print(f'flood: {sent} sent, {values["rejected_stale_stamp"]} counted as stale, {len(statuses)} /diagnostics '
          f'and {states_during} states in its 3 s; {log.count("command rejected")} log lines')
    assert 0 < int(values['rejected_stale_stamp']) <= sent
    assert int(values['commands_received']) == int(values['commands_accepted']) + rejections  # each counted once
    assert len(statuses) >= 5  # a 2 Hz timer: 6 due in 3 s (before the fix, 3-4)
    assert states_during > 0 and node.poll() is None
    assert log.count('command rejected') <= 6 and 'more since the last such line' in log  # ~1 a second, with counts


def test_a_command_with_fifty_thousand_names_is_refused_in_one_short_line(probe, start_node):
    node = start_node('hexa_dynamics', 'dynamics_node')
    publisher = probe.publisher('command/motor_speed', JointState)
    probe.wait_for_subscribers('command/motor_speed')
    message = command_to_msg(_hover(), 0, names=[f'rotor_{k}' for k in range(50_000)])
    sent_at = [-1.0]

    def refused() -> bool:  # a 600 kB message on a best-effort topic: sent again until one arrives
        if time.monotonic() - sent_at[0] > 1.0:
            publisher.publish(message)
            sent_at[0] = time.monotonic()
        return any(int(diagnostic_values(m, 'hexa_dynamics').get('rejected_unknown_rotor_name', 0)) > 0
                   for m in diagnostics)

    diagnostics = probe.subscribe('/diagnostics', DiagnosticArray)
    probe.spin_until(refused, 20.0, 'the refusal counted', watch=[node])
    probe.spin_until(lambda: 'command rejected' in node.output, 10.0, 'the warning', watch=[node])
    line = next(line for line in node.output.splitlines() if 'command rejected' in line)
    print(line)
    assert len(line) < 1_200 and '50000 names' in line and '49992 more' in line


def test_resting_imu_reads_plus_g_up_and_odometry_is_at_rest(probe, start_node):
    node = _lockstep(start_node)
    imu = probe.subscribe('imu', Imu)
    responder = LockstepResponder(probe, lambda _odometry: [0.0] * 6)
    probe.spin_for_messages('imu', 20, STARTUP, watch=[node])
    a = imu[-1].linear_acceleration
    assert (a.x, a.y, a.z) == pytest.approx((0.0, 0.0, VEHICLE.gravity), abs=1e-12)
    assert imu[-1].header.frame_id == 'imu_link'
    assert _position(responder.states[-1]).tolist() == [0.0, 0.0, 0.0]


def test_params_file_sets_the_vehicle(probe, start_node, tmp_path):
    from ament_index_python.packages import get_package_share_directory
    installed = pathlib.Path(get_package_share_directory('hexa_common')) / 'config' / 'firefly.yaml'
    custom = tmp_path / 'heavy.yaml'
    custom.write_text(installed.read_text().replace('mass: 1.5 ', 'mass: 1.8 '))
    start_node('hexa_dynamics', 'dynamics_node', ros_args=['--params-file', str(custom)])
    assert _get_parameter(probe, 'mass') == 1.8
    assert _get_parameter(probe, 'thrust_coefficient') == VEHICLE.thrust_coefficient


def test_euler_representation_flies_the_same_away_from_gimbal_lock(probe, start_node):
    nodes = [
        _lockstep(start_node, initial_position=[0.0, 0.0, 5.0]),
        start_node('hexa_dynamics', 'dynamics_node', ros_args=['-r', '__ns:=/euler'], parameters={
            'lockstep': True, 'attitude_representation': 'euler', 'initial_position': [0.0, 0.0, 5.0],
            'publish_clock': False}),
    ]
    quaternion = LockstepResponder(probe, _scripted)
    euler = LockstepResponder(probe, _scripted, namespace='/euler')
    probe.spin_until(lambda: len(quaternion.states) > 750 and len(euler.states) > 750, STARTUP,
                     '750 states of each', watch=nodes)
    by_stamp = {ns_from_time(m.header.stamp): m for m in quaternion.states}
    worst, compared = 0.0, 0
    for msg in euler.states:
        other = by_stamp.get(ns_from_time(msg.header.stamp))
        if other is not None:
            worst = max(worst, np.abs(_position(msg) - _position(other)).max())
            compared += 1
    moved = np.linalg.norm(_position(quaternion.states[-1]) - [0.0, 0.0, 5.0])
    print(f'euler vs quaternion node: {compared} states, largest position gap {worst:.3e} m, moved {moved:.3f} m')
    assert compared > 700 and moved > 0.05 and worst < 1e-9


def test_a_waiting_world_republishes_at_the_period_it_is_given(probe, start_node):
    """Nobody answers: the awaited state goes out again every lockstep_republish_period s, also after a change."""
    arrivals = []
    probe.subscribe('/clock', Clock, qos=10, callback=lambda _msg: arrivals.append(time.monotonic()))
    node = _lockstep(start_node, lockstep_republish_period=0.05)
    probe.spin_until(lambda: len(arrivals) >= 3, STARTUP, 'the republished clock', watch=[node])
    for period in (0.05, 0.12):
        if period != 0.05:
            assert probe.set_parameter('/hexa_dynamics', 'lockstep_republish_period', period).successful
            arrivals.clear()
            probe.spin_until(lambda: len(arrivals) >= 2, 5.0, 'a republish after the change')  # let it settle
        arrivals.clear()
        probe.spin_until(lambda: len(arrivals) >= 21, 20.0, '20 republish intervals', watch=[node])
        median = float(np.median(np.diff(arrivals)))
        print(f'lockstep_republish_period {period} s: median interval {median:.4f} s over 20')
        assert abs(median - period) < 0.2 * period


@pytest.mark.parametrize('content, words', [
    ('/**:\n  ros__parameters:\n    mass: [1.5\n', 'near line 3'),  # not YAML
    (None, 'Error opening YAML file'),  # no such file
])
def test_a_bad_parameters_file_ends_in_one_line_naming_it(start_node, tmp_path, content, words):
    path = tmp_path / 'vehicle.yaml'
    if content is not None:
        path.write_text(content)
    node = start_node('hexa_dynamics', 'dynamics_node', ros_args=['--params-file', str(path)])
    assert node.wait(timeout=STARTUP) == 1
    lines = [line for line in node.output.splitlines() if line.strip()]
    # rcl logs its own '[ERROR] [rcl]: Failed to parse global arguments' first; the node's line ends it.
    assert 'Traceback' not in node.output and len(lines) <= 2, node.output
    assert lines[-1].startswith('hexa_dynamics: cannot start:') and str(path) in lines[-1] and words in lines[-1]


@pytest.mark.parametrize('entries, words', [
    ('    masss: 2.0\n', "line 4: unknown parameter 'masss'"),  # a typo
    ('    mass: heavy\n', "line 4: parameter 'mass'"),  # the wrong type
    ('    gravity: 500.0\n', "line 4: parameter 'gravity'"),  # out of its range
])
def test_a_wrong_key_in_a_parameters_file_is_named_with_its_file_and_line(start_node, tmp_path, entries, words):
    path = tmp_path / 'vehicle.yaml'
    path.write_text('# a vehicle\n/**:\n  ros__parameters:\n' + entries)
    node = start_node('hexa_dynamics', 'dynamics_node', ros_args=['--params-file', str(path)])
    assert node.wait(timeout=STARTUP) == 1
    lines = [line for line in node.output.splitlines() if line.strip()]
    assert 'Traceback' not in node.output and len(lines) == 1, node.output
    assert f'{path} {words}' in lines[0], lines[0]


def test_a_shared_file_with_other_nodes_keys_is_fine_and_a_stray_p_or_a_misaddressed_key_is_not(
        start_node, probe, tmp_path):
    # One file for the world and the controller: each node meets the other's keys, and takes them silently.
    shared = tmp_path / 'shared.yaml'
    shared.write_text('/**:\n  ros__parameters:\n    mass: 1.6\n    position_kp: 2.0\n    record_clock: false\n'
                      'hexa_controller:\n  ros__parameters:\n    mode: position\n')
    start_node('hexa_dynamics', 'dynamics_node', ros_args=['--params-file', str(shared)])
    assert _get_parameter(probe, 'mass') == 1.6
    stray = start_node('hexa_dynamics', 'dynamics_node', ros_args=['-r', '__ns:=/other', '-p', 'publish_rat:=100.0'])
    assert stray.wait(timeout=STARTUP) == 1
    assert "a -p argument: unknown parameter 'publish_rat'" in stray.output, stray.output
    # A section written for this one node by name may set only what it declares: a controller gain is refused.
    addressed = tmp_path / 'addressed.yaml'
    addressed.write_text('/addressed/hexa_dynamics:\n  ros__parameters:\n    mass: 1.6\n    position_kp: 2.0\n')
    misplaced = start_node('hexa_dynamics', 'dynamics_node', ros_args=['-r', '__ns:=/addressed',
                                                                      '--params-file', str(addressed)])
    assert misplaced.wait(timeout=STARTUP) == 1
    assert (f"{addressed} line 4: parameter 'position_kp' is set for /addressed/hexa_dynamics, which does not "
            'declare it') in misplaced.output, misplaced.output


def test_a_rotor_stopped_at_run_time_spins_down_through_its_lag_and_is_named(probe, start_node):
    node = _lockstep(start_node, initial_position=[0.0, 0.0, 5.0])
    responder = LockstepResponder(probe, _hover)
    speeds = probe.subscribe('motor_speed', JointState)
    probe.spin_until(lambda: len(responder.states) > 50, STARTUP, '50 states', watch=[node])
    failed = [False, False, True, False, False, False]
    assert probe.set_parameter('/hexa_dynamics', 'rotor_failed', failed).successful
    stopped_at = len(speeds)
    probe.spin_until(lambda: speeds[-1].velocity[2] < 1.0, 20.0, 'rotor 3 to spin down', watch=[node])
    after = [m.velocity for m in speeds[stopped_at:]]
    decay = [v[2] for v in after]
    assert all(b <= a for a, b in zip(decay, decay[1:])) and min(v[0] for v in after) > 0.9 * HOVER
    values = _latest_diagnostics(probe, node, lambda v: v['active_faults'] != 'none')
    assert values['active_faults'] == 'rotor 3 stopped'
    refused = probe.set_parameter('/hexa_dynamics', 'rotor_efficiency', [1.0, 1.0, 1.0, 1.0, 1.0, 1.5])
    assert not refused.successful and 'rotor_efficiency' in refused.reason


def test_a_stalled_lockstep_world_warns_after_one_second_naming_who_it_waits_for(probe, start_node):
    """Nobody answers the first state: within a second and a little the log and /diagnostics say so, by name."""
    from diagnostic_msgs.msg import DiagnosticStatus

    received = probe.subscribe('/diagnostics', DiagnosticArray)
    node = _lockstep(start_node, lockstep_recorders=['/nobody_records'])

    def warned():
        return [s for m in received for s in m.status
                if s.name.startswith('hexa_dynamics') and s.level == DiagnosticStatus.WARN and 'stalled' in s.message]

    probe.spin_until(lambda: warned() and 'lockstep: waiting' in node.output, STARTUP, 'the stall warning',
                     watch=[node])
    line = next(line for line in node.output.splitlines() if 'lockstep: waiting' in line)
    waited = float(line.split('lockstep: waiting ')[1].split(' s')[0])
    print(line)
    assert 1.0 <= waited < 1.9 and 'for: / command, /nobody_records recorded' in line  # named, from 1 s on
    assert 'waiting for / command, /nobody_records recorded' in warned()[0].message


def test_a_world_that_models_the_air_publishes_each_vehicles_wind_and_refuses_absurd_wind(probe, start_node):
    """`wind` (ENU, the odometry's frame and stamps) while the world models the air; set at run time like any
    parameter, and an absurd one refused with its reason while the old one stays."""
    from geometry_msgs.msg import Vector3Stamped

    node = _lockstep(start_node, initial_position=[0.0, 0.0, 5.0], wind=True, wind_mean=[3.0, -1.0, 0.5])
    winds = probe.subscribe('wind', Vector3Stamped)
    responder = LockstepResponder(probe, _hover)
    probe.spin_until(lambda: len(winds) > 20, STARTUP, '20 wind messages', watch=[node])
    latest = winds[-1]
    assert (latest.vector.x, latest.vector.y, latest.vector.z) == (3.0, -1.0, 0.5)  # no gusts, no turbulence
    assert latest.header.frame_id == 'odom'
    assert {ns_from_time(m.header.stamp) for m in winds} <= {ns_from_time(m.header.stamp) for m in responder.states}
    refused = probe.set_parameter('/hexa_dynamics', 'wind_mean', [100.0, 0.0, 0.0])
    assert not refused.successful and 'wind_mean' in refused.reason, refused.reason
    assert probe.set_parameter('/hexa_dynamics', 'wind_mean', [0.0, 2.0, 0.0]).successful
    count = len(winds)
    probe.spin_until(lambda: len(winds) > count + 5, STARTUP, 'the new wind', watch=[node])
    assert (winds[-1].vector.x, winds[-1].vector.y) == (0.0, 2.0)
