"""The lockstep conformance check a user points at their controller: PASS for ours, the first broken rule else."""

import subprocess
import sys

from hexa_bench.bringup.graph import share, vehicle_path
from hexa_bench.testing.conformance import check_controller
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


def test_our_controller_passes_under_load(domain_id, start_node, tmp_path, busy_cores):
    start_node('hexa_control', 'controller_node', ros_args=[
        '-r', '__ns:=/hexa1', '--params-file', str(vehicle_path('firefly.yaml')),
        '--params-file', str(share('hexa_control', 'config', 'controller.yaml'))],
        parameters={'use_sim_time': True, 'frame_prefix': 'hexa1/'})
    verdict = check_controller('/hexa1', domain_id, seconds=2.0, log_folder=tmp_path)
    print(verdict)
    assert verdict.passed, str(verdict)
    assert '501 states answered in 2 s' in verdict.detail  # t = 0 .. 2 s at 250 Hz, each exactly once


def test_a_controller_that_stamps_ahead_stalls_the_world_and_is_told_which_rule(domain_id, tmp_path, busy_cores):
    ahead = subprocess.Popen([sys.executable, '-c', AHEAD], env=ros_environment(domain_id))
    try:
        verdict = check_controller('/hexa1', domain_id, seconds=1.0, stall_after=3.0, log_folder=tmp_path)
    finally:
        ahead.kill()
        ahead.wait()
    print(verdict)
    assert verdict.rule == 2 and 'stalled at t = 0.000 s' in verdict.detail, str(verdict)


def test_no_controller_at_all_is_rule_one(domain_id, tmp_path):
    verdict = check_controller('/nobody', domain_id, seconds=1.0, start_timeout=2.0, log_folder=tmp_path)
    assert verdict.rule == 1 and 'no publisher of /nobody/command/motor_speed within 2 s' in str(verdict)
