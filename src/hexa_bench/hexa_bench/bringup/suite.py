"""Start the whole suite as processes, fly a scenario, stop everything: the suite's launcher.

ROS launch is not available here, so this is the front door. It starts the executables `ros2 run` would: one
`bench_node` recording every vehicle, the controllers of the vehicles (`/hexa1`, ...: a `controller_node`, or
for more than one vehicle a `controller_host` with a node per vehicle), and one `dynamics_node` world that
simulates every vehicle on one clock, plus, when the scenario asks, an Euler-model shadow of vehicle 1 in the
same world (`/hexa1_euler`, flying /hexa1's commands). Every process gets its own process group; all are
stopped together at the end, on SIGINT or SIGTERM, and when any node dies.

The start is deterministic in lockstep: the controllers come up first and queue the whole timed setpoint list
(setpoints take effect at their stamps); the world then waits at t = 0, and at every state after, for every
controller's answer and for the bench's word that it holds the state, and stops at the scenario's duration.
Free-running, the world starts paused and goes once the bench hears every vehicle.
"""

from __future__ import annotations

import signal
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import yaml
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from trajectory_msgs.msg import MultiDOFJointTrajectory

from hexa_bench.bringup.external import external_contract
from hexa_bench.bringup.faults import apply_faults, fault_times
from hexa_bench.bringup.graph import (
    WORLD,
    NodeLaunch,
    bench_launch,
    check_flight,
    controllers_launch,
    flown_vehicles,
    lockstep_busy_wait,
    world_launch,
)
from hexa_bench.bringup.probe import RosProbe
from hexa_bench.bringup.processes import NodeProcess, StopReport
from hexa_bench.bringup.scenario import FlownVehicle, Scenario, TimedSetpoint
from hexa_bench.bringup.startup_waits import StartupWaits, startup_timeout
from hexa_bench.bringup.watch import RunWatch, status_line
from hexa_bench.conversions import setpoint_pose, trajectory_msg
from hexa_bench.recording.recorded_topics import STATE_TOPIC_NAMES
from hexa_common.ros.interface import CLOCK, COMMAND_TRAJECTORY, DIAGNOSTICS, ODOM, TF, topic_in

SETPOINT_QOS_DEPTH = 10_000
FOLLOW_PERIOD = 0.02  # s of wall time between two looks at a flight in progress


class Suite:
    """The processes and the probe of one run; a context manager that always tears down."""

    def __init__(self, scenario: Scenario, domain_id: int, output: Path, *, vehicles: int = 1,
                 lockstep: bool = True, follow_every_vehicle: bool = False, world_prefix: Sequence[str] = ()) -> None:
        self.scenario, self.domain_id, self.output, self.lockstep = scenario, domain_id, output, lockstep
        self.world_prefix = tuple(world_prefix)  # runs the world on another host (hexa_suite --world-prefix)
        self.external = scenario.controller == 'external'  # the user's controller flies the vehicles, not ours
        self.flown = flown_vehicles(scenario, vehicles)
        self.controlled = [v for v in self.flown if v.own_commands]
        self.timeout = startup_timeout(len(self.flown))
        self.processes: list[NodeProcess] = []
        self.busy_wait = 0.0  # s each lockstep node polls before it sleeps; chosen in start()
        self.rotor_counts: dict[str, int] = {}  # per vehicle namespace, from its vehicle file; read in start()
        self.probe: RosProbe | None = None
        self.logs = output / 'logs'
        # Newest odometry per vehicle (every vehicle, or only the first, which the status line shows)
        self.latest: dict[str, Odometry | None] = {
            v.namespace: None for v in (self.flown if follow_every_vehicle else self.flown[:1])}
        self.watch = RunWatch(self.flown, scenario.duration, wind=bool(scenario.wind), measured=bool(scenario.sensors))

    def __enter__(self) -> Suite:
        self.logs.mkdir(parents=True, exist_ok=True)
        self.probe = RosProbe(self.domain_id, 'hexa_suite')
        self.waits = StartupWaits(self.probe, len(self.flown), self.processes)
        return self

    def __exit__(self, *_exc: object) -> None:
        self.stop()

    # -- processes ------------------------------------------------------------------------

    def _start(self, launch: NodeLaunch, prefix: Sequence[str] = ()) -> NodeProcess:
        # Each process's own parameters go to a file of its own, after the shared files, so a
        # run's configuration can be read, and replayed with `ros2 run ... --params-file`.
        own = self.logs / f'{launch.label}.params.yaml'
        own.write_text(yaml.safe_dump({name: {'ros__parameters': values} for name, values in launch.sections.items()},
                                      sort_keys=False))
        process = NodeProcess(launch.package, launch.executable, self.domain_id,
                              ros_args=[*launch.ros_args, '--params-file', str(own)],
                              log_path=self.logs / f'{launch.label}.log', prefix=prefix)
        process.name = launch.label
        self.processes.append(process)
        return process

    def start(self) -> None:
        """Bring the graph up, queue the setpoints, then start the world."""
        checked = check_flight(self.scenario, len(self.controlled))  # ScenarioError before any process starts
        for vehicle in self.flown:
            self.rotor_counts[vehicle.namespace] = checked[vehicle.vehicle_file].rotor_count
        probe = self.probe
        assert probe is not None
        self.busy_wait = lockstep_busy_wait(self.lockstep, 2 + bool(self.controlled))  # bench, controllers, world
        # Deep: every node says its counts on the one topic. The others newest-only (depth 1), so
        # that the suite's looks every FOLLOW_PERIOD take one message each, not every period's.
        probe.subscribe(DIAGNOSTICS.name, DiagnosticArray, qos=1000, callback=self.watch.on_diagnostics, keep=False)
        probe.subscribe(CLOCK.name, Clock, qos=1, callback=self.watch.on_clock, keep=False)
        for namespace in self.latest:
            probe.subscribe(ODOM.under(namespace), Odometry, qos=1, keep=False,
                            callback=lambda msg, ns=namespace: self.latest.__setitem__(ns, msg))
        self._start(bench_launch(self.output / 'recording', self.flown, self.lockstep,
                                 measured=bool(self.scenario.sensors)))
        if self.controlled and not self.external:
            self._start(controllers_launch(self.controlled, self.scenario.mode, self.lockstep, self.busy_wait,
                                           measured=bool(self.scenario.sensors)))
        publishers = [probe.publisher(f'{v.namespace}/setpoint', PoseStamped, SETPOINT_QOS_DEPTH)
                      for v in self.controlled]
        if self.external:
            self._wait_for_external_controllers(publishers)
            self._queue_setpoints(publishers)  # reliable, to a matched subscriber: they arrive, none is lost
        else:
            def unsubscribed() -> list[str]:
                return [f'{v.namespace.strip("/")}_controller' for v, p in zip(self.controlled, publishers)
                        if p.get_subscription_count() == 0]

            self.waits.until(unsubscribed, 'to subscribe to its setpoint topic')
            self._queue_setpoints(publishers)
            each = len(self.scenario.setpoints)

            def short() -> list[str]:
                return [f'{v.namespace.strip("/")}_controller' for v in self.controlled
                        if self.watch.queued_setpoints.get(v.namespace, 0) < each]

            self.waits.until(short, f'to queue its {each} setpoints')
        if self.scenario.trajectory is not None:
            self._send_trajectories()
        # The world's first state is answered at once: the bench must already be matched to each vehicle's
        # controller, or it would not hold those first commands (a best-effort publisher never matches it).
        self.waits.until(lambda: [f'bench, for {topic}' for topic in self.watch.unheard_controllers()],
                          'to match a reliable publisher of the commands')
        self._start(world_launch(self.flown, self.lockstep, self.busy_wait, self._hold_times()[0],
                                 wind=self.scenario.wind, sensors=self.scenario.sensors), self.world_prefix)
        if not self.lockstep:
            # Free-running time does not wait for anyone: let the bench hear every vehicle, /clock and /tf first.
            topics = [CLOCK.name, TF.name, *(topic_in(v.namespace, n) for v in self.flown for n in STATE_TOPIC_NAMES)]
            self.waits.until(lambda: [f'bench, for {t}' for t in topics if not self.watch.bench_counts.get(t, 0)],
                              'to hear the state at t = 0')
            result = probe.set_parameter(WORLD, 'paused', False, timeout=self.timeout)
            if not result.successful:
                raise RuntimeError(f'{WORLD} refused to resume: {result.reason}')

    def _wait_for_external_controllers(self, setpoints: list) -> None:
        """Say what a controller of each vehicle must read and answer, then wait (bounded, as every start-up
        wait) until each vehicle has a publisher of its commands and a subscriber of its setpoints."""
        for vehicle in self.controlled:
            print(external_contract(vehicle.namespace, self.rotor_counts[vehicle.namespace], self.lockstep),
                  flush=True)
        self.waits.external_controllers([v.namespace for v in self.controlled], setpoints)

    def _send_trajectories(self) -> None:
        """The scenario's trajectory, whole, to each controlled vehicle once its controller and the bench
        subscribe (both reliable, so it arrives); ours say they took it."""
        assert self.probe is not None and self.scenario.trajectory is not None
        publishers = [self.probe.publisher(COMMAND_TRAJECTORY.under(v.namespace), MultiDOFJointTrajectory,
                                           COMMAND_TRAJECTORY.qos) for v in self.controlled]
        self.waits.until(lambda: [COMMAND_TRAJECTORY.under(v.namespace) for v, p in zip(self.controlled, publishers)
                                   if p.get_subscription_count() < 2],
                          'from a controller and the bench, both subscribed')
        for vehicle, publisher in zip(self.controlled, publishers):
            publisher.publish(trajectory_msg(f'{vehicle.namespace.strip("/")}/odom', vehicle.start,
                                             self.scenario.trajectory))
        if not self.external:
            self.waits.until(lambda: [f'{v.namespace.strip("/")}_controller' for v in self.controlled
                                       if not self.watch.trajectories_accepted.get(v.namespace)],
                              'to take its trajectory')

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
        return setpoint_pose(f'{vehicle.namespace.strip("/")}/odom', vehicle.start, setpoint)

    # -- listening ------------------------------------------------------------------------

    def sim_time(self) -> float:
        """The world's newest sim time, s (from /clock)."""
        return self.watch.sim_time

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
                              f'sim time {target:.3f} s', watch=self.processes,
                              poll_period=FOLLOW_PERIOD)
        return self.sim_time()

    # -- the flight -----------------------------------------------------------------------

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
            return self.watch.world_done()

        holds = self._hold_times()
        for held, following in zip(holds, holds[1:]):  # the world holds at each fault's time (its end_time)
            self.probe.spin_until(lambda t=held: self.sim_time() >= t - 1e-9, self.timeout + 50.0 * held,
                                  f'the world to reach the fault at {held:g} s', watch=self.processes,
                                  poll_period=FOLLOW_PERIOD)
            for vehicle in self.flown:
                apply_faults(lambda *a: self.probe.set_parameter(*a, timeout=self.timeout),
                             f'{vehicle.namespace}/hexa_dynamics', self.scenario.faults,
                             self.rotor_counts[vehicle.namespace], held)
            result = self.probe.set_parameter(WORLD, 'end_time', following, timeout=self.timeout)
            if not result.successful:
                raise RuntimeError(f'{WORLD} refused end_time {following:g}: {result.reason}')
        self.probe.spin_until(done, self.timeout + 50.0 * duration, f'the world to fly {duration:g} s of sim time',
                              watch=self.processes, poll_period=FOLLOW_PERIOD)
        if progress:
            print(file=sys.stderr)
        if self.lockstep:
            self.waits.last_answers(self.watch)
        self._wait_for_the_bench()

    def _hold_times(self) -> list[float]:
        """Where the world's end_time stands in turn: each fault's time, then the scenario's end."""
        return [*fault_times(self.scenario.faults), self.scenario.duration]

    def _wait_for_the_bench(self) -> None:
        """Until the bench holds every message the world counted, or (losing some) has stopped growing."""
        expected = self.watch.expected_counts()
        last = {'counts': None, 'since': time.monotonic()}

        def settled() -> bool:
            counts = self.watch.bench_counts
            if self.watch.bench_holds(expected):
                return True
            if counts != last['counts']:
                last.update(counts=counts, since=time.monotonic())
            return time.monotonic() - last['since'] > 1.5  # three bench reports without a change

        self.probe.spin_until(settled, self.timeout, 'the bench to record the end of the flight',
                              watch=self.processes)

    def _status_line(self, real_time_factor: float) -> None:
        vehicle = self.flown[0]
        odometry = self.latest.get(vehicle.namespace)
        if odometry is not None:
            print(status_line(self.scenario, vehicle, odometry, self.sim_time(), real_time_factor), end='',
                  file=sys.stderr, flush=True)

    def stop(self) -> list[StopReport]:
        """Stop every process at once (SIGINT, then SIGKILL of any group that hangs); how each one ended."""
        for process in self.processes:
            process.signal(signal.SIGINT)
        started = time.monotonic()
        codes = []
        for process in self.processes:
            # The bench closes the bag and writes its pose and divergence files: it may take longer.
            allowed = (20.0 + len(self.flown)) if process.name == 'bench' else 10.0
            codes.append(process.ended(allowed - (time.monotonic() - started)))
        self.processes.clear()
        if self.probe is not None:
            self.probe.close()
            self.probe = None
        return codes
