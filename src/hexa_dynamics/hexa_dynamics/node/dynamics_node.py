"""The `hexa_dynamics` node: one world of simulated hexacopters on one clock.

With no `vehicles` this node is the single vehicle of INTERFACE.md: un-namespaced topics,
every parameter on `/hexa_dynamics`. With `vehicles: ['/hexa1', ...]` it is the world
node, holding what is world-wide (rates, lockstep, real-time factor, pause, end time), and
the process hosts one node per vehicle, `/<ns>/hexa_dynamics`, with that vehicle's figures,
start pose and attitude model (`vehicle_endpoint`). Either way:

- free-running (default): a physics thread paces sim time at `real_time_factor`; each tick
  integrates the steps that are due, at the fixed dt, for every vehicle, and publishes at
  every publish period. Each vehicle uses its latest valid command; after `command_timeout`
  of sim time without one its motors spin down (failsafe) until commands come back.
- lockstep (`lockstep: true`): after each publish period the world publishes `/clock` and
  every vehicle's state, then waits until every vehicle has the command stamped with that
  state and every node in `lockstep_recorders` has said (`<node>/recorded`) that it holds
  it, and only then steps. While it waits it republishes the same messages, same stamp,
  every `lockstep_republish_period` s of wall time, so a late subscriber or a lost message
  never stalls the loop. Only the first matching command counts.

`paused: true` holds sim time; `end_time` stops it for good at that sim time.
"""

from __future__ import annotations

import sys
import threading
import time

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from std_msgs.msg import Header

from hexa_common.ros.conversions import ns_from_time
from hexa_common.ros.interface import CLOCK, DIAGNOSTICS, RECORDED_QOS, STATE_TOPICS, TF, recorded_topic
from hexa_common.ros.node_main import SpinParameters, run
from hexa_common.ros.ros_parameters import DataclassParameters
from hexa_dynamics.node.vehicle_endpoint import VehicleEndpoint
from hexa_dynamics.node.world_output import WorldOutput
from hexa_dynamics.node.world_report import WorldReport
from hexa_dynamics.physics.free_running import Pacer
from hexa_dynamics.physics.lockstep import Republish, republish
from hexa_dynamics.physics.world import World
from hexa_dynamics.physics.world_parameters import WorldParameters

DIAGNOSTICS_PERIOD = 0.5  # s of wall time between /diagnostics messages


class DynamicsNode(Node):
    """The world: every vehicle of this process, one clock, the lockstep loop."""

    def __init__(self) -> None:
        super().__init__('hexa_dynamics')
        self._parameter_set = DataclassParameters(self, (WorldParameters, SpinParameters), self._reconfigure_world)
        settings, _ = self._parameter_set.values
        self._lock = threading.Lock()
        # The state writers' history, the shallowest of them: what a lagging recorder can still be sent.
        self._world = World(settings, history_depth=min(t.qos.depth for t in (*STATE_TOPICS, CLOCK, TF)))
        nodes = [Node('hexa_dynamics', namespace=ns) for ns in settings.vehicles] if settings.vehicles else [self]
        self.hosted_nodes = [node for node in nodes if node is not self]
        self._endpoints = [VehicleEndpoint(node, self._world, self._lock, self._on_accepted,
                                           self._on_geometry) for node in nodes]
        self._output = WorldOutput(self, self._world, self._endpoints, bool(self.hosted_nodes))
        self._diagnostics_pub = self.create_publisher(DiagnosticArray, DIAGNOSTICS.name, DIAGNOSTICS.qos)
        self._output.send_static()
        for recorder in settings.lockstep_recorders:
            self.create_subscription(Header, recorded_topic(recorder),
                                     lambda msg, r=recorder: self._on_recorded(r, msg), RECORDED_QOS)
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._report = WorldReport()
        self._stopping = threading.Event()
        self.create_timer(DIAGNOSTICS_PERIOD, self._publish_diagnostics, clock=self._steady)
        self._republish_timer = self.create_timer(settings.lockstep_republish_period, self._republish_if_waiting,
                                                  clock=self._steady)  # its period follows the parameter
        self._pacer: Pacer | None = None
        self._physics_thread: threading.Thread | None = None
        if not settings.lockstep:
            self._pacer = Pacer(self._world, self._publish_states)
            self._physics_thread = threading.Thread(target=self._pacer.run, args=(self._stopping, self._lock),
                                                    name='hexa_physics', daemon=True)
            self._physics_thread.start()
        with self._lock:
            self._publish_states()
        for endpoint in self._endpoints:
            endpoint.log_started(settings)

    # -- input ----------------------------------------------------------------------------

    def _on_accepted(self) -> None:
        """A vehicle took its command (its endpoint holds the lock): in lockstep, perhaps the last awaited."""
        if self._world.settings.lockstep:
            self._step_lockstep()

    def _on_geometry(self) -> None:
        """A vehicle's fixed frames changed (its endpoint holds the lock): /tf_static follows."""
        self._output.send_static()

    def _on_recorded(self, recorder: str, msg: Header) -> None:
        with self._lock:
            self._world.acknowledge(recorder, ns_from_time(msg.stamp))
            if self._world.settings.lockstep:
                self._step_lockstep()

    # -- time -----------------------------------------------------------------------------

    def _step_lockstep(self) -> None:
        """Step every publish period that has all its answers. Holds the lock."""
        world = self._world
        while world.ready_to_step:
            started = time.monotonic()
            wait = self._report.waited(started)
            world.advance(world.settings.steps_per_publish)
            stepped = time.monotonic()
            self._publish_states()
            self._report.period(wait, stepped - started, time.monotonic() - stepped)

    def finish(self) -> None:
        """Stop the physics thread: the world's own work ends; done before the nodes and the rclpy context go."""
        self._stopping.set()
        if self._physics_thread is not None:
            self._physics_thread.join(timeout=2.0)

    def destroy_node(self) -> None:
        self.finish()
        super().destroy_node()

    def _republish_if_waiting(self) -> None:
        """Send the current state again while the world waits for someone (lockstep) or is paused."""
        now = time.monotonic()
        settings = self._world.settings
        with self._lock:
            awaiting = self._world.awaiting()
            action = republish(bool(awaiting) or settings.paused, self._world.may_publish,
                               now - self._output.last_publish_wall, settings.lockstep_republish_period)
            if action is Republish.NONE:
                return  # not due, free-running, or a finished world that everyone has answered
            if action is Republish.SEND:
                self._report.republishes += 1
                self._output.send()
            else:  # a recorder still lacks the oldest state the writers hold: a republish would drop it
                self._report.republishes_withheld += 1
            wait = self._report.waited(now)
        if wait > settings.lockstep_warn_after and awaiting and not settings.paused:
            self.get_logger().warning(
                f'lockstep: waiting {wait:.1f} s at t = {self._world.time_ns / 1e9:.3f} s for: {", ".join(awaiting)}',
                throttle_duration_sec=5.0)

    # -- output ---------------------------------------------------------------------------

    def _publish_states(self) -> None:
        """Fill and send the clock and every vehicle's state. Holds the lock."""
        self._output.publish_states()
        self._report.wait_started = self._output.last_publish_wall

    def _publish_diagnostics(self) -> None:
        with self._lock:
            statuses = self._report.statuses(self._world, self._endpoints, self._pacer, self.get_namespace(),
                                             bool(self.hosted_nodes))
        array = DiagnosticArray()
        array.header.stamp = self._output.clock_msg.clock
        array.status = statuses
        self._diagnostics_pub.publish(array)

    # -- parameters -----------------------------------------------------------------------

    def _reconfigure_world(self, values: tuple) -> None:
        settings, _ = values
        with self._lock:
            self._world.reconfigure(settings)
            if settings.lockstep:
                self._step_lockstep()  # resumed with the awaited answers already in
        self._republish_timer.timer_period_ns = round(settings.lockstep_republish_period * 1e9)
        self.get_logger().info('parameters updated')


def main(args: list[str] | None = None) -> int:
    return run(DynamicsNode, 'hexa_dynamics', args)


if __name__ == '__main__':
    sys.exit(main())
