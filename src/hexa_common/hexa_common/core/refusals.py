"""One concept for every input a node of the suite refuses: an enum whose values are its counts' names.

The world refuses commands (`hexa_dynamics.physics.simulation.CommandRefusal`), the controller
its inputs (`hexa_control.node.conversions.InputRefusal`) and rotor-speed readings
(`hexa_control.control.fault_detection.ReadingRefusal`); each member's value is the key under
which the node counts it in /diagnostics, so a refusal, its count and its log line share a name.
"""

from __future__ import annotations

import enum


class Refusal(enum.Enum):
    """Why an input was not used (subclass it with the members); the value is its counter in /diagnostics."""

    @property
    def counter(self) -> str:
        return self.value
