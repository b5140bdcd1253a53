"""The lockstep rule, free of ROS: who holds the loop, and when the world sends a state again.

A lockstep world steps past a state only when every vehicle has the command stamped with it
(each `Simulator.answered`) and every recorder named in `lockstep_recorders` has said it holds
that state, or with `lockstep_recorder_lag` the state that many publish periods back
(`RecorderGate`): a slow recorder slows the loop instead of losing states. While it waits it
sends the current state again every `lockstep_republish_period` of wall time (`republish`),
unless one more sample would push out of the state writers' KEEP_LAST history a state that a
recorder still lacks (`RecorderGate.may_publish`).
"""

from __future__ import annotations

import collections
import enum
from collections.abc import Iterable


class RecorderGate:
    """The recorders' word (the newest stamp each holds) and the stamps the state writers still hold."""

    def __init__(self, recorders: Iterable[str], history_depth: int | None = None) -> None:
        """history_depth: how many samples each state topic's writer keeps (KEEP_LAST); None = not tracked."""
        self.recorded_ns = {recorder: -1 for recorder in recorders}
        # The stamps of the samples the state writers hold, oldest first: one per publish, republishes too.
        self._history: collections.deque[int] = collections.deque(maxlen=history_depth)

    def acknowledge(self, recorder: str, stamp_ns: int) -> None:
        """A recorder holds every state up to stamp_ns; unknown recorders are ignored."""
        if recorder in self.recorded_ns and stamp_ns > self.recorded_ns[recorder]:
            self.recorded_ns[recorder] = stamp_ns

    def behind(self, floor_ns: int) -> list[str]:
        """The recorders that do not yet hold the state at floor_ns."""
        return [recorder for recorder, stamp in self.recorded_ns.items() if stamp < floor_ns]

    def note_published(self, stamp_ns: int) -> None:
        """The state at stamp_ns went out once more on every state topic: a new state, or a republish."""
        self._history.append(stamp_ns)

    @property
    def may_publish(self) -> bool:
        """Whether one more sample on every state topic keeps, in the writers' history, every state that a
        recorder which has spoken does not yet hold.

        A full KEEP_LAST history drops its oldest sample for a new one, and a reliable writer resends
        only what it still has: a recorder stopped for a while (SIGSTOP, a slow disk) that had not yet
        taken a state would lose it to the republishes the world sends while it waits. Dropping a
        sample is safe when another copy of its stamp stays, or when every recorder that has spoken holds
        it (one that has not may not be matched, and gets only what comes after it is).
        """
        history = self._history
        if history.maxlen is None or len(history) < history.maxlen:
            return True
        oldest = history[0]
        if len(history) > 1 and history[1] == oldest:
            return True
        return all(stamp >= oldest for stamp in self.recorded_ns.values() if stamp >= 0)


def recorder_floor_ns(time_ns: int, period_ns: int, lag: int, finished: bool) -> int:
    """The oldest stamp a recorder may hold and still let the world step: `lag` periods back, but never
    before t = 0 (a recorder that has said nothing may not have matched the state topics yet), and once
    the world is finished, the current state itself."""
    return max(0, time_ns - (0 if finished else lag) * period_ns)


class Republish(enum.Enum):
    """What the world does with its current state at a republish tick."""

    NONE = 'none'  # not due yet, or nothing is awaited
    SEND = 'send'  # send it again: someone has not answered or not recorded it
    WITHHOLD = 'withhold'  # due, but the writers' history holds a state a recorder still lacks


def republish(waiting: bool, may_publish: bool, since_last_publish: float, period: float) -> Republish:
    """At a republish tick, `since_last_publish` s of wall time after the last publish, with the world
    `waiting` (lockstep, someone to hear from; or paused): whether to send the state again.

    Half a period of slack: the timer and the last publish are never exactly one period apart."""
    if since_last_publish < 0.5 * period or not waiting:
        return Republish.NONE
    return Republish.SEND if may_publish else Republish.WITHHOLD
