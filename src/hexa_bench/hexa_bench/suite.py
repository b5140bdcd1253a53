"""Start the whole suite as processes, fly a scenario, stop everything: the suite's launcher.

ROS launch is not available here, so this is the front door. It starts the executables
`ros2 run` would: one `bench_node` recording every vehicle, one `controller_node` per
vehicle (`/hexa1`, ...), and one `dynamics_node` world that simulates every vehicle on one
clock, plus, when the scenario asks, an Euler-model shadow of vehicle 1 in the same world
(`/hexa1_euler`, flying /hexa1's commands). Every process gets its own process group; all
are stopped together at the end, on SIGINT or SIGTERM, and when any node dies.

The start is deterministic in lockstep: the controllers come up first and queue the whole
timed setpoint list (setpoints take effect at their stamps); the world then waits at t = 0,
and at every state after, for every controller's answer and for the bench's word that it
holds the state, and stops at the scenario's duration. Free-running, the world starts
paused and goes once the bench hears every vehicle.
"""

from __future__ import annotations

import contextlib
import math
import os
import shutil
import signal
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import yaml
from ament_index_python.packages import get_package_share_directory
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from scipy.spatial.transform import Rotation

from hexa_bench.bench_node import STATE_TOPICS, topic_in
from hexa_bench.flight_summary import COMMAND_TOPIC, FlownVehicle, target_at
from hexa_bench.harness import NodeProcess, RosProbe, private_domain, recorded_counts, status_values
from hexa_bench.scenario import Scenario, TimedSetpoint
from hexa_dynamics.conversions import ns_from_time, time_from_ns

SPACING = 2.0  # m between the start positions of neighbouring vehicles (ENU x)
SETPOINT_QOS_DEPTH = 10_000
LOCKSTEP_BUSY_WAIT = 0.002  # s a lockstep node polls for its next message before it sleeps
WORLD = '/hexa_dynamics'  # the world node of the dynamics process
BENCH = '/hexa_bench'


def share(package: str, *parts: str) -> Path:
    return Path(get_package_share_directory(package)).joinpath(*parts)


def startup_timeout(vehicles: int) -> float:
    """Wall time, s, for the graph of a run with this many vehicles to connect."""
    return 30.0 + 5.0 * vehicles


class Suite:
    """The processes and the probe of one run; a context manager that always tears down."""

    def __init__(self, scenario: Scenario, domain_id: int, output: Path, *, vehicles: int = 1,
                 lockstep: bool = True, follow_every_vehicle: bool = False) -> None:
        self.scenario, self.domain_id, self.output, self.lockstep = scenario, domain_id, output, lockstep
        self.flown = [FlownVehicle(f'/hexa{k + 1}', (SPACING * k, 0.0, 0.0)) for k in range(vehicles)]
        if scenario.euler_shadow:
            first = self.flown[0]
            self.flown.append(FlownVehicle(f'{first.namespace}_euler', first.start, own_commands=False, shadow=True))
        self.controlled = [v for v in self.flown if v.own_commands]
        self.timeout = startup_timeout(len(self.flown))
        self.processes: list[NodeProcess] = []
        self.busy_wait = 0.0  # s each lockstep node polls before it sleeps; chosen in start()
        self.probe: RosProbe | None = None
        self.logs = output / 'logs'
        # Newest odometry per vehicle (every vehicle, or only the first, which the status line shows)
        self.latest: dict[str, Odometry | None] = {
            v.namespace: None for v in (self.flown if follow_every_vehicle else self.flown[:1])}
        self.world_counts: dict[str, dict[str, str]] = {}  # per vehicle, its newest /diagnostics values
        self._world_status: dict[str, str] = {}
        self._clock_ns = -1
        self._bench_counts: dict[str, int] = {}  # messages the bench holds, by topic, as it last said
        self._queued_setpoints: dict[str, int] = {}  # per controller, as it last said

    def __enter__(self) -> Suite:
        self.logs.mkdir(parents=True, exist_ok=True)
        self.probe = RosProbe(self.domain_id, 'hexa_suite')
        return self

    def __exit__(self, *_exc: object) -> None:
        self.stop()

    # -- processes ------------------------------------------------------------------------

    def _start(self, package: str, executable: str, label: str, ros_args: list[str],
               sections: dict[str, dict[str, Any]]) -> NodeProcess:
        # Each process's own parameters go to a file of its own, after the shared files, so a
        # run's configuration can be read, and replayed with `ros2 run ... --params-file`.
        own = self.logs / f'{label}.params.yaml'
        own.write_text(yaml.safe_dump({name: {'ros__parameters': values} for name, values in sections.items()},
                                      sort_keys=False))
        process = NodeProcess(package, executable, self.domain_id, ros_args=[*ros_args, '--params-file', str(own)],
                              log_path=self.logs / f'{label}.log')
        process.name = label
        self.processes.append(process)
        return process

    def start(self) -> None:
        """Bring the graph up, queue the setpoints, then start the world."""
        vehicle_file = str(share('hexa_dynamics', 'config', 'firefly.yaml'))
        gains_file = str(share('hexa_control', 'config', 'controller.yaml'))
        probe = self.probe
        assert probe is not None
        # Polling pays only while every node has a core to itself; with more nodes than cores a
        # poller takes the CPU its peer needs to answer, and the demo flies slower with it.
        nodes = 2 + len(self.controlled)  # the bench, the controllers, the world
        self.busy_wait = LOCKSTEP_BUSY_WAIT if self.lockstep and nodes <= (os.cpu_count() or 1) else 0.0
        probe.subscribe('/diagnostics', DiagnosticArray, qos=1000, callback=self._on_diagnostics)
        probe.subscribe('/clock', Clock, qos=10, callback=self._on_clock)
        for namespace in self.latest:
            probe.subscribe(topic_in(namespace, 'odom'), Odometry, qos=10,
                            callback=lambda msg, ns=namespace: self.latest.__setitem__(ns, msg))
        self._start('hexa_bench', 'bench_node', 'bench', [], {'/**': {
            'output_dir': str(self.output / 'recording'), 'vehicles': [v.namespace for v in self.flown],
            'use_sim_time': self.lockstep}})
        for vehicle in self.controlled:
            name = vehicle.namespace.strip('/')
            self._start('hexa_control', 'controller_node', f'{name}_controller', [
                '-r', f'__ns:={vehicle.namespace}', '--params-file', vehicle_file, '--params-file', gains_file,
            ], {'/**': {'mode': self.scenario.mode, 'use_sim_time': self.lockstep, 'frame_prefix': f'{name}/',
                        'busy_wait': self.busy_wait}})
        publishers = [probe.publisher(f'{v.namespace}/setpoint', PoseStamped, SETPOINT_QOS_DEPTH)
                      for v in self.controlled]
        probe.spin_until(lambda: all(p.get_subscription_count() > 0 for p in publishers), self.timeout,
                         'every controller to subscribe to its setpoints', watch=self.processes)
        total = self._queue_setpoints(publishers)
        probe.spin_until(lambda: sum(self._queued_setpoints.values()) >= total, self.timeout,
                         f'every controller to queue its setpoints ({total} in all)', watch=self.processes)
        self._start_world(vehicle_file)
        if not self.lockstep:
            # Free-running time does not wait for anyone: let the bench hear every vehicle first.
            topics = [topic_in(v.namespace, name) for v in self.flown for name in STATE_TOPICS]
            probe.spin_until(lambda: all(self._bench_counts.get(t, 0) > 0 for t in topics),
                             self.timeout, 'the bench to hear every vehicle at t = 0', watch=self.processes)
            result = probe.set_parameter(WORLD, 'paused', False)
            if not result.successful:
                raise RuntimeError(f'{WORLD} refused to resume: {result.reason}')

    def _start_world(self, vehicle_file: str) -> None:
        world = {'vehicles': [v.namespace for v in self.flown], 'lockstep': self.lockstep,
                 'paused': not self.lockstep, 'end_time': self.scenario.duration,
                 'lockstep_busy_wait': self.busy_wait}
        if self.lockstep:
            world['lockstep_recorders'] = [BENCH]
        sections: dict[str, dict[str, Any]] = {WORLD: world}
        for vehicle in self.flown:
            setup = {'initial_position': list(vehicle.start), 'frame_prefix': f'{vehicle.namespace.strip("/")}/'}
            if vehicle.shadow:
                setup |= {'attitude_representation': 'euler', 'command_source': self.flown[0].namespace}
            sections[f'{vehicle.namespace}/hexa_dynamics'] = setup
        self._start('hexa_dynamics', 'dynamics_node', 'dynamics', ['--params-file', vehicle_file], sections)

    def _queue_setpoints(self, publishers: list) -> int:
        count = 0
        for vehicle, publisher in zip(self.controlled, publishers):
            for setpoint in self.scenario.setpoints:
                publisher.publish(self._pose(vehicle, setpoint))
                count += 1
                if count % 200 == 0:
                    self.probe.executor.spin_once(timeout_sec=0)  # let the writer drain
        return count

    def _pose(self, vehicle: FlownVehicle, setpoint: TimedSetpoint) -> PoseStamped:
        msg = PoseStamped()
        msg.header.frame_id = f'{vehicle.namespace.strip("/")}/odom'
        msg.header.stamp = time_from_ns(round(setpoint.t * 1e9))
        x, y, z = (s + o for s, o in zip(vehicle.start, setpoint.position))
        msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = x, y, z
        if setpoint.attitude is not None:
            roll, pitch, yaw = setpoint.attitude
            rotation = Rotation.from_euler('ZYX', [yaw, pitch, roll])
        else:
            rotation = Rotation.from_euler('z', setpoint.yaw)
        q = rotation.as_quat()
        msg.pose.orientation.x, msg.pose.orientation.y, msg.pose.orientation.z, msg.pose.orientation.w = q
        return msg

    # -- listening ------------------------------------------------------------------------

    def _on_clock(self, msg: Clock) -> None:
        self._clock_ns = max(self._clock_ns, ns_from_time(msg.clock))

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        """Keep the newest word of the world, its vehicles, the controllers and the bench."""
        for status in msg.status:
            values = status_values(status)
            if status.name == 'hexa_dynamics: simulation':
                self.world_counts[status.hardware_id] = values
            elif status.name == 'hexa_dynamics: world':
                self._world_status = values
            elif 'hexa_controller' in status.name:
                self._queued_setpoints[status.hardware_id] = int(values.get('queued_setpoints', 0))
            elif 'hexa_bench' in status.name:
                self._bench_counts = recorded_counts(values)

    def sim_time(self) -> float:
        """The world's newest sim time, s (from /clock)."""
        return max(self._clock_ns, 0) * 1e-9

    def latest_odometry(self, vehicle: int = 1) -> Odometry | None:
        """The newest odometry of vehicle k (1-based), or None before the first."""
        return self.latest.get(self.flown[vehicle - 1].namespace)

    def publish_setpoint(self, position: tuple[float, float, float], yaw: float = 0.0, vehicle: int = 1,
                         attitude: tuple[float, float, float] | None = None) -> None:
        """A setpoint now (ENU, relative to the vehicle's start; attitude as roll, pitch, yaw in rad)."""
        assert self.probe is not None
        target = self.controlled[vehicle - 1]
        setpoint = TimedSetpoint(0.0, tuple(position), yaw, attitude)  # stamp 0: at the next odometry
        self.probe.publisher(f'{target.namespace}/setpoint', PoseStamped, SETPOINT_QOS_DEPTH).publish(
            self._pose(target, setpoint))

    def wait_sim_time(self, seconds: float, timeout: float | None = None) -> float:
        """Spin until `seconds` more of sim time have passed; returns the sim time reached."""
        assert self.probe is not None
        target = self.sim_time() + seconds
        self.probe.spin_until(lambda: self.sim_time() >= target - 1e-9, timeout or self.timeout + 50.0 * seconds,
                              f'sim time {target:.3f} s', watch=self.processes)
        return self.sim_time()

    # -- the flight -----------------------------------------------------------------------

    def _world_done(self) -> bool:
        """The world has stopped at the duration and has said so, with every vehicle's counts."""
        end = self.scenario.duration - 1e-9
        return (self._world_status.get('finished') == 'True'
                and all(float(self.world_counts.get(v.namespace, {}).get('sim_time', -1.0)) >= end
                        for v in self.flown))

    def run(self, progress: bool = True) -> None:
        """Spin until the world has flown the scenario and the bench holds what it will get of it."""
        assert self.probe is not None
        last = [time.monotonic(), 0.0]  # wall, sim time at the last status line
        duration = self.scenario.duration

        def done() -> bool:
            now = time.monotonic()
            if progress and now - last[0] > 0.5:
                sim = self.sim_time()
                self._status_line((sim - last[1]) / (now - last[0]))
                last[:] = [now, sim]
            return self._world_done()

        self.probe.spin_until(done, self.timeout + 50.0 * duration, f'the world to fly {duration:g} s of sim time',
                              watch=self.processes)
        if progress:
            print(file=sys.stderr)
        self._wait_for_the_bench()

    def _expected(self) -> dict[str, int]:
        expected = {}
        for vehicle in self.flown:
            counts = self.world_counts[vehicle.namespace]
            for name in STATE_TOPICS:
                expected[topic_in(vehicle.namespace, name)] = int(counts.get('states_published', 0))
            if vehicle.own_commands:
                expected[topic_in(vehicle.namespace, COMMAND_TOPIC)] = int(counts.get('command_stamps_accepted', 0))
        return expected

    def _wait_for_the_bench(self) -> None:
        """Until the bench holds every message the world counted, or (losing some) has stopped growing."""
        expected = self._expected()
        last = {'counts': None, 'since': time.monotonic()}

        def settled() -> bool:
            counts = self._bench_counts
            if all(counts.get(topic, 0) >= n for topic, n in expected.items()):
                return True
            if counts != last['counts']:
                last.update(counts=counts, since=time.monotonic())
            return time.monotonic() - last['since'] > 1.5  # three bench reports without a change

        self.probe.spin_until(settled, self.timeout, 'the bench to record the end of the flight',
                              watch=self.processes)

    def _status_line(self, real_time_factor: float) -> None:
        """Sim time, real-time factor over the last half second, position and setpoint error."""
        vehicle = self.flown[0]
        odometry = self.latest.get(vehicle.namespace)
        if odometry is None:
            return
        p = odometry.pose.pose.position
        t = ns_from_time(odometry.header.stamp) * 1e-9
        error = math.dist((p.x, p.y, p.z), target_at(self.scenario, vehicle.start, t))
        line = (f'\rt = {self.sim_time():6.2f} s  RTF {real_time_factor:5.2f}x  {vehicle.namespace}: '
                f'({p.x:6.2f}, {p.y:6.2f}, {p.z:6.2f}) m  position error {error:6.3f} m')
        print(line, end='', file=sys.stderr, flush=True)

    def stop(self) -> list[tuple[str, int]]:
        """Stop every process at once (SIGINT, then SIGKILL of any group that hangs); their exit codes."""
        for process in self.processes:
            process.signal(signal.SIGINT)
        started = time.monotonic()
        codes = []
        for process in self.processes:
            # The bench closes the bag and writes its pose and divergence files: it may take longer.
            allowed = (20.0 + len(self.flown)) if process.name == 'bench' else 10.0
            codes.append((process.name, process.reap(allowed - (time.monotonic() - started))))
        self.processes.clear()
        if self.probe is not None:
            self.probe.close()
            self.probe = None
        return codes


@contextlib.contextmanager
def running_suite(vehicles: int = 1, mode: str = 'position', output: Path | None = None,
                  euler_shadow: bool = False, keep: bool = False) -> Iterator[Suite]:
    """The suite in lockstep on a private ROS domain, for a user's own tests; always torn down.

        with running_suite() as suite:
            suite.publish_setpoint((0.0, 0.0, 1.0))
            suite.wait_sim_time(5.0)
            assert abs(suite.latest_odometry().pose.pose.position.z - 1.0) < 0.01

    Its results folder (logs, bag) is removed at the end unless `output` is given or `keep` is set.
    """
    scenario = Scenario('session', 'an interactive session', 3600.0, mode, (), euler_shadow)
    folder = output or Path(tempfile.mkdtemp(prefix='hexa_suite-'))
    try:
        with private_domain() as domain, Suite(scenario, domain, folder, vehicles=vehicles,
                                               follow_every_vehicle=True) as suite:
            suite.start()
            suite.probe.spin_until(lambda: all(suite.latest.values()), suite.timeout,
                                   'the first odometry of every vehicle', watch=suite.processes)
            yield suite
    finally:
        if output is None and not keep:
            shutil.rmtree(folder, ignore_errors=True)
