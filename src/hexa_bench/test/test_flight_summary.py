"""The run summary counts what the bag holds, against the world's counts, and names every shortfall."""

from pathlib import Path

from geometry_msgs.msg import TransformStamped
from nav_msgs.msg import Odometry
from rclpy.serialization import serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Header
from tf2_msgs.msg import TFMessage

from hexa_bench.bringup.flight_report import conditions_line, summary_table
from hexa_bench.bringup.flight_summary import summarise
from hexa_bench.bringup.processes import StopReport
from hexa_bench.bringup.scenario import FlownVehicle, Scenario, TimedSetpoint
from hexa_bench.recording.recorder import BagRecorder
from hexa_common.ros.conversions import time_from_ns

PERIOD_NS = 4_000_000
SCENARIO = Scenario('test', '', 0.04, 'position', (TimedSetpoint(0.0, (0.0, 0.0, 1.0)),), euler_shadow=True)
VEHICLES = (FlownVehicle('/hexa1', (0.0, 0.0, 0.0)), FlownVehicle('/hexa1_euler', (0.0, 0.0, 0.0), False, True))
TYPES = {'odom': (Odometry, 'nav_msgs/msg/Odometry'), 'pose': (Odometry, 'nav_msgs/msg/Odometry'),
         'imu': (Imu, 'sensor_msgs/msg/Imu'), 'motor_speed': (JointState, 'sensor_msgs/msg/JointState'),
         'command/motor_speed': (JointState, 'sensor_msgs/msg/JointState')}


def _bag(folder: Path, missing: dict[str, set[int]]) -> Path:
    """A bag of 11 states (0 to 40 ms) per topic of both vehicles, less the `missing` periods per topic."""
    recorder = BagRecorder(folder / 'bag')
    for k in range(11):
        for vehicle in VEHICLES:
            for name, (kind, type_name) in TYPES.items():
                topic = f'{vehicle.namespace}/{name}'
                if k in missing.get(topic, set()) or (name.startswith('command') and not vehicle.own_commands):
                    continue
                msg = kind()
                msg.header.stamp = time_from_ns(k * PERIOD_NS)
                if name == 'odom':
                    msg.pose.pose.position.z = 1.0
                    msg.pose.pose.orientation.w = 1.0
                recorder.write(topic, 'nav_msgs/msg/Odometry' if name == 'pose' else type_name, serialize_message(msg),
                               k * PERIOD_NS)
                if k == 3:  # a republished copy is one state, not two
                    recorder.write(topic, type_name, serialize_message(msg), k * PERIOD_NS)
        # and the world's one /clock and one /tf a period
        if k not in missing.get('/clock', set()):
            tick = Clock(clock=time_from_ns(k * PERIOD_NS))
            recorder.write('/clock', 'rosgraph_msgs/msg/Clock', serialize_message(tick), k * PERIOD_NS)
        if k not in missing.get('/tf', set()):
            frame = TransformStamped(header=Header(stamp=time_from_ns(k * PERIOD_NS), frame_id='world'))
            recorder.write('/tf', 'tf2_msgs/msg/TFMessage', serialize_message(TFMessage(transforms=[frame])),
                           k * PERIOD_NS)
    recorder.close()
    return folder / 'bag'


def _world(halted: str = '') -> dict[str, dict[str, str]]:
    counts = {'states_published': '11', 'command_stamps_accepted': '11', 'sim_time': '0.040000000',
              'dropped_steps': '0', 'failsafe_events': '0', 'halted_reason': ''}
    return {'/hexa1': counts, '/hexa1_euler': counts | {'halted_reason': halted}}


def test_a_whole_bag_is_counted_once_per_stamp_and_passes(tmp_path):
    summary = summarise(SCENARIO, VEHICLES, _bag(tmp_path, {}), _world(), lockstep=True, strict=False)
    assert summary.problems == [] and summary.warnings == [] and not summary.failed
    hexa1 = summary.vehicles['/hexa1']
    assert hexa1.recorded == {name: 11 for name in TYPES} and hexa1.published == {name: 11 for name in TYPES}
    assert summary.vehicles['/hexa1_euler'].published['command/motor_speed'] is None  # flies /hexa1's commands
    assert hexa1.states == 11 and hexa1.sim_time_s == 0.04 and abs(hexa1.final_position_error_m) < 1e-12
    assert '11/11' in summary_table(summary)


def test_a_lost_state_fails_lockstep_and_warns_free_running_unless_strict(tmp_path):
    bag = _bag(tmp_path, {'/hexa1_euler/imu': {4, 5}})
    line = '/hexa1_euler/imu: the bag holds 9 of the 11 published (2 lost)'
    assert summarise(SCENARIO, VEHICLES, bag, _world(), lockstep=True, strict=False).problems == [line]
    free = summarise(SCENARIO, VEHICLES, bag, _world(), lockstep=False, strict=False)
    assert free.problems == [] and free.warnings == [line] and not free.failed
    assert summarise(SCENARIO, VEHICLES, bag, _world(), lockstep=False, strict=True).problems == [line]
    # The report's conditions count what the bag lacks, over every vehicle and topic.
    assert conditions_line(SCENARIO, free, {'flight': 0.02}) == (
        'Conditions: real-time factor 2.00 (sim s per wall s of flight), 0 dropped physics steps, 2 messages lost '
        'from the bag, 0 failsafes.')


def test_the_worlds_clock_and_tf_are_counted_once_for_the_world(tmp_path):
    """A run under load lost the first 43 /clock messages (its writer matched the bench after the states'):
    the summary names such a loss as it names a state's."""
    bag = _bag(tmp_path, {'/clock': {0, 1, 2}, '/tf': {10}})
    assert summarise(SCENARIO, VEHICLES, bag, _world(), lockstep=True, strict=False).problems == [
        '/clock: the bag holds 8 of the 11 published (3 lost)', '/tf: the bag holds 10 of the 11 published (1 lost)']


def test_a_last_state_left_unanswered_is_a_warning_in_lockstep_only(tmp_path):
    """The suite waits a bounded time at the end for the world to count the answer to its last state; a
    controller that never gives it leaves the counts one short, which is said, not silently agreed with."""
    bag = _bag(tmp_path, {'/hexa1/command/motor_speed': {10}})
    world = _world()
    world['/hexa1'] = world['/hexa1'] | {'command_stamps_accepted': '10'}
    line = '/hexa1: the world counted answers to 10 of its 11 states: its controller did not answer the last in time'
    lockstep = summarise(SCENARIO, VEHICLES, bag, world, lockstep=True, strict=False)
    assert lockstep.warnings == [line] and lockstep.problems == [] and not lockstep.failed
    assert lockstep.vehicles['/hexa1'].recorded['command/motor_speed'] == 10
    free = summarise(SCENARIO, VEHICLES, bag, world, lockstep=False, strict=False)
    assert free.warnings == [] and free.problems == []  # free-running, a command per state is not promised


def test_halts_stops_and_short_runs_are_named(tmp_path):
    bag = _bag(tmp_path, {})
    world = _world(halted='gimbal lock at t = 0.02 s')
    world['/hexa1'] = world['/hexa1'] | {'sim_time': '0.020000000'}
    summary = summarise(SCENARIO, VEHICLES, bag, world, lockstep=True, strict=False,
                        stops=[StopReport('bench', -9), StopReport('hexa1_controller', -6)])
    assert summary.problems == ['/hexa1: the world stopped at 0.020 s of the 0.04 s flight',
                                '/hexa1_euler: model halted: gimbal lock at t = 0.02 s',
                                'bench did not stop cleanly (status -9)',
                                "hexa1_controller did not stop cleanly: it hung and was aborted (its threads' stacks "
                                'are at the end of logs/hexa1_controller.log)']
    site = 'destroy_node (rclpy/node.py:1720) < run (ros/node_main.py:152)'
    named = summarise(SCENARIO, VEHICLES, bag, world, lockstep=True, strict=False,
                      stops=[StopReport('hexa1_controller', -6, site)])
    assert named.problems[-1] == (f"hexa1_controller did not stop cleanly: it hung in {site} and was aborted (its "
                                  "threads' stacks are at the end of logs/hexa1_controller.log)")
    # A node whose own work was done, and whose middleware teardown it cut at its limit: a warning unless strict.
    cut = ("hexa1_controller: its middleware teardown ran past its limit in " + site + ", so it left without it, its "
           "own work done (its threads' stacks are at the end of logs/hexa1_controller.log)")
    for strict in (False, True):
        ran_over = summarise(SCENARIO, VEHICLES, bag, _world(), lockstep=True, strict=strict,
                             stops=[StopReport('bench', 0), StopReport('hexa1_controller', 1, site, True)])
        assert (ran_over.problems, ran_over.warnings) == (([cut], []) if strict else ([], [cut]))
    expected = Scenario(**{**SCENARIO.__dict__, 'expect_euler_halt': True})
    summary = summarise(expected, VEHICLES, bag, _world(halted='gimbal lock'), lockstep=True, strict=False)
    assert summary.problems == []
    assert summary.notes == ['/hexa1_euler: model halted: gimbal lock (expected by the scenario)']


def test_a_world_that_never_reported_is_named_once(tmp_path):
    summary = summarise(SCENARIO, VEHICLES[:1], _bag(tmp_path, {}), {}, lockstep=True, strict=False)
    assert summary.problems == ['/hexa1: the dynamics world never reported its counts']


def test_the_status_line_measures_the_error_as_the_summary_does():
    from hexa_bench.bringup.watch import status_line

    odometry = Odometry()
    odometry.header.stamp = time_from_ns(0)
    odometry.pose.pose.position.x, odometry.pose.pose.position.z = 3.0, 1.5  # 3 m aside, 0.5 m above
    attitude = Scenario('steps', '', 1.0, 'attitude', (TimedSetpoint(0.0, (0.0, 0.0, 1.0)),))
    assert status_line(attitude, VEHICLES[0], odometry, 0.0, 1.0).endswith('altitude error  0.500 m')
    assert status_line(SCENARIO, VEHICLES[0], odometry, 0.0, 1.0).endswith('position error  3.041 m')


def test_flight_png_draws_tracks_of_no_extent(tmp_path):
    """Three vehicles hovering 2 m apart in x have tracks of no y extent: with equal axes that
    made matplotlib's layout singular (a fresh clone's three-vehicle hover, at 258ae31)."""
    from hexa_bench.bringup.flight_figure import plot_flight

    vehicles = [FlownVehicle(f'/hexa{k + 1}', (2.0 * k, 0.0, 0.0)) for k in range(3)]
    recorder = BagRecorder(tmp_path / 'bag')
    for k in range(11):
        for vehicle in vehicles:
            msg = Odometry()
            msg.header.stamp = time_from_ns(k * PERIOD_NS)
            msg.pose.pose.position.x, msg.pose.pose.position.z = vehicle.start[0], 1.0
            msg.pose.pose.position.y = 1e-17 * k  # round-off: a span of no size
            msg.pose.pose.orientation.w = 1.0
            recorder.write(f'{vehicle.namespace}/odom', 'nav_msgs/msg/Odometry', serialize_message(msg), k * PERIOD_NS)
    recorder.close()
    drawn = plot_flight(tmp_path / 'flight.png', SCENARIO, vehicles, tmp_path / 'bag')
    assert drawn == tmp_path / 'flight.png' and drawn.read_bytes()[:4] == b'\x89PNG'
    assert plot_flight(tmp_path / 'none.png', SCENARIO, [FlownVehicle('/hexa9', (0.0, 0.0, 0.0))],
                       tmp_path / 'bag') is None  # no odometry of that vehicle: no figure


def test_a_stamp_written_behind_a_later_one_is_named_not_miscounted(tmp_path):
    """The summary reads the bag once, remembering only each topic's last stamp: a stamp below it cannot
    come from the bench (it writes each topic's states in order), so it is named, never counted twice."""
    recorder = BagRecorder(tmp_path / 'bag')
    for logged, k in enumerate((0, 1, 2, 1, 3)):  # logged in order, the fourth stamped behind the third
        msg = Odometry()
        msg.header.stamp = time_from_ns(k * PERIOD_NS)
        msg.pose.pose.orientation.w = 1.0
        recorder.write('/hexa1/odom', 'nav_msgs/msg/Odometry', serialize_message(msg), logged * PERIOD_NS)
    recorder.close()
    summary = summarise(SCENARIO, VEHICLES[:1], tmp_path / 'bag', _world(), lockstep=True, strict=False)
    assert summary.vehicles['/hexa1'].recorded['odom'] == 4
    assert '/hexa1/odom: 1 messages in the bag are stamped before one written ahead of them' in summary.problems


def test_the_flight_figure_keeps_a_bounded_evenly_spaced_track_and_its_end():
    from hexa_bench.thinning import Thinned

    thinned = Thinned(limit=10)
    for k in range(1000):
        thinned.add((float(k),))
    kept = [point[0] for point in thinned.points]
    steps = {b - a for a, b in zip(kept[:-2], kept[1:-1])}
    assert len(kept) <= 21 and kept[0] == 0.0 and kept[-1] == 999.0 and len(steps) == 1


def test_on_a_trajectory_the_target_is_the_reference_at_each_time_until_a_later_setpoint():
    from hexa_bench.bringup.flight_summary import target_at
    from hexa_bench.bringup.trajectory import ScenarioTrajectory
    from hexa_common.core.trajectory import Trajectory, TrajectoryPoint

    line = Trajectory((TrajectoryPoint(0.0, (0.0, 0.0, 1.0)), TrajectoryPoint(2.0, (2.0, 0.0, 1.0))))
    scenario = Scenario('line', '', 10.0, 'position', (TimedSetpoint(0.0, (0.0, 0.0, 1.0)),
                                                       TimedSetpoint(6.0, (5.0, 5.0, 1.0))),
                        trajectory=ScenarioTrajectory(3.0, line, 'a line'))
    start = (10.0, 0.0, 0.0)
    assert target_at(scenario, start, 2.0) == (10.0, 0.0, 1.0)
    assert target_at(scenario, start, 4.0) == (11.0, 0.0, 1.0)
    assert target_at(scenario, start, 5.5) == (12.0, 0.0, 1.0)  # its end, held
    assert target_at(scenario, start, 6.0) == (15.0, 5.0, 1.0)


def test_a_controller_that_declares_a_rotor_failed_when_none_stopped_fails_the_run(tmp_path):
    """Sensor noise must not make the detector cry wolf; if it ever does, the run says so and fails."""
    summary = summarise(SCENARIO, VEHICLES, _bag(tmp_path, {}), _world(), lockstep=True, strict=False,
                        detections={'/hexa1': 0.02})
    assert summary.failed and summary.problems == [
        '/hexa1: its controller declared a rotor failed at 0.020 s, before any rotor of the scenario stopped']
