"""Does a controller keep the lockstep contract? Point this at your node: PASS, or the first rule broken.

    python -m hexa_bench.testing.conformance --namespace /hexa1 [--seconds 3] [--domain-id 42]

With your controller running on the domain (ROS_DOMAIN_ID, or --domain-id), this starts one
lockstep world vehicle at the namespace (the suite's dynamics node, its own /clock, its frames
prefixed `<ns>/` as hexa_suite names them: odometry in `hexa1/odom`), sends one
setpoint 1 m above the start on <ns>/setpoint, and checks, in this order:

  1. a publisher of <ns>/command/motor_speed appears (within the start-up wait);
  2. sim time reaches --seconds: every state got an answer, a command stamped with that state's
     odometry header.stamp, the last one the world holds at too (the world waits for it; a stall names
     the state it waits at);
  3. every command held one finite speed per rotor, in rotor order or named rotor_1..rotor_n;
  4. no command was stamped ahead of the state, or with an older stamp than the one awaited
     (answering each republished copy of a state is fine: the world counts it as a duplicate);
  5. the vehicle flew it: the model did not halt and the vehicle left the ground.

The rules are the lockstep contract of docs/dynamics_node.md; exit status 0 for PASS, 1 for FAIL.
The check needs the domain to itself as a world: when another process already publishes /clock or
<ns>/odom there (a hexa_suite left running, another dynamics node), it says so and exits with 2
instead of flying beside it, whose statuses and clock it could not tell from its own world's.
As a library: `check_controller(namespace, domain_id)` -> `Verdict`, or `DomainBusyError` raised.
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from hexa_bench.bringup.flight_summary import every_state_answered
from hexa_bench.bringup.probe import RosProbe
from hexa_bench.bringup.processes import NodeProcess
from hexa_bench.bringup.startup_waits import startup_timeout
from hexa_common.ros.diagnostics import status_values
from hexa_common.ros.domains import DomainBusyError, requested_domain
from hexa_common.ros.interface import CLOCK, COMMAND, DIAGNOSTICS, ODOM, SETPOINT

MALFORMED = ('rejected_wrong_length', 'rejected_non_finite', 'rejected_unknown_rotor_name')
MISSTAMPED = ('rejected_future_stamp', 'rejected_stale_stamp')
COUNTS = ('states_published', 'command_stamps_accepted', 'duplicate_answer')
CROWD_LOOK_PERIOD = 0.1  # s of wall time between looks at the DDS graph for another world while the check flies


@dataclass(frozen=True)
class Verdict:
    """PASS (rule 0), or the first rule broken and what was seen."""

    rule: int
    detail: str

    @property
    def passed(self) -> bool:
        return self.rule == 0

    def __str__(self) -> str:
        return f'PASS: {self.detail}' if self.passed else f'FAIL: rule {self.rule}: {self.detail}'


def check_controller(namespace: str, domain_id: int, seconds: float = 3.0, *, start_timeout: float | None = None,
                     stall_after: float = 10.0, log_folder: Path | None = None) -> Verdict:
    """Fly one lockstep world vehicle at `namespace` for `seconds` of sim time against the controller on the domain;
    a world whose sim time stands still for `stall_after` s of wall time has stalled (rule 2)."""
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import PoseStamped
    from rosgraph_msgs.msg import Clock

    from hexa_common.ros.conversions import ns_from_time

    wait = startup_timeout(1) if start_timeout is None else start_timeout
    folder = log_folder or Path(tempfile.mkdtemp(prefix='hexa_conformance-'))
    probe = RosProbe(domain_id, 'hexa_conformance')
    world = None
    try:
        command = COMMAND.under(namespace)
        try:
            probe.spin_until(lambda: probe.node.count_publishers(command) > 0, wait, 'a command publisher')
        except TimeoutError:
            return Verdict(1, f'no publisher of {command} within {wait:g} s (is the controller on ROS_DOMAIN_ID '
                              f'{domain_id}, under {namespace}?)')
        crowd = _DomainWatch(probe.node, namespace, domain_id)
        crowd.look(ours=0)  # no world of ours yet: any publisher of these is another's
        latest: dict[str, dict[str, str]] = {}
        unreadable = [0]  # statuses for this vehicle whose counts are not numbers: another process's, ignored

        def on_diagnostics(array) -> None:
            for status in array.status:
                if status.name == 'hexa_dynamics: simulation' and status.hardware_id == namespace:
                    values = status_values(status)
                    if readable_counts(values):
                        latest['values'] = values
                    else:
                        unreadable[0] += 1

        probe.subscribe(DIAGNOSTICS.name, DiagnosticArray, qos=100, callback=on_diagnostics, keep=False)
        clock_ns = [-1]  # the newest /clock, ns
        moved = [time.monotonic()]  # wall time sim time last moved

        def on_clock(msg) -> None:
            stamp = ns_from_time(msg.clock)
            if stamp != clock_ns[0]:
                clock_ns[0], moved[0] = stamp, time.monotonic()

        probe.subscribe(CLOCK.name, Clock, qos=10, callback=on_clock, keep=False)
        setpoint = probe.publisher(SETPOINT.under(namespace), PoseStamped, 10)
        # The world node's settings, and the vehicle's frames prefixed as hexa_suite names them, one section each.
        params = folder / 'world.params.yaml'
        params.write_text(yaml.safe_dump({
            # Paused until this probe has heard its /clock: a world that flew the whole check before this
            # process had discovered it (a loaded machine, a controller quicker to match) was taken for one that
            # never started.
            '/hexa_dynamics': {'ros__parameters': {'vehicles': [namespace], 'lockstep': True, 'end_time': seconds,
                                                   'lockstep_warn_after': 1.0, 'paused': True}},
            f'{namespace}/hexa_dynamics': {'ros__parameters': {'frame_prefix': f'{namespace.strip("/")}/'}}}))
        world = NodeProcess('hexa_dynamics', 'dynamics_node', domain_id, log_path=folder / 'world.log',
                            ros_args=['--params-file', str(params)])
        try:
            probe.spin_until(crowd.watching(lambda: clock_ns[0] >= 0), wait, 'the world', watch=[world])
        except TimeoutError:
            return Verdict(2, f'the world did not start within {wait:g} s (see {folder / "world.log"})')
        pose = PoseStamped()
        pose.header.frame_id = f'{namespace.strip("/")}/odom'
        pose.pose.position.z, pose.pose.orientation.w = 1.0, 1.0
        setpoint.publish(pose)
        try:
            resumed = probe.set_parameter('/hexa_dynamics', 'paused', False, timeout=wait)
        except TimeoutError:
            return Verdict(2, f'the world did not answer to resume within {wait:g} s (see {folder / "world.log"})')
        if not resumed.successful:
            return Verdict(2, f'the world would not resume: {resumed.reason} (see {folder / "world.log"})')
        moved[0] = time.monotonic()  # the stall clock starts with the flight
        end_ns = round(seconds * 1e9)

        def now_ns() -> int:
            return clock_ns[0]

        def stalled() -> bool:
            return time.monotonic() - moved[0] > stall_after

        try:
            probe.spin_until(crowd.watching(lambda: now_ns() >= end_ns or stalled()), 30.0 + 20.0 * seconds,
                             f'sim time {seconds:g} s', watch=[world])
            if stalled() and now_ns() < end_ns:
                raise TimeoutError
            probe.spin_until(lambda: float(latest.get('values', {}).get('sim_time', -1.0)) >= seconds - 1e-9,
                             10.0, 'the world\'s last counts')
            # The world holds at end_time with its last state out: that state is answered too. Sim time at the
            # end says nothing about it, so wait (bounded) until the world counts one answer per state it published.
            probe.spin_until(lambda: every_state_answered(latest['values']), stall_after,
                             'an answer to the last state', watch=[world])
        except TimeoutError:
            crowd.look()  # a stall beside another world says nothing of the controller
            return Verdict(2, f'the world stalled at t = {max(now_ns(), 0) / 1e9:.3f} s waiting for the command '
                              f'stamped with that state: answer every {namespace}/odom with one command stamped '
                              'with its header.stamp')
        crowd.look()
        values = latest['values']
        bad = {name: int(values.get(name, 0)) for name in MALFORMED if int(values.get(name, 0))}
        if bad:
            return Verdict(3, f'commands refused as malformed: {bad}; send one finite speed per rotor')
        stamped = {name: int(values.get(name, 0)) for name in MISSTAMPED if int(values.get(name, 0))}
        if stamped:
            return Verdict(4, f'commands refused for their stamps: {stamped}; stamp each with the odometry it answers')
        if values.get('halted_reason') or values.get('on_ground') == 'True':
            return Verdict(5, f'the vehicle did not fly: halted {values.get("halted_reason")!r}, on the ground '
                              f'{values.get("on_ground")}')
        ignored = f'; {unreadable[0]} /diagnostics statuses for {namespace} ignored, their counts unreadable' \
            if unreadable[0] else ''
        return Verdict(0, f'{namespace}: {values.get("command_stamps_accepted")} states answered in {seconds:g} s '
                          f'of sim time, {values.get("duplicate_answer", 0)} duplicate answers to republished '
                          f'states{ignored}')
    finally:
        if world is not None:
            world.stop()
        probe.close()


class _DomainWatch:
    """Looks for publishers of /clock and the vehicle's odometry besides the check's world."""

    def __init__(self, node: Any, namespace: str, domain_id: int) -> None:
        self._node, self._domain_id = node, domain_id
        self._topics = (CLOCK.name, ODOM.under(namespace))
        self._next_look = 0.0

    def look(self, ours: int = 1) -> None:
        """Raise DomainBusyError when a topic has more than `ours` publishers (the check's world has one of each)."""
        self._next_look = time.monotonic() + CROWD_LOOK_PERIOD
        crowded = [topic for topic in self._topics if self._node.count_publishers(topic) > ours]
        if crowded:
            raise DomainBusyError(f'another process publishes {" and ".join(crowded)} on ROS_DOMAIN_ID '
                                  f'{self._domain_id} (a hexa_suite or a dynamics node left running?): stop it, or '
                                  'run the check and your controller on a domain of their own')

    def watching(self, condition: Callable[[], bool]) -> Callable[[], bool]:
        """A wait's condition that also looks every CROWD_LOOK_PERIOD, raising out of the wait when another world
        is seen (the world of ours may be starting meanwhile: one publisher of each topic is its)."""
        def ended() -> bool:
            if time.monotonic() >= self._next_look:
                self.look()
            return condition()
        return ended


def readable_counts(values: dict[str, str]) -> bool:
    """Whether the counts and the sim time the check reads are numbers (a status anyone could have sent)."""
    try:
        for name in (*COUNTS, *MALFORMED, *MISSTAMPED):
            int(values.get(name, 0))
        return math.isfinite(float(values.get('sim_time', 0.0)))
    except ValueError:
        return False


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog='python -m hexa_bench.testing.conformance',
                                     description=__doc__.splitlines()[0])
    parser.add_argument('--namespace', default='/hexa1', help='the vehicle your controller flies (default /hexa1)')
    parser.add_argument('--seconds', type=float, default=3.0, help='sim time to fly (default 3)')
    parser.add_argument('--domain-id', type=int, help='the domain your controller is on (default: $ROS_DOMAIN_ID, '
                                                         'else 0)')
    args = parser.parse_args(argv)
    if not args.namespace.startswith('/') or args.namespace == '/' or not 0.1 <= args.seconds <= 600.0:
        print('conformance: --namespace must be absolute (/hexa1) and --seconds in [0.1, 600]', file=sys.stderr)
        return 2
    try:
        domain_id = requested_domain(args.domain_id)
    except ValueError as error:
        print(f'conformance: {error}', file=sys.stderr)
        return 2
    try:
        verdict = check_controller(args.namespace, 0 if domain_id is None else domain_id, args.seconds)
    except DomainBusyError as error:
        print(f'conformance: {error}', file=sys.stderr)
        return 2
    print(verdict)
    return 0 if verdict.passed else 1


if __name__ == '__main__':
    sys.exit(main())
