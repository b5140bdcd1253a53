#!/usr/bin/env python3
"""Speed and memory of the running dynamics node, against baselines from the same run.

- free-running at 1 kHz physics, 250 Hz publishing: real-time factor from /clock against
  the wall clock, the node's CPU use, and the CPU use of a bare rclpy node with an empty
  1 kHz timer (the floor any Python node pays).
- lockstep with a trivial controller process answering each state: real-time factor, and
  the median rclpy round trip between two processes (command out, odometry back) as the
  transport floor.
- the node's resident memory.
Run it through `bash scripts/benchmark.sh node`; it is not a test.
"""

from __future__ import annotations

import argparse
import os
import signal
import statistics
import subprocess
import sys
import time

from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
from rclpy.executors import SingleThreadedExecutor
from sensor_msgs.msg import JointState

from hexa_bench.bringup.probe import RosProbe
from hexa_bench.bringup.processes import NodeProcess
from hexa_common.core.vehicle import VehicleParameters
from hexa_common.ros.conversions import command_to_msg, ns_from_time
from hexa_common.ros.diagnostics import diagnostic_values
from hexa_common.ros.domains import private_domain, ros_environment
from hexa_common.ros.processes import stop_child

TICKS = os.sysconf('SC_CLK_TCK')
# How the nodes wait, per variant: the executor (HEXA_EXECUTOR) and the busy wait, s.
LOOP_VARIANTS = {
    'single_threaded': ('single_threaded', 0.0),  # before: rclpy's executor
    'lean': ('lean', 0.0),  # LeanExecutor, sleeping at once
    'lean_busy_wait': ('lean', 0.002),  # LeanExecutor polling 2 ms before it sleeps
}
VARIANT_LABELS = {
    'lean_busy_wait': 'LeanExecutor with a 2 ms busy wait (busy_wait 0.002)',
    'lean': 'LeanExecutor without a busy wait',
    'single_threaded': "rclpy's SingleThreadedExecutor (before)",
}


def cpu_seconds(pid: int) -> float:
    with open(f'/proc/{pid}/stat') as stat:
        fields = stat.read().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / TICKS


def resident_mb(pid: int) -> float:
    with open(f'/proc/{pid}/status') as status:
        for line in status:
            if line.startswith('VmRSS:'):
                return int(line.split()[1]) / 1024
    return float('nan')


def anonymous_mb(pid: int) -> float:
    """The process's own (anonymous) memory, MB: its RSS without the pages of files it maps, such as
    shared libraries' code, which the kernel can drop and processes share."""
    with open(f'/proc/{pid}/smaps_rollup') as rollup:
        for line in rollup:
            if line.startswith('Anonymous:'):
                return int(line.split()[1]) / 1024
    return float('nan')


# The trivial controller: as lean as an rclpy node gets, so the figure is the dynamics node's.
RESPONDER = '''
import sys, rclpy
from rclpy.node import Node
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState
rclpy.init()
node = Node('trivial_controller', start_parameter_services=False, enable_rosout=False)
hover = [float(sys.argv[1])] * 6
pub = node.create_publisher(JointState, 'command/motor_speed', 10,
                            event_callbacks=PublisherEventCallbacks(use_default_callbacks=False))
def answer(odom):
    msg = JointState(velocity=hover)
    msg.header.stamp = odom.header.stamp
    pub.publish(msg)
node.create_subscription(Odometry, 'odom', answer, 10,
                         event_callbacks=SubscriptionEventCallbacks(use_default_callbacks=False))
try:
    rclpy.spin(node)
except BaseException:
    pass
'''

IDLE_TIMER = '''
import rclpy
from rclpy.clock import Clock, ClockType
rclpy.init()
node = rclpy.create_node('idle_timer')
node.create_timer(0.001, lambda: None, clock=Clock(clock_type=ClockType.STEADY_TIME))
try:
    rclpy.spin(node)
except BaseException:
    pass
'''

ECHO = '''
import rclpy
from rclpy.node import Node
from sensor_msgs.msg import JointState
from nav_msgs.msg import Odometry
rclpy.init()
node = Node('echo')
pub = node.create_publisher(Odometry, 'echo_odom', 10)
def back(cmd):
    msg = Odometry()
    msg.header.stamp = cmd.header.stamp
    pub.publish(msg)
node.create_subscription(JointState, 'echo_command', back, 10)
try:
    rclpy.spin(node)
except BaseException:
    pass
'''


def python_process(code: str, domain: int, *args: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, '-c', code, *args], env=ros_environment(domain),
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def stop_process(process: subprocess.Popen, grace: float = 5.0) -> None:
    """SIGTERM, and SIGKILL after `grace` s: a plain rclpy script's own signal handler can hang in
    shutdown (it did, once, in a ping-pong echo), and a benchmark must neither wait for ever nor
    leave it running."""
    if stop_child(process, signal.SIGTERM, grace) == -signal.SIGKILL:
        print(f'benchmark: pid {process.pid} ignored SIGTERM for {grace:g} s; killed', file=sys.stderr)


def _sim_seconds(values: dict[str, str]) -> float:
    return float(values.get('sim_time', 0.0))


def latest_dynamics(diagnostics: list) -> dict[str, str]:
    """The newest status of the dynamics node among everything on /diagnostics."""
    for msg in reversed(diagnostics):
        values = diagnostic_values(msg, 'hexa_dynamics')
        if values:
            return values
    return {}


def _watch_sim_time(probe: RosProbe, node: NodeProcess, wall_seconds: float) -> dict[str, object]:
    """Sim time advance against wall time, read from the node's own /diagnostics.

    Reading sim time there (2 Hz) rather than from /clock (250 Hz) keeps the measuring
    process from competing with the node for the two cores.
    """
    diagnostics = probe.subscribe('/diagnostics', DiagnosticArray, qos=10)
    probe.spin_until(lambda: _sim_seconds(latest_dynamics(diagnostics)) > 1.0, 30.0,
                     'a second of sim time', watch=[node])
    count = len(diagnostics)
    probe.spin_until(lambda: len(diagnostics) > count and diagnostic_values(diagnostics[-1], 'hexa_dynamics'), 5.0,
                     'the next /diagnostics', watch=[node])
    wall0, first = time.monotonic(), latest_dynamics(diagnostics)
    cpu0 = cpu_seconds(node.process.pid)
    probe.spin_until(lambda: time.monotonic() - wall0 > wall_seconds, wall_seconds + 5.0, 'the window')
    count = len(diagnostics)
    probe.spin_until(lambda: len(diagnostics) > count and diagnostic_values(diagnostics[-1], 'hexa_dynamics'), 5.0,
                     'the next /diagnostics', watch=[node])
    wall1, last = time.monotonic(), latest_dynamics(diagnostics)
    return {
        'rtf': (_sim_seconds(last) - _sim_seconds(first)) / (wall1 - wall0),
        'cpu': (cpu_seconds(node.process.pid) - cpu0) / (wall1 - wall0),
        'rss_mb': resident_mb(node.process.pid),
        'diagnostics': last,
    }


def measure_free_running(seconds: float) -> dict[str, object]:
    with private_domain() as domain:
        probe = RosProbe(domain)
        node = NodeProcess('hexa_dynamics', 'dynamics_node', domain)
        idle = python_process(IDLE_TIMER, domain)
        try:
            idle0 = cpu_seconds(idle.pid)
            started = time.monotonic()
            result = _watch_sim_time(probe, node, seconds)
            result['idle_cpu'] = (cpu_seconds(idle.pid) - idle0) / (time.monotonic() - started)
            return result
        finally:
            stop_process(idle)
            node.stop()
            probe.close()


def measure_start(core: str) -> float:
    """Wall time from starting a dynamics node on a core to its first state on odom, s."""
    with private_domain() as domain:
        probe = RosProbe(domain)
        states = probe.subscribe('odom', Odometry, qos=10)
        started = time.monotonic()
        node = NodeProcess('hexa_dynamics', 'dynamics_node', domain, parameters={'physics_core': core})
        try:
            probe.spin_until(lambda: bool(states), 30.0, 'the first state', watch=[node])
            return time.monotonic() - started
        finally:
            node.stop()
            probe.close()


def measure_lockstep(seconds: float, variant: str) -> dict[str, object]:
    hover = VehicleParameters().hover_rotor_speed
    executor, busy_wait = LOOP_VARIANTS[variant]
    with private_domain() as domain:
        probe = RosProbe(domain)
        node = NodeProcess('hexa_dynamics', 'dynamics_node', domain,
                           parameters={'lockstep': True, 'busy_wait': busy_wait},
                           environment={'HEXA_EXECUTOR': executor})
        responder = python_process(RESPONDER, domain, repr(hover))
        try:
            return _watch_sim_time(probe, node, seconds)
        finally:
            stop_process(responder)
            node.stop()
            probe.close()


def measure_round_trip(count: int) -> list[float]:
    with private_domain() as domain:
        probe = RosProbe(domain, executor=SingleThreadedExecutor)  # bare rclpy at both ends
        echo = python_process(ECHO, domain)
        try:
            replies = probe.subscribe('echo_odom', Odometry, qos=10)
            publisher = probe.publisher('echo_command', JointState)
            probe.wait_for_subscribers('echo_command')
            probe.spin_until(lambda: publisher.get_subscription_count() > 0 and probe.node.count_publishers(
                'echo_odom') > 0, 30.0, 'the echo node')
            samples = []
            for i in range(count + 20):
                sent = time.perf_counter()
                publisher.publish(command_to_msg([0.0] * 6, i + 1))
                probe.spin_until(lambda n=i + 1: replies and ns_from_time(replies[-1].header.stamp) == n, 5.0,
                                 'an echo')
                if i >= 20:
                    samples.append((time.perf_counter() - sent) * 1e6)
            return samples
        finally:
            stop_process(echo)
            probe.close()


def main() -> int:
    # A SIGTERM (from `timeout`, say) unwinds like an exception, so no child outlives us.
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--seconds', type=float, default=20.0, help='free-running wall-clock window, s')
    parser.add_argument('--lockstep-seconds', type=float, default=6.0, help='each lockstep wall-clock window, s')
    args = parser.parse_args()

    round_trips = measure_round_trip(500)
    # Lockstep speed swings with how the two cores are shared: three runs of each executor,
    # interleaved so both see the same machine, and the median of each.
    runs: dict[str, list] = {name: [] for name in LOOP_VARIANTS}
    for _ in range(3):
        for name, found in runs.items():
            found.append(measure_lockstep(args.lockstep_seconds, name))
    for found in runs.values():
        found.sort(key=lambda r: r['rtf'])
    lockstep_runs = runs['lean_busy_wait']
    lockstep = lockstep_runs[1]
    free = measure_free_running(args.seconds)
    starts = {core: statistics.median(measure_start(core) for _ in range(3)) for core in ('compiled', 'python')}
    rt_q1, rt_median, rt_q3 = statistics.quantiles(round_trips, n=4)
    period_us = 4000.0
    print('Dynamics node benchmark (1 kHz physics, 250 Hz publish)')
    print(f'  rclpy round trip, 2 processes (baseline): median {rt_median:.0f} µs (IQR {rt_q1:.0f}-{rt_q3:.0f})')
    breakdown = lockstep['diagnostics']
    print(f'  lockstep with a trivial controller, dynamics on {VARIANT_LABELS["lean_busy_wait"]}:\n'
          f'    real-time factor {lockstep["rtf"]:.2f}x, median of 3 '
          f'(range {lockstep_runs[0]["rtf"]:.2f}-{lockstep_runs[2]["rtf"]:.2f}; {period_us / lockstep["rtf"]:.0f} µs '
          f'of wall per 4 ms period; node CPU {lockstep["cpu"]:.0%})')
    for name in ('lean', 'single_threaded'):
        other = runs[name]
        print(f'    same run, dynamics node on {VARIANT_LABELS[name]}: {other[1]["rtf"]:.2f}x (range '
              f'{other[0]["rtf"]:.2f}-{other[2]["rtf"]:.2f}; waiting '
              f'{other[1]["diagnostics"]["lockstep_wait_median_us"]} µs per period); the busy wait is '
              f'{lockstep["rtf"] / other[1]["rtf"]:.2f}x that')
    print(f'    per period, medians: physics {breakdown["lockstep_physics_median_us"]} µs, building and publishing '
          f'{breakdown["lockstep_publish_median_us"]} µs, waiting for the controller '
          f'{breakdown["lockstep_wait_median_us"]} µs (round-trip floor {rt_median:.0f} µs)')
    print(f'  free-running: real-time factor {free["rtf"]:.4f}, node CPU {free["cpu"]:.1%} of one core '
          f'(an empty 1 kHz rclpy timer: {free["idle_cpu"]:.1%}); step lateness p99 '
          f'{free["diagnostics"].get("step_lateness_p99_ms", "?")} ms')
    print(f'  resident memory: {free["rss_mb"]:.0f} MB free-running, {lockstep["rss_mb"]:.0f} MB lockstep')
    print(f'  start to the first state (median of 3, discovery included): compiled core {starts["compiled"]:.2f} s, '
          f'Python core {starts["python"]:.2f} s')
    checks = [
        (abs(free['rtf'] - 1.0) <= 0.01, f'free-running real-time factor {free["rtf"]:.4f} within 1 % of 1.0'),
        (free['cpu'] < 0.30, f'free-running CPU {free["cpu"]:.1%} < 30 % of one core'),
        (lockstep['rtf'] >= 5.0, f'lockstep real-time factor {lockstep["rtf"]:.2f}x >= 5x'),
        (starts['compiled'] < 2.0, f'a dynamics node on the compiled core starts in {starts["compiled"]:.2f} s to '
                                   f'its first state (target < 2 s; same run, Python core: {starts["python"]:.2f} s)'),
    ]
    for ok, text in checks:
        print(f'{"PASS" if ok else "FAIL"}: {text}')
    return 0 if all(ok for ok, _ in checks) else 1


if __name__ == '__main__':
    sys.exit(main())
