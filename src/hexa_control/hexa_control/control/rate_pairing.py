"""The rate loop on the gyroscope: each odometry is flown with the IMU reading of its own stamp.

Pure Python. The world sends a period's odometry and IMU as two messages, in an order the network
keeps or not; pairing them by stamp, whichever arrives second releasing the state, makes the
command depend on the stamp alone, so a lockstep run stays the same every time. Rates are kept
as the message gives them (the odometry's body axes), converted with the odometry's convention.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable
from dataclasses import replace
from typing import Any

from hexa_common.core.rotations import Vector3
from hexa_control.control.interfaces import FlightState

DEPTH = 32  # stamps of IMU readings kept: a lockstep world is never more than a few periods ahead

Paired = tuple[FlightState, int, Any]  # the state with the gyroscope's rate, its stamp, and what came with it


class RatePairing:
    """Holds the newest odometry until the IMU of its stamp is in, and IMU readings until their odometry."""

    def __init__(self, to_core: Callable[[Any, Vector3], Vector3], depth: int = DEPTH) -> None:
        """to_core(extra, rate): the message's rate in the core's FRD axes, given the odometry's extra (its
        frame convention)."""
        self._to_core, self._depth = to_core, depth
        self._rates: OrderedDict[int, Vector3] = OrderedDict()
        self._waiting: Paired | None = None

    def odometry(self, state: FlightState, stamp_ns: int, extra: Any) -> Paired | None:
        """The odometry of stamp_ns: flown now if its IMU reading is in, else held for it (None)."""
        rate = self._rates.get(stamp_ns)
        if rate is None:
            self._waiting = (state, stamp_ns, extra)
            return None
        return replace(state, angular_velocity=self._to_core(extra, rate)), stamp_ns, extra

    def imu(self, stamp_ns: int, rate: Vector3) -> Paired | None:
        """An IMU reading (its rate as the message gives it); the held odometry of that stamp, if any, to fly."""
        self._rates[stamp_ns] = rate
        self._rates.move_to_end(stamp_ns)
        while len(self._rates) > self._depth:
            self._rates.popitem(last=False)
        waiting = self._waiting
        if waiting is None or waiting[1] != stamp_ns:
            return None
        self._waiting = None
        state, stamp, extra = waiting
        return replace(state, angular_velocity=self._to_core(extra, rate)), stamp, extra
