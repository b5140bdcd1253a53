"""Every use of rclpy's private API outside the lean executor, in one place, and the switch that drops it.

rclpy (Jazzy, as pinned) has no public handle for two things the suite does, each measured
or needed:
- `Node._parameter_overrides`: the --params-file and -p values rcl matched to a node. The
  nodes read it before they declare anything, to refuse a key no node of the suite declares
  (rclpy keeps such a value silently, so `masss: 2.0` would fly the default mass).
- `Node._time_source`: a node's TimeSource. The controller host detaches each hosted node's
  own /clock subscription and drives its clock from the host's, so one /clock message costs the
  host one take, not one per vehicle and period.
The lean executor (`lean_executor`) is the third user; it keeps its own (rclpy's wait set and
the executor's guard conditions) and has its own switch, HEXA_EXECUTOR=single_threaded.

`HEXA_RCLPY=stock` in the environment makes every node of the suite use rclpy's public API
only: rclpy's SingleThreadedExecutor, a /clock subscription per hosted node, and no check of
undeclared overrides (none is possible then: a typo in a parameter file goes unnoticed, as
in any rclpy node). test_rclpy_private names each attribute, so an rclpy upgrade that moves
one fails there, by name, and not in a flight.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from typing import Any

from rclpy.node import Node

STOCK_SWITCH = 'HEXA_RCLPY'


def stock_rclpy() -> bool:
    """Whether this process runs on rclpy's public API only (HEXA_RCLPY=stock)."""
    value = os.environ.get(STOCK_SWITCH, '')
    if value not in ('', 'stock'):
        raise ValueError(f"{STOCK_SWITCH} must be 'stock' or unset, got {value!r}")
    return value == 'stock'


def parameter_overrides(node: Node) -> Mapping[str, Any] | None:
    """The parameter overrides rcl matched to node, by name; None on stock rclpy (no public view)."""
    if stock_rclpy():
        return None
    return node._parameter_overrides  # noqa: SLF001 - no public view; see the module's docstring


def drive_clock_from(host: Node, hosted: Node) -> bool:
    """Drop hosted's own /clock subscription and drive its clock from host's TimeSource; False (and nothing
    done) on stock rclpy, where each node keeps its own."""
    if stock_rclpy():
        return False
    hosted._time_source.detach_node()  # noqa: SLF001 - drops its /clock subscription
    host._time_source.attach_clock(hosted.get_clock())  # noqa: SLF001
    return True
