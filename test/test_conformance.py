"""The lockstep conformance check a user points at their controller: PASS for ours, the first broken rule else."""

import re
import subprocess
import sys

from diagnostic_msgs.msg import DiagnosticArray

from hexa_bench.bringup.graph import share, vehicle_path
from hexa_bench.testing.conformance import Verdict, check_controller, readable_counts
from hexa_common.ros.domains import ros_environment

# A controller that gets the contract wrong: it answers each odometry, but 1 ms ahead of its stamp.
AHEAD = '''
import rclpy
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState
rclpy.init()
node = rclpy.create_node('ahead', namespace='/hexa1')
out = node.create_publisher(JointState, 'command/motor_speed', 10)
def answer(odometry):
    msg = JointState()
    msg.header.stamp = odometry.header.stamp
    msg.header.stamp.nanosec = (msg.header.stamp.nanosec + 1_000_000) % 1_000_000_000
    msg.velocity = [540.0] * 6
    out.publish(msg)
node.create_subscription(Odometry, 'odom', answer, 10)
rclpy.spin(node)
'''
# Another process on the domain sending statuses for the vehicle whose counts are no numbers, 20 a second.
UNREADABLE_STATUSES = '''
import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
rclpy.init()
node = rclpy.create_node('forger')
out = node.create_publisher(DiagnosticArray, '/diagnostics', 10)
def forge():
    values = [KeyValue(key='sim_time', value='soon'), KeyValue(key='command_stamps_accepted', value='many')]
    out.publish(DiagnosticArray(status=[DiagnosticStatus(name='hexa_dynamics: simulation', hardware_id='/hexa1',
                                                          values=values)]))
node.create_timer(0.05, forge)
rclpy.spin(node)
'''
# One that keeps the contract until the end, and never answers the state the world holds at.
SILENT_AT_THE_END = AHEAD.replace("msg.header.stamp.nanosec = (msg.header.stamp.nanosec + 1_000_000) % 1_000_000_000",
                                  "if msg.header.stamp.sec >= 1: return")


def _start_our_controller(start_node) -> None:
    """Our controller_node for /hexa1, as hexa_suite starts it."""
    start_node('hexa_control', 'controller_node', ros_args=[
        '-r', '__ns:=/hexa1', '--params-file', str(vehicle_path('firefly.yaml')),
        '--params-file', str(share('hexa_control', 'config', 'controller.yaml'))],
        parameters={'use_sim_time': True, 'frame_prefix': 'hexa1/'})


def test_our_controller_passes_under_load(domain_id, start_node, tmp_path, busy_cores):
    _start_our_controller(start_node)
    verdict = check_controller('/hexa1', domain_id, seconds=2.0, log_folder=tmp_path)
    print(verdict)
    assert verdict.passed, str(verdict)
    assert '501 states answered in 2 s' in verdict.detail  # t = 0 .. 2 s at 250 Hz, each exactly once


def test_statuses_with_unreadable_counts_are_ignored_and_said(domain_id, start_node, probe, tmp_path):
    _start_our_controller(start_node)
    forger = subprocess.Popen([sys.executable, '-c', UNREADABLE_STATUSES], env=ros_environment(domain_id))
    try:
        # Heard before the check starts: a 1 s check under load once ended before the forger's first status.
        forged = probe.subscribe('/diagnostics', DiagnosticArray, qos=10)
        probe.spin_until(lambda: any(value.value == 'many' for array in forged for status in array.status
                                     for value in status.values), 60.0, "the forger's first status")
        verdict = check_controller('/hexa1', domain_id, seconds=1.0, log_folder=tmp_path)
    finally:
        forger.kill()
        forger.wait()
    print(verdict)
    assert verdict.passed and '251 states answered in 1 s' in verdict.detail, str(verdict)
    assert re.search(r'; [1-9][0-9]* /diagnostics statuses for /hexa1 ignored, their counts unreadable$',
                     verdict.detail), str(verdict)


def test_counts_are_read_only_when_they_are_numbers():
    assert readable_counts({'sim_time': '1.000000000', 'states_published': '251', 'command_stamps_accepted': '251'})
    assert readable_counts({})  # nothing said yet: nothing unreadable
    assert not readable_counts({'command_stamps_accepted': 'many'})
    assert not readable_counts({'sim_time': 'nan'})
    assert not readable_counts({'rejected_wrong_length': '1.5'})


def test_a_domain_that_is_no_domain_is_one_line_and_status_two():
    env = ros_environment(1) | {'ROS_DOMAIN_ID': 'abc'}
    result = subprocess.run([sys.executable, '-m', 'hexa_bench.testing.conformance'], env=env, check=False,
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 2, result
    assert result.stderr == "conformance: ROS_DOMAIN_ID must be a ROS domain id in 0-101 or 215-232, got 'abc'\n"


def _check_one_second_of(controller: str, domain_id: int, tmp_path) -> Verdict:
    """The verdict on the controller in this script, flown for 1 s of sim time."""
    process = subprocess.Popen([sys.executable, '-c', controller], env=ros_environment(domain_id))
    try:
        verdict = check_controller('/hexa1', domain_id, seconds=1.0, stall_after=3.0, log_folder=tmp_path)
    finally:
        process.kill()
        process.wait()
    print(verdict)
    return verdict


def test_a_controller_that_stamps_ahead_stalls_the_world_and_is_told_which_rule(domain_id, tmp_path, busy_cores):
    verdict = _check_one_second_of(AHEAD, domain_id, tmp_path)
    assert verdict.rule == 2 and 'stalled at t = 0.000 s' in verdict.detail, str(verdict)


def test_a_controller_that_leaves_the_last_state_unanswered_is_rule_two(domain_id, tmp_path):
    assert SILENT_AT_THE_END != AHEAD  # the line it replaces is there
    verdict = _check_one_second_of(SILENT_AT_THE_END, domain_id, tmp_path)
    assert verdict.rule == 2 and 'stalled at t = 1.000 s' in verdict.detail, str(verdict)


def test_no_controller_at_all_is_rule_one(domain_id, tmp_path):
    verdict = check_controller('/nobody', domain_id, seconds=1.0, start_timeout=2.0, log_folder=tmp_path)
    assert verdict.rule == 1 and 'no publisher of /nobody/command/motor_speed within 2 s' in str(verdict)


def test_a_world_left_running_on_the_domain_is_named_and_nothing_is_checked(domain_id, start_node, probe, tmp_path):
    # A user's hexa_suite or dynamics node still up on the domain: its /clock and statuses would pass for the check's.
    start_node('hexa_dynamics', 'dynamics_node', parameters={'vehicles': ['/hexa1'], 'lockstep': True})
    probe.spin_until(lambda: probe.node.count_publishers('/clock') > 0, 30.0, 'the left-over world')
    controller = subprocess.Popen([sys.executable, '-c', AHEAD], env=ros_environment(domain_id))
    try:
        result = subprocess.run([sys.executable, '-m', 'hexa_bench.testing.conformance', '--seconds', '1'],
                                env=ros_environment(domain_id), check=False, capture_output=True, text=True,
                                timeout=120)
    finally:
        controller.kill()
        controller.wait()
    print(result)
    assert result.returncode == 2, result
    assert re.fullmatch(r'conformance: another process publishes (/clock|/hexa1/odom)( and /hexa1/odom)? '
                        rf'on ROS_DOMAIN_ID {domain_id} '
                        r'\(a hexa_suite or a dynamics node left running\?\): stop it, or run the check and your '
                        r'controller on a domain of their own\n', result.stderr), result.stderr
    assert result.stdout == ''  # no verdict: nothing was checked
