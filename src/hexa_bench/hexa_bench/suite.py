"""Start the whole suite as processes, fly a scenario, stop everything: the suite's launcher.

ROS launch is not available here, so this is the front door. For each vehicle it starts
the same executables `ros2 run` would (`dynamics_node`, `controller_node`), with the
vehicle file, per-node parameter files, a namespace (`/hexa1`, ...) and remaps, plus one
`bench_node` recording every vehicle and, when the scenario asks, an Euler-model shadow of
vehicle 1 fed the same commands. Every process gets its own process group, and all of them
are stopped at the end, on SIGINT or SIGTERM, and when any node dies.

The start is deterministic in lockstep: controllers and the bench come up first, the whole
timed setpoint list is queued in each controller (setpoints take effect at their stamps),
the dynamics nodes start paused at t = 0, and time starts only once the bench records, and
the suite hears, every vehicle's first state.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import signal
import sys
import tempfile
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from ament_index_python.packages import get_package_share_directory
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from scipy.spatial.transform import Rotation

from hexa_bench.bench_node import VEHICLE_TOPICS, topic_in
from hexa_bench.harness import NodeProcess, RosProbe, bench_counts, private_domain
from hexa_bench.scenario import Scenario, TimedSetpoint
from hexa_dynamics.conversions import ns_from_time, time_from_ns

STARTUP_TIMEOUT = 60.0  # s of wall time for the graph to connect
SPACING = 2.0  # m between the start positions of neighbouring vehicles (ENU x)
SETPOINT_QOS_DEPTH = 10_000
LOCKSTEP_BUSY_WAIT = 0.002  # s a lockstep node polls for its next message before it sleeps


@dataclass
class Vehicle:
    namespace: str
    start: tuple[float, float, float]  # m, ENU
    states: list = field(default_factory=list)


def share(package: str, *parts: str) -> Path:
    return Path(get_package_share_directory(package)).joinpath(*parts)


class Suite:
    """The processes and the probe of one run; a context manager that always tears down."""

    def __init__(self, scenario: Scenario, domain_id: int, output: Path, *, vehicles: int = 1,
                 lockstep: bool = True, quiet: bool = False) -> None:
        self.scenario, self.domain_id, self.output, self.lockstep, self.quiet = (
            scenario, domain_id, output, lockstep, quiet)
        self.vehicles = [Vehicle(f'/hexa{k + 1}', (SPACING * k, 0.0, 0.0)) for k in range(vehicles)]
        self.processes: list[NodeProcess] = []
        self.busy_wait = 0.0  # s each lockstep node polls before it sleeps; chosen in start()
        self.probe: RosProbe | None = None
        self.logs = output / 'logs'

    def __enter__(self) -> Suite:
        self.logs.mkdir(parents=True, exist_ok=True)
        self.probe = RosProbe(self.domain_id, 'hexa_suite')
        return self

    def __exit__(self, *_exc: object) -> None:
        self.stop()

    def _start(self, package: str, executable: str, label: str, ros_args: list[str],
               parameters: dict[str, Any]) -> NodeProcess:
        # Each node's own parameters go to a file of its own, after the shared files, so a run's
        # configuration can be read, and replayed with `ros2 run ... --params-file`.
        own = self.logs / f'{label}.params.yaml'
        own.write_text(yaml.safe_dump({'/**': {'ros__parameters': parameters}}, sort_keys=False))
        process = NodeProcess(package, executable, self.domain_id, ros_args=[*ros_args, '--params-file', str(own)],
                              log_path=self.logs / f'{label}.log')
        process.name = label
        self.processes.append(process)
        return process

    def start(self) -> None:
        """Bring the graph up, queue the setpoints, then start time."""
        vehicle_file = str(share('hexa_dynamics', 'config', 'firefly.yaml'))
        gains_file = str(share('hexa_control', 'config', 'controller.yaml'))
        assert self.probe is not None
        namespaces = [v.namespace for v in self.vehicles]
        if self.scenario.euler_shadow:
            namespaces.append(f'{self.vehicles[0].namespace}_euler')
        # Polling pays only while every node has a core to itself; with more nodes than cores a
        # poller takes the CPU its peer needs to answer, and the demo flies slower with it.
        nodes = 1 + len(self.vehicles) + len(namespaces)  # the bench, the controllers, the dynamics nodes
        self.busy_wait = LOCKSTEP_BUSY_WAIT if self.lockstep and nodes <= (os.cpu_count() or 1) else 0.0
        self._start('hexa_bench', 'bench_node', 'bench', [], {
            'output_dir': str(self.output / 'recording'), 'vehicles': namespaces, 'use_sim_time': self.lockstep})
        for vehicle in self.vehicles:
            name = vehicle.namespace.strip('/')
            self._start('hexa_control', 'controller_node', f'{name}_controller', [
                '-r', f'__ns:={vehicle.namespace}', '--params-file', vehicle_file, '--params-file', gains_file,
            ], {'mode': self.scenario.mode, 'use_sim_time': self.lockstep, 'frame_prefix': f'{name}/',
                'busy_wait': self.busy_wait})
        diagnostics = self.probe.subscribe('/diagnostics', DiagnosticArray)
        publishers = []
        for vehicle in self.vehicles:
            publisher = self.probe.publisher(f'{vehicle.namespace}/setpoint', PoseStamped, SETPOINT_QOS_DEPTH)
            publishers.append(publisher)
        self.probe.spin_until(lambda: all(p.get_subscription_count() > 0 for p in publishers), STARTUP_TIMEOUT,
                              'the controllers to subscribe to their setpoints', watch=self.processes)
        total = self._queue_setpoints(publishers)
        self.probe.spin_until(lambda: self._queued(diagnostics) >= total, STARTUP_TIMEOUT,
                              'every controller to queue its setpoints', watch=self.processes)
        if self.scenario.euler_shadow:
            # The shadow first, so it listens before vehicle 1's controller sends its first answer.
            first = self.vehicles[0]
            shadow = f'{first.namespace}_euler'
            self._start_dynamics(shadow, shadow.strip('/'), first.start, vehicle_file,
                                 remaps=('-r', f'command/motor_speed:={first.namespace}/command/motor_speed'),
                                 extra={'attitude_representation': 'euler', 'publish_clock': False,
                                        'lockstep_follow': True})
            self.probe.spin_until(
                lambda: self.probe.node.count_subscribers(f'{first.namespace}/command/motor_speed') > 0,
                STARTUP_TIMEOUT, 'the Euler shadow to listen', watch=self.processes)
        for vehicle in self.vehicles:
            name = vehicle.namespace.strip('/')
            vehicle.states = self.probe.subscribe(f'{vehicle.namespace}/odom', Odometry, qos=1000)
            self._start_dynamics(vehicle.namespace, name, vehicle.start, vehicle_file)
        if self.lockstep:
            self._start_time(namespaces, diagnostics)

    def _start_time(self, namespaces: list[str], diagnostics: list) -> None:
        """Resume the paused dynamics nodes once this probe and the bench hear every vehicle.

        DDS can match a subscriber to a new node seconds after another one; a lockstep run
        started before then would go unrecorded from t = 0.
        """
        assert self.probe is not None
        # The dynamics' own topics; commands come from controllers that were up long before.
        topics = [topic_in(ns, name) for ns in namespaces for name, _, _ in VEHICLE_TOPICS
                  if not name.startswith('command/')]
        self.probe.spin_until(lambda: all(v.states for v in self.vehicles) and all(
            bench_counts(diagnostics).get(topic, 0) > 0 for topic in topics), STARTUP_TIMEOUT,
            'the bench and the suite to hear every vehicle at t = 0', watch=self.processes)
        for namespace in reversed(namespaces):  # the Euler shadow, which follows vehicle 1, first
            result = self.probe.set_parameter(f'{namespace}/hexa_dynamics', 'paused', False)
            if not result.successful:
                raise RuntimeError(f'{namespace}/hexa_dynamics refused to resume: {result.reason}')

    def _start_dynamics(self, namespace: str, name: str, start: tuple[float, float, float], vehicle_file: str, *,
                        remaps: tuple[str, ...] = (), extra: dict[str, Any] | None = None) -> None:
        is_clock_owner = namespace == self.vehicles[0].namespace
        parameters = {'lockstep': self.lockstep, 'paused': self.lockstep, 'initial_position': list(start),
                      'frame_prefix': f'{name}/', 'publish_clock': is_clock_owner,
                      'lockstep_busy_wait': self.busy_wait, **(extra or {})}
        self._start('hexa_dynamics', 'dynamics_node', f'{name}_dynamics',
                    ['-r', f'__ns:={namespace}', *remaps, '--params-file', vehicle_file], parameters)

    def _queue_setpoints(self, publishers: list) -> int:
        count = 0
        for vehicle, publisher in zip(self.vehicles, publishers):
            for setpoint in self.scenario.setpoints:
                publisher.publish(self._pose(vehicle, setpoint))
                count += 1
                if count % 200 == 0:
                    self.probe.executor.spin_once(timeout_sec=0)  # let the writer drain
        return count

    def _pose(self, vehicle: Vehicle, setpoint: Any) -> PoseStamped:
        msg = PoseStamped()
        name = vehicle.namespace.strip('/')
        msg.header.frame_id = f'{name}/odom'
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

    def _queued(self, diagnostics: list) -> int:
        latest: dict[str, int] = {}
        for msg in diagnostics:
            for status in msg.status:
                if 'hexa_controller' in status.name:
                    values = {kv.key: kv.value for kv in status.values}
                    latest[status.hardware_id] = int(values.get('queued_setpoints', 0))
        return sum(latest.values())

    def latest_odometry(self, vehicle: int = 1) -> Odometry | None:
        """The newest odometry of vehicle k (1-based), or None before the first."""
        states = self.vehicles[vehicle - 1].states
        return states[-1] if states else None

    def publish_setpoint(self, position: tuple[float, float, float], yaw: float = 0.0, vehicle: int = 1,
                         attitude: tuple[float, float, float] | None = None) -> None:
        """A setpoint now (ENU, relative to the vehicle's start; attitude as roll, pitch, yaw in rad)."""
        assert self.probe is not None
        target = self.vehicles[vehicle - 1]
        setpoint = TimedSetpoint(0.0, tuple(position), yaw, attitude)  # stamp 0: at the next odometry
        self.probe.publisher(f'{target.namespace}/setpoint', PoseStamped, SETPOINT_QOS_DEPTH).publish(
            self._pose(target, setpoint))

    def wait_sim_time(self, seconds: float, timeout: float | None = None) -> float:
        """Spin until `seconds` more of sim time have passed; returns the sim time reached."""
        assert self.probe is not None
        target = self.sim_time() + seconds
        self.probe.spin_until(lambda: self.sim_time() >= target - 1e-9, timeout or STARTUP_TIMEOUT + 50.0 * seconds,
                              f'sim time {target:.3f} s', watch=self.processes)
        return self.sim_time()

    def sim_time(self) -> float:
        states = self.vehicles[0].states
        return ns_from_time(states[-1].header.stamp) * 1e-9 if states else 0.0

    def run(self, progress: bool = True) -> None:
        """Spin until the scenario's duration of sim time, showing a status line."""
        assert self.probe is not None
        last = [time.monotonic(), 0.0]  # wall, sim time at the last status line
        duration = self.scenario.duration

        def done() -> bool:
            now = time.monotonic()
            if progress and now - last[0] > 0.5:
                sim = self.sim_time()
                self._status_line((sim - last[1]) / (now - last[0]))
                last[:] = [now, sim]
            return self.sim_time() >= duration

        self.probe.spin_until(done, STARTUP_TIMEOUT + 50.0 * duration, f'{duration} s of sim time',
                              watch=self.processes)
        if progress:
            print(file=sys.stderr)

    def _status_line(self, real_time_factor: float) -> None:
        """Sim time, real-time factor over the last half second, position and setpoint error."""
        t = self.sim_time()
        vehicle = self.vehicles[0]
        if not vehicle.states:
            return
        p = vehicle.states[-1].pose.pose.position
        target = self._target(vehicle, t)
        error = math.dist((p.x, p.y, p.z), target)
        line = (f'\rt = {t:6.2f} s  RTF {real_time_factor:5.2f}x  {vehicle.namespace}: '
                f'({p.x:6.2f}, {p.y:6.2f}, {p.z:6.2f}) m  setpoint error {error:6.3f} m')
        print(line, end='', file=sys.stderr, flush=True)

    def _target(self, vehicle: Vehicle, t: float) -> tuple[float, float, float]:
        current = self.scenario.setpoints[0]
        for setpoint in self.scenario.setpoints:
            if setpoint.t <= t:
                current = setpoint
        return tuple(s + o for s, o in zip(vehicle.start, current.position))  # type: ignore[return-value]

    def stop(self) -> list[tuple[str, int]]:
        """Stop every process (SIGINT, then SIGKILL of its group); their exit codes."""
        codes = []
        for process in reversed(self.processes):  # dynamics first, the bench last, so it records to the end
            codes.append((process.name, process.stop(signal.SIGINT, timeout=5.0)))
        self.processes.clear()
        if self.probe is not None:
            self.probe.close()
            self.probe = None
        return codes

    def results(self) -> dict:
        """Per-vehicle figures of the flight, from the recorded odometry."""
        table = {}
        for vehicle in self.vehicles:
            by_stamp = {ns_from_time(m.header.stamp): m for m in vehicle.states}
            stamps = sorted(by_stamp)
            t = np.array(stamps) * 1e-9
            p = np.array([[by_stamp[s].pose.pose.position.x, by_stamp[s].pose.pose.position.y,
                           by_stamp[s].pose.pose.position.z] for s in stamps])
            q = np.array([[by_stamp[s].pose.pose.orientation.x, by_stamp[s].pose.pose.orientation.y,
                           by_stamp[s].pose.pose.orientation.z, by_stamp[s].pose.pose.orientation.w] for s in stamps])
            targets = np.array([self._target(vehicle, ti) for ti in t])
            # Attitude mode holds only the altitude: its error is vertical; position mode's is 3-D.
            errors = np.abs(p[:, 2] - targets[:, 2]) if self.scenario.mode == 'attitude' else np.linalg.norm(
                p - targets, axis=1)
            last_change = max(s.t for s in self.scenario.setpoints)
            settled = t >= min(last_change + 3.0, t[-1] - 1.0)
            tilt = np.degrees(Rotation.from_quat(q).magnitude())
            table[vehicle.namespace] = {
                'states': len(stamps),
                'first_state_s': float(t[0]),  # 0 in lockstep: the run is heard from its start
                'sim_time_s': float(t[-1]),
                'final_position_error_m': float(errors[-1]),
                'settled_rms_error_m': float(np.sqrt(np.mean(errors[settled] ** 2))),
                'max_error_m': float(errors.max()),
                'peak_pitch_deg': float(np.max(np.abs(np.degrees(Rotation.from_quat(q).as_euler('ZYX')[:, 1])))),
                'final_tilt_deg': float(tilt[-1]),
            }
        return table


@contextlib.contextmanager
def running_suite(vehicles: int = 1, mode: str = 'position', output: Path | None = None,
                  euler_shadow: bool = False) -> Iterator[Suite]:
    """The suite in lockstep on a private ROS domain, for a user's own tests; always torn down.

        with running_suite() as suite:
            suite.publish_setpoint((0.0, 0.0, 1.0))
            suite.wait_sim_time(5.0)
            assert abs(suite.latest_odometry().pose.pose.position.z - 1.0) < 0.01
    """
    scenario = Scenario('session', 'an interactive session', 3600.0, mode, (), euler_shadow)
    folder = output or Path(tempfile.mkdtemp(prefix='hexa_suite-'))
    with private_domain() as domain, Suite(scenario, domain, folder, vehicles=vehicles) as suite:
        suite.start()
        suite.probe.spin_until(lambda: all(v.states for v in suite.vehicles), STARTUP_TIMEOUT,
                               'the first odometry of every vehicle', watch=suite.processes)
        yield suite


def summary_table(results: dict) -> str:
    header = (f'{"vehicle":<10} {"sim s":>7} {"final err m":>12} {"settled RMS m":>14} {"max err m":>10} '
              f'{"peak pitch °":>13} {"final tilt °":>13}')
    rows = [header, '-' * len(header)]
    for name, r in results.items():
        rows.append(f'{name:<10} {r["sim_time_s"]:7.2f} {r["final_position_error_m"]:12.4f} '
                    f'{r["settled_rms_error_m"]:14.4f} {r["max_error_m"]:10.3f} {r["peak_pitch_deg"]:13.1f} '
                    f'{r["final_tilt_deg"]:13.2f}')
    return '\n'.join(rows)


def write_results(output: Path, scenario: Scenario, results: dict, wall: float) -> None:
    (output / 'summary.json').write_text(json.dumps({
        'scenario': scenario.name, 'description': scenario.description, 'duration_s': scenario.duration,
        'wall_time_s': wall, 'vehicles': results}, indent=2) + '\n')
    lines = [f'# Scenario `{scenario.name}`', '', scenario.description, '',
             f'Flown for {scenario.duration:g} s of sim time in {wall:.1f} s of wall time. Figures from the '
             'recorded odometry (`summary.json`); the bag, poses and divergence are in `recording/`.', '',
             '```', summary_table(results), '```', '']
    (output / 'report.md').write_text('\n'.join(lines))


