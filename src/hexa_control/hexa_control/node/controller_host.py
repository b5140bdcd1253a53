"""The `hexa_controller_host` node: one process, one executor, a `hexa_controller` per vehicle.

    controller_host --ros-args -p "vehicles:=['/hexa1', '/hexa2']" --params-file <vehicle file> ...

Each namespace of `vehicles` gets its own `/<ns>/hexa_controller`, the node `controller_node`
would be under `-r __ns:=<ns>`: the same topics, parameters, diagnostics and refusals, its
parameters read from the files by its full name (or `/**`), `use_sim_time` excepted: the host's
one /clock subscription drives every hosted clock (`share_sim_time`). Only the process is shared, as
the dynamics world shares one for its vehicles: with many vehicles in lockstep, one wake-up
of one executor answers every vehicle whose odometry has come, where a process per vehicle
pays a wake-up, a context switch and its own DDS threads for each. The host's own
parameters are `vehicles` and, as every node's, `busy_wait`.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from typing import Any

from rclpy.node import Node

from hexa_common.ros.node_main import SpinParameters, run
from hexa_common.ros.rclpy_private import drive_clock_from
from hexa_common.ros.ros_parameters import DataclassParameters
from hexa_control.node.controller_node import ControllerNode
from hexa_control.node.parameters import ControllerHostParameters


class ControllerHost(Node):
    """Hosts the controllers; `node_main.run` spins them with it on one executor and destroys them."""

    def __init__(self) -> None:
        super().__init__('hexa_controller_host')
        self._parameter_set = DataclassParameters(self, (ControllerHostParameters, SpinParameters), None)
        settings, _ = self._parameter_set.values
        if not settings.vehicles:  # not in the dataclass: its default, empty, must construct
            raise ValueError('vehicles must name at least one namespace (for one vehicle, run controller_node)')
        # The commands of one executor pass go out together, after it: the world steps only once it has
        # every vehicle's, so one burst costs it no time and wakes it once, not once per vehicle.
        self._outbox: list[tuple[Any, bytes]] = []
        self.hosted_nodes = [ControllerNode(namespace, self._outbox) for namespace in settings.vehicles]
        share_sim_time(self, self.hosted_nodes)
        self.get_logger().info(f'controlling {len(self.hosted_nodes)} vehicles: {", ".join(settings.vehicles)}')

    def after_spin_once(self) -> None:
        """Publish the commands the last executor pass computed (`node_main.run` calls it after each)."""
        for publisher, data in self._outbox:
            publisher.publish(data)
        self._outbox.clear()


def share_sim_time(host: Node, hosted: Sequence[Node]) -> None:
    """One /clock subscription for the process: every hosted node's clock follows the host's.

    rclpy gives each node on sim time a /clock subscription of its own, so each /clock message
    cost the host a take and a callback per vehicle and period. rclpy has no public handle on a
    node's TimeSource: `rclpy_private.drive_clock_from` uses the private one (and does nothing on
    stock rclpy), and test_controller_host checks that the host holds the only subscription.
    `use_sim_time` is the host's (the suite sets it in `/**`): a hosted node must start with the same.
    """
    sim_time = host.get_parameter('use_sim_time').value
    for node in hosted:
        if node.get_parameter('use_sim_time').value != sim_time:
            raise ValueError(f'{node.get_fully_qualified_name()}: use_sim_time must be the host\'s ({sim_time}): '
                             'the hosted controllers share its clock; set it under /**')
        drive_clock_from(host, node)


def main(args: list[str] | None = None) -> int:
    return run(ControllerHost, 'hexa_controller_host', args)


if __name__ == '__main__':
    sys.exit(main())
