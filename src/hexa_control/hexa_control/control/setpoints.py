"""Setpoints that take effect at their stamps, and the body rate a stamped attitude trajectory implies.

Pure Python, no rclpy. Stamps are sim time in integer nanoseconds. A setpoint stamped ahead
waits until the state's time reaches it, so a trajectory sent in one burst is flown to the
period; one stamped 0 or in the past takes effect at the next state. Two consecutive
attitude setpoints of a stream (at most `TRAJECTORY_INTERVAL` apart) give the trajectory's
own body rate, which is fed forward to the rate loop for one interval; after that, with no
newer setpoint, the trajectory has stopped and so does the feed-forward. Setpoints further
apart are steps, not a trajectory: the controller turns to them on its own.

A `Trajectory` (`command/trajectory`) is queued the same way, by the stamp its time 0 is at
(stamp 0: the next state's time); while it is in force every state gets its sample at that
state's time, with the velocity and acceleration it carries fed forward, until a later setpoint
or trajectory takes over. After its last point it holds that point.
"""

from __future__ import annotations

import heapq
import itertools

from hexa_common.core.rotations import quaternion_conjugate, quaternion_log, quaternion_multiply
from hexa_common.core.trajectory import Trajectory
from hexa_control.control.interfaces import Setpoint

DEFAULT_CAPACITY = 100_000  # queued future setpoints; bounds memory against a flood
TRAJECTORY_INTERVAL = 100_000_000  # ns: setpoints this close or closer are one stream (10 Hz and faster)


class SetpointSchedule:
    """The setpoint in force and the queue of those waiting for their time, in stamp order."""

    def __init__(self, capacity: int = DEFAULT_CAPACITY) -> None:
        self.capacity = capacity
        self.current: Setpoint | None = None
        self._current_stamp: int | None = None  # ns, of the setpoint in force
        self._feed_forward_until: int | None = None  # ns: the current rate feed-forward ends then
        self._pending: list[tuple[int, int, Setpoint | Trajectory]] = []  # heap of (stamp ns, arrival, entry)
        self._trajectory: tuple[int, Trajectory] | None = None  # (its time 0, ns; it) while one is in force
        self._arrivals = itertools.count()  # keeps setpoints of one stamp in arrival order

    def __len__(self) -> int:
        """Setpoints still waiting for their stamp."""
        return len(self._pending)

    def push(self, stamp_ns: int, setpoint: Setpoint | Trajectory) -> bool:
        """Queue a setpoint, or a trajectory whose time 0 is the stamp; False (and nothing kept) when the
        queue is full."""
        if len(self._pending) >= self.capacity:
            return False
        heapq.heappush(self._pending, (stamp_ns, next(self._arrivals), setpoint))
        return True

    def hold(self, setpoint: Setpoint) -> None:
        """Put a setpoint in force now, with no stamp (e.g. hold where the vehicle is)."""
        self.current, self._current_stamp, self._feed_forward_until = setpoint, None, None
        self._trajectory = None

    def clear(self) -> None:
        """Forget the setpoint in force and every queued one."""
        self.current, self._current_stamp, self._feed_forward_until, self._pending = None, None, None, []
        self._trajectory = None

    def take_due(self, now_ns: int) -> Setpoint | None:
        """Put in force every queued setpoint whose stamp has come, in stamp order; the one in force."""
        while self._pending and self._pending[0][0] <= now_ns:
            stamp, _, setpoint = heapq.heappop(self._pending)
            if isinstance(setpoint, Trajectory):
                # Stamp 0: "start now", as RotorS reads a trajectory's header; any other is its time 0.
                self._trajectory = (stamp if stamp else now_ns, setpoint)
                self._current_stamp = self._feed_forward_until = None
                continue
            self._trajectory = None
            previous_stamp = self._current_stamp
            self.current = with_trajectory_rate(self.current, previous_stamp, setpoint, stamp)
            self._current_stamp = stamp
            self._feed_forward_until = None if previous_stamp is None else stamp + (stamp - previous_stamp)
        if self._trajectory is not None:
            start, trajectory = self._trajectory
            self.current = trajectory_setpoint(trajectory, (now_ns - start) * 1e-9)
            return self.current
        if (self.current is not None and self._feed_forward_until is not None and now_ns > self._feed_forward_until
                and any(self.current.angular_velocity)):
            # The stream stopped: hold the last attitude, without turning.
            self.current = Setpoint(self.current.position, self.current.yaw, self.current.attitude)
        return self.current


def with_trajectory_rate(previous: Setpoint | None, previous_stamp: int | None, setpoint: Setpoint,
                         stamp: int) -> Setpoint:
    """An attitude setpoint with the body rate that takes the previous attitude to it in the stamps' interval."""
    if (setpoint.attitude is None or previous is None or previous.attitude is None or previous_stamp is None
            or not 0 < stamp - previous_stamp <= TRAJECTORY_INTERVAL):
        return setpoint
    step = quaternion_log(quaternion_multiply(quaternion_conjugate(previous.attitude), setpoint.attitude))
    dt = (stamp - previous_stamp) * 1e-9
    return Setpoint(setpoint.position, setpoint.yaw, setpoint.attitude, tuple(component / dt for component in step))


def trajectory_setpoint(trajectory: Trajectory, t: float) -> Setpoint:
    """The setpoint of a trajectory t seconds after its start (its frame is the core's NED): its yaw
    rate, about the world's down axis, fed forward as the body's (near level they agree)."""
    sample = trajectory.sample(t)
    rate = (0.0, 0.0, sample.yaw_rate) if sample.yaw_rate else (0.0, 0.0, 0.0)
    return Setpoint(sample.position, sample.yaw, None, rate, sample.velocity, sample.acceleration)
