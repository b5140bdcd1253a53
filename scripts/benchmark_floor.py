#!/usr/bin/env python3
"""The lockstep period of one vehicle against the least any Python node can do here: a raw-byte ping-pong.

The floor: two processes, each one rclpy node on the suite's own `LeanExecutor` with the busy
wait hexa_suite gives a one-vehicle run on this machine (`lockstep_busy_wait`), pass the
suite's own messages back and forth as raw bytes, the way the world and the controller do:
a serialized nav_msgs/Odometry on `odom` with the world's QoS, answered at once by a
serialized sensor_msgs/JointState on `command/motor_speed` carrying its stamp, with the
command's QoS. Nothing is computed or deserialized on either side, so no Python node on this
machine can close one loop faster.

The loop: `hexa_suite waypoints` with one vehicle, as a user runs it (world, controller and
the bench recording every state; `benchmark_scale.fly`). Its period is 4 ms of sim time over
its real-time factor while the world steps (the flight phase's, printed beside it, also pays for
the world's start-up and the end's reports). Both are timed in alternating blocks, so both see the same machine, and
judged by their medians against #31's target: at most 1.5x the floor.

The period's traffic: the same ping-pong, but each round carries what a one-vehicle period puts
on the wire, taken from the block's own flight's bag: every topic the bench recorded once per
period, as raw bytes of the flight's last message (odom first, then pose, imu, motor_speed, /tf,
/clock), the echo answering the odometry with the flight's own command (and taking the rotor
speeds, as hexa_control's controller does), and a third process, the recorder, taking all of
them with the bench's QoS and saying `recorded` with the newest odometry's stamp after each pass,
as the bench does. The ping waits for the command and, as the lockstep world waits for the bench,
for the recorder to hold the round BENCH_LAG rounds back. Still nothing is computed: the loop
against it says how much of the loop is the messages themselves. It has no target; #31's is
against the floor.

The same traffic of 16 vehicles (`for_vehicles`: each vehicle's topics under its own namespace,
/clock and /tf once) bounds #31's 16-vehicle world: no suite that sends it flies faster than 4 ms
over its round trip, whatever it computes. Its world side's CPU, against the world's CPU per
period in `benchmark.sh where`, says how much of the world's work is its own.

Why the two differ, in CPU: the ping side reads its own process's CPU time (every thread) over
its timed round trips, and the echo does the same work mirrored (one take, one publish), so a
round trip of the floor costs about twice that. The loop's CPU per period, every process and
thread of the flight, comes from one more flight read from /proc (`benchmark_where.where`). On
C cores a period cannot be shorter than its CPU over C: that bound, against the floor, says how
much of the gap is work rather than waiting.

    bash scripts/benchmark.sh floor                          # print
    bash scripts/benchmark.sh floor --update BENCHMARKS.md   # and replace its section there
"""

from __future__ import annotations

import argparse
import base64
import importlib
import json
import os
import statistics
import struct
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from benchmark_node import stop_process
from benchmark_scale import fly, head_commit, publish
from benchmark_tracking import cpu_model
from benchmark_where import PERIODS_PER_SIM_SECOND, where

from hexa_bench.bringup.graph import BENCH_LAG, lockstep_busy_wait
from hexa_bench.bringup.scenario import vehicle_namespace
from hexa_bench.folders import run_bag
from hexa_bench.recording.recorder import read_raw
from hexa_common.ros.domains import private_domain, ros_environment

SECTION = '## The lockstep floor (`benchmark.sh floor`)'
SUITE_NODES = 3  # a one-vehicle hexa_suite run: the world, one controller, the bench
MANY = 16  # #31's world of many vehicles, whose period's traffic alone is timed too
TARGET = 1.5  # #31: the one-vehicle lockstep period at most this many times the floor
STAMP = struct.Struct('<iI')  # a Header's stamp right after the 4-byte CDR encapsulation (little-endian)


def bare_traffic() -> list[dict[str, str]]:
    """The floor's traffic, in period_traffic's form: a serialized Odometry and a six-rotor JointState command,
    as the suite's nodes send them, with nothing else."""
    from nav_msgs.msg import Odometry
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState

    from hexa_common.ros.interface import COMMAND, ODOM

    odometry = Odometry()
    odometry.header.frame_id, odometry.child_frame_id = 'world', 'base_link'
    command = JointState(name=[f'rotor_{i + 1}' for i in range(6)], velocity=[500.0] * 6)
    return [{'topic': topic.name, 'type': topic.type_name, 'data': base64.b64encode(serialize_message(m)).decode()}
            for topic, m in ((ODOM, odometry), (COMMAND, command))]


def _node(role: str, busy_wait: float):
    import rclpy
    from rclpy.node import Node

    from hexa_common.ros.lean_executor import LeanExecutor

    rclpy.init()
    node = Node(f'floor_{role}')
    executor = LeanExecutor(busy_wait=busy_wait)
    executor.add_node(node)
    return rclpy, node, executor


def _interface_topic(name: str):
    """The interface's topic that a recorded name is (the longest match: ground_truth/odom, not odom)."""
    from hexa_common.ros.interface import TOPICS

    matches = [t for t in TOPICS if name == t.name or name.endswith('/' + t.name.lstrip('/'))]
    if not matches:
        raise SystemExit(f'benchmark_floor: {name} is no topic of the interface')
    return max(matches, key=lambda t: len(t.name))


def period_traffic(bag: Path) -> list[dict[str, str]]:
    """What a flight's first vehicle, and the world for every vehicle (/clock, /tf), put on the wire once per
    period, from its bag: [{topic, type, data (base64)}], odometry first, the controller's command last; topics
    recorded less often than the odometry (robot_description, /tf_static) left out. Only those topics are read:
    a bag of many vehicles reads as fast as one of one."""
    from hexa_common.ros.interface import COMMAND, ODOM, TOPICS

    first_vehicle = vehicle_namespace(0)
    counts: dict[str, int] = {}
    last: dict[str, bytes] = {}
    for topic, _stamp, data in read_raw(bag, {t.under(first_vehicle) for t in TOPICS}):
        counts[topic] = counts.get(topic, 0) + 1
        last[topic] = data
    first = [t for t in counts if _interface_topic(t) is ODOM]
    if len(first) != 1:
        raise SystemExit(f'benchmark_floor: the bag has not one odometry topic of {first_vehicle}: {counts}')
    every = [topic for topic, count in counts.items() if count >= counts[first[0]]]
    answer = [t for t in every if _interface_topic(t) is COMMAND]
    if len(answer) != 1:
        raise SystemExit(f'benchmark_floor: the bag has not one command a period: {counts}')
    ordered = first + sorted(set(every) - {*first, *answer}) + answer
    return [{'topic': t, 'type': _interface_topic(t).type_name, 'data': base64.b64encode(last[t]).decode()}
            for t in ordered]


def for_vehicles(traffic: list[dict[str, str]], vehicles: int) -> list[dict[str, str]]:
    """One vehicle's period traffic (period_traffic's form) as `vehicles` vehicles put it on the wire: each
    vehicle's topics once per vehicle, under its own namespace, and the world's (/clock, /tf) once. /tf then
    carries one vehicle's transforms, not every vehicle's: its bytes, not its count, are short."""
    own = vehicle_namespace(0) + '/'
    shared = [entry for entry in traffic if not entry['topic'].startswith(own)]
    return [{**entry, 'topic': vehicle_namespace(k) + '/' + entry['topic'][len(own):]}
            for k in range(vehicles) for entry in traffic if entry['topic'].startswith(own)] + shared


def _traffic(path: str) -> list[tuple[str, type, bytearray, object]]:
    """The period's messages from the file period_traffic wrote: (topic, class, bytes, the interface's Topic)."""
    entries = []
    for entry in json.loads(Path(path).read_text()):
        package, _, name = entry['type'].split('/')
        kind = getattr(importlib.import_module(f'{package}.msg'), name)
        entries.append((entry['topic'], kind, bytearray(base64.b64decode(entry['data'])),
                        _interface_topic(entry['topic'])))
    return entries


def _namespace(topic: str) -> str:
    """The vehicle a topic is of: '/hexa2/' of '/hexa2/command/motor_speed', '' of a relative 'odom'."""
    return topic[:-len(_interface_topic(topic).name)]


def echo(busy_wait: float, path: str) -> None:
    """The controllers' side: each vehicle's odometry answered at once with its command, stamped as it; its
    rotor speeds taken too, as hexa_control's controller takes them."""
    from hexa_common.ros.interface import COMMAND, MOTOR_SPEED, ODOM

    traffic = _traffic(path)
    rclpy, node, executor = _node('echo', busy_wait)
    commands = {_namespace(topic): (node.create_publisher(kind, topic, spec.qos), data)
                for topic, kind, data, spec in traffic if spec is COMMAND}
    for topic, kind, _, spec in traffic:
        if spec is ODOM:
            publisher, command = commands[_namespace(topic)]

            def answer(data: bytes, publisher=publisher, command=command) -> None:
                command[4:12] = data[4:12]
                publisher.publish(bytes(command))

            node.create_subscription(kind, topic, answer, spec.qos, raw=True)
        elif spec is MOTOR_SPEED:
            node.create_subscription(kind, topic, lambda _data: None, spec.qos, raw=True)
    _spin_until_stopped(rclpy, executor)


RECORDED_WORD = '/floor_recorder/recorded'


def recorder(busy_wait: float, path: str) -> None:
    """The bench's side: every message of the period taken with the bench's QoS, and `recorded` said after each
    pass that took an odometry, stamped as the newest odometry, as the bench says it."""
    from std_msgs.msg import Header

    from hexa_common.ros.interface import ODOM, RECORD_QOS, RECORDED_QOS

    rclpy, node, executor = _node('recorder', busy_wait)
    said = node.create_publisher(Header, RECORDED_WORD, RECORDED_QOS)
    word, newest = Header(frame_id='/floor_recorder'), [-1, -1]  # the newest stamp, and the one last said

    def take_odometry(data: bytes) -> None:
        newest[0] = max(newest[0], STAMP.unpack_from(data, 4)[1])

    for topic, kind, _, spec in _traffic(path):
        node.create_subscription(kind, topic, take_odometry if spec is ODOM else (lambda _data: None), RECORD_QOS,
                                 raw=True)

    def say_recorded() -> None:
        if newest[0] > newest[1]:
            newest[1] = newest[0]
            word.stamp.nanosec = newest[0]
            said.publish(word)

    _spin_until_stopped(rclpy, executor, say_recorded)


def _spin_until_stopped(rclpy, executor, after_each_pass=lambda: None) -> None:
    try:
        while rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
            after_each_pass()
    except (KeyboardInterrupt, Exception):
        pass


def _time_round_trips(count: int, executor, answered, send) -> None:
    """send(n), then spin until answered(n), count + 50 times; print this process's CPU per timed round trip
    and the timed round trips, µs (the first 50 warm the caches and the discovery up)."""
    samples, cpu_start = [], 0.0
    for n in range(count + 50):
        if n == 50:
            cpu_start = time.process_time()  # this process, every thread: the node's and Fast DDS's
        sent = time.perf_counter()
        send(n)
        while not answered(n):
            executor.spin_once(timeout_sec=1.0)
            if time.perf_counter() - sent > 5.0:
                raise SystemExit(f'benchmark_floor: no answer to ping {n} in 5 s')
        if n >= 50:
            samples.append((time.perf_counter() - sent) * 1e6)
    cpu_us = (time.process_time() - cpu_start) / count * 1e6
    print(f'{cpu_us:.2f}', ' '.join(f'{s:.1f}' for s in samples), flush=True)


def ping(busy_wait: float, count: int, path: str, recorders: int) -> None:
    """The world's side: the traffic's messages, each vehicle's odometry (stamped n) first; wait for every
    vehicle's command n, and for the recorder to have said it holds round n - BENCH_LAG, as the lockstep world
    waits for the bench; print the round trips (`_time_round_trips`)."""
    from std_msgs.msg import Header

    from hexa_common.ros.interface import COMMAND, ODOM, RECORDED_QOS

    traffic = _traffic(path)
    rclpy, node, executor = _node('ping', busy_wait)
    sent = [(node.create_publisher(kind, topic, spec.qos), data if spec is ODOM else bytes(data), spec is ODOM)
            for topic, kind, data, spec in traffic if spec is not COMMAND]
    stamps = {topic: -1 for topic, _, _, spec in traffic if spec is COMMAND}

    def take(data: bytes, topic: str) -> None:
        stamps[topic] = STAMP.unpack_from(data, 4)[1]

    subscriptions = [node.create_subscription(kind, topic, lambda data, topic=topic: take(data, topic),
                                              spec.reader_qos, raw=True)
                     for topic, kind, _, spec in traffic if spec is COMMAND]
    recorded = [-1 if recorders else count + 50]

    def take_recorded(word: Header) -> None:
        recorded[0] = max(recorded[0], word.stamp.nanosec)

    if recorders:
        subscriptions.append(node.create_subscription(Header, RECORDED_WORD, take_recorded, RECORDED_QOS))
    deadline = time.monotonic() + 30.0
    while (any(publisher.get_subscription_count() < 1 + recorders for publisher, _, odometry in sent if odometry)
           or any(subscription.get_publisher_count() == 0 for subscription in subscriptions)):
        if time.monotonic() > deadline:
            raise SystemExit('benchmark_floor: the echo (and recorder) never matched')
        executor.spin_once(timeout_sec=0.05)

    def send(n: int) -> None:
        for publisher, data, odometry in sent:
            if odometry:
                STAMP.pack_into(data, 4, 0, n)
            publisher.publish(bytes(data) if odometry else data)

    _time_round_trips(count, executor,
                      lambda n: recorded[0] >= n - BENCH_LAG and all(stamp == n for stamp in stamps.values()), send)
    rclpy.shutdown()


def floor(busy_wait: float, count: int, traffic: Path, recorder: bool) -> tuple[float, float]:
    """The median round trip of a raw ping-pong of the `traffic` file's messages, with a recorder of them all
    beside it or not, and the ping process's CPU per round trip, µs."""
    script = [sys.executable, __file__, '--busy-wait', str(busy_wait), '--traffic', str(traffic)]
    with private_domain() as domain:
        environment = ros_environment(domain)
        responders = [subprocess.Popen([*script, '--role', side], env=environment, stdout=subprocess.DEVNULL,
                                       stderr=subprocess.DEVNULL) for side in ['echo', *['recorder'] * recorder]]
        try:
            result = subprocess.run([*script, '--role', 'ping', '--count', str(count), '--recorders',
                                     str(int(recorder))], env=environment, capture_output=True, text=True,
                                    timeout=120, check=False)
        finally:
            for responder in responders:
                stop_process(responder)
    if result.returncode != 0:
        raise SystemExit(result.stderr.strip() or 'benchmark_floor: the ping failed')
    cpu_us, *round_trips = (float(s) for s in result.stdout.split())
    return statistics.median(round_trips), cpu_us


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--update', type=Path, help="replace this benchmark's section in a Markdown file")
    parser.add_argument('--blocks', type=int, default=3, help='alternating blocks of floor and flight (default 3)')
    parser.add_argument('--count', type=int, default=2000, help='round trips per floor block')
    parser.add_argument('--role', choices=('echo', 'recorder', 'ping'), help=argparse.SUPPRESS)
    parser.add_argument('--busy-wait', type=float, default=None, help=argparse.SUPPRESS)
    parser.add_argument('--traffic', help=argparse.SUPPRESS)
    parser.add_argument('--recorders', type=int, default=0, help=argparse.SUPPRESS)
    args = parser.parse_args()
    roles = {'echo': lambda: echo(args.busy_wait, args.traffic),
             'recorder': lambda: recorder(args.busy_wait, args.traffic),
             'ping': lambda: ping(args.busy_wait, args.count, args.traffic, args.recorders)}
    if args.role:
        roles[args.role]()
        return 0
    busy_wait = lockstep_busy_wait(True, SUITE_NODES)
    floors, floor_cpus, periods, rtfs, flight_rtfs, traffic_floors = [], [], [], [], [], []
    many_floors, many_cpus = [], []
    with tempfile.TemporaryDirectory() as folder:
        bare = Path(folder) / 'bare.json'
        bare.write_text(json.dumps(bare_traffic()))
        for block in range(args.blocks):
            round_trip, ping_cpu = floor(busy_wait, args.count, bare, recorder=False)
            floors.append(round_trip)
            floor_cpus.append(2.0 * ping_cpu)
            run = fly(1, Path(folder) / f'block{block}')
            if run['exit'] != 0 or run['problems']:
                raise SystemExit(f'benchmark_floor: the flight failed (exit {run["exit"]}): {run["problems"]}\n'
                                 f'{run["log_tail"]}')
            rtfs.append(run['rtf'])
            flight_rtfs.append(run['rtf_flight'])
            periods.append(4000.0 / run['rtf'])
            traffic = Path(folder) / f'traffic{block}.json'
            traffic.write_text(json.dumps(period_traffic(run_bag(Path(folder) / f'block{block}' / 'n1'))))
            traffic_floors.append(floor(busy_wait, args.count, traffic, recorder=True)[0])
            many = Path(folder) / f'traffic{block}_{MANY}.json'
            many.write_text(json.dumps(for_vehicles(json.loads(traffic.read_text()), MANY)))
            round_trip, ping_cpu = floor(busy_wait, args.count, many, recorder=True)
            many_floors.append(round_trip)
            many_cpus.append(ping_cpu)
            print(f'block {block + 1}: floor {floors[-1]:.0f} µs, one vehicle {periods[-1]:.0f} µs per period, '
                  f'its traffic alone {traffic_floors[-1]:.0f} µs, {MANY} vehicles\' {many_floors[-1]:.0f} µs',
                  file=sys.stderr, flush=True)
        topics = [entry['topic'] for entry in json.loads(traffic.read_text())]
        loop_cpu = where(1, Path(folder) / 'cpu', 8.0)
    floor_us, period_us = statistics.median(floors), statistics.median(periods)
    traffic_us = statistics.median(traffic_floors)
    many_us, many_cpu_us = statistics.median(many_floors), statistics.median(many_cpus)
    ratio = period_us / floor_us
    commit = head_commit()
    cores = os.cpu_count() or 1
    floor_cpu_us = statistics.median(floor_cpus)
    by_role: dict[str, float] = {}
    for (role, _), ms in loop_cpu['ms'].items():
        by_role[role] = by_role.get(role, 0.0) + 1000.0 * ms / PERIODS_PER_SIM_SECOND
    loop_cpu_us = sum(by_role.values())
    bound_us = loop_cpu_us / cores
    lines = [
        f'Written by `bash scripts/benchmark.sh floor` at {commit} on {time.strftime("%Y-%m-%d")}, '
        f'{cpu_model()}, {os.cpu_count()} CPUs; {args.blocks} alternating blocks.',
        f'The floor: a raw-byte ping-pong of the suite\'s Odometry and JointState between two processes on '
        f'LeanExecutor, busy_wait {busy_wait:g} s (what hexa_suite gives {SUITE_NODES} nodes on '
        f'{os.cpu_count()} cores), {args.count} round trips a block:',
        f'  median {floor_us:.0f} µs (block medians {", ".join(f"{f:.0f}" for f in floors)})',
        'The loop: hexa_suite waypoints, one vehicle, lockstep, the bench recording every state:',
        f'  {period_us:.0f} µs per 4 ms period, real-time factor {statistics.median(rtfs):.2f}x while the world '
        f'steps (block periods {", ".join(f"{p:.0f}" for p in periods)} µs; the whole flight phase, start-up and '
        f'end included: {statistics.median(flight_rtfs):.2f}x)',
        'CPU, every process and thread:',
        f'  the floor {floor_cpu_us:.0f} µs a round trip (the ping process {floor_cpu_us / 2:.0f}, the echo the '
        'same work mirrored)',
        f'  the loop {loop_cpu_us:.0f} µs a period ('
        + ', '.join(f'{role} {us:.0f}' for role, us in sorted(by_role.items(), key=lambda item: -item[1]))
        + f'; one more flight, real-time factor {loop_cpu["rtf"]:.2f}x), {loop_cpu_us / floor_cpu_us:.1f}x the '
        'floor\'s work',
        f'  so on {cores} cores no period of this loop is shorter than {bound_us:.0f} µs, {bound_us / floor_us:.1f}x '
        'the floor\'s round trip' + (f': the loop\'s work alone is more than {TARGET:g} floors, waiting aside'
                                     if bound_us > TARGET * floor_us else ''),
        f'The period\'s traffic alone: {len(topics) - 1} messages out ({", ".join(topics[:-1])}), the command back, '
        f'a recorder taking them all and saying `recorded`, nothing computed; {args.count} round trips a block:',
        f'  median {traffic_us:.0f} µs, {traffic_us / floor_us:.1f}x the floor (block medians '
        f'{", ".join(f"{f:.0f}" for f in traffic_floors)}); the loop is {period_us / traffic_us:.2f}x it',
        f'The traffic of {MANY} vehicles\' period alone: each vehicle\'s messages under its own namespace, /clock and '
        f'/tf once, the echo answering every odometry with its command and taking the rotor speeds as a controller '
        f'does, the recorder taking all, nothing computed:',
        f'  median {many_us:.0f} µs (block medians {", ".join(f"{f:.0f}" for f in many_floors)}), so nothing that '
        f'sends it can fly {MANY} vehicles faster than {4000.0 / many_us:.2f}x real time here; its world side '
        f'(the ping process, every thread) uses {many_cpu_us:.0f} µs of CPU a round trip, '
        f'{many_cpu_us / MANY:.0f} µs per vehicle (the world\'s own, per period: `benchmark.sh where`)',
        f'{"PASS" if ratio <= TARGET else "FAIL"}: the one-vehicle lockstep period is {ratio:.2f}x the floor '
        f'({period_us:.0f} vs {floor_us:.0f} µs; target <= {TARGET:g}x)',
    ]
    return publish(lines, SECTION, args.update)


if __name__ == '__main__':
    sys.exit(main())
