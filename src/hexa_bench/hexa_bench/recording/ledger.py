"""What a recorder holds, free of ROS: one copy of each stamp, and how far it holds everything.

In lockstep the world republishes a state (same stamp) while it waits, and a controller
answers each copy, so a recorder sees repeats. The ledger keeps the first message of each
stamp per topic and says, as one stamp, up to where the recorder holds every vehicle's
state: the world waits for that word before it steps on (`lockstep_recorders`).

The rule: every state topic has reached the stamp; `/clock` has too; and every command
topic holds the answer to the state before it (the world took that answer before it
stepped). A clock or command topic that nobody publishes (an Euler shadow flies another
vehicle's commands) is not waited for: the recorder says which have publishers. But the first
word waits up to `clock_grace` s for a clock topic (`/clock`, `/tf`) that has no publisher yet:
the world that sends the states sends those too, and their writers can match the recorder after
its state writers (a run under load lost the /clock of t = 0 to 0.168 s that way, and two runs'
bags differed).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable


class RecordLedger:
    """Per-topic newest stamps, and the stamp up to which every state is held."""

    def __init__(self, state_topics: Iterable[str], clock_topics: Iterable[str] = (),
                 command_topics: Iterable[str] = (), *, clock_grace: float = 0.0,
                 now: Callable[[], float] = time.monotonic) -> None:
        self._clock_grace = clock_grace  # s of `now` the first word waits for a clock without a publisher
        self._now = now
        self._grace_ends: float | None = None  # when that wait ends, from the first try
        self.newest: dict[str, int] = {t: -1 for t in (*state_topics, *clock_topics, *command_topics)}
        self._states = tuple(state_topics)
        self._clocks = tuple(clock_topics)
        self._commands = tuple(command_topics)
        self.counts = dict.fromkeys(self.newest, 0)  # distinct stamps recorded
        self.repeats = dict.fromkeys(self.newest, 0)  # copies of a stamp already held, not recorded
        self.recorded_ns = -1

    def accept(self, topic: str, stamp: int) -> bool:
        """Whether a message is new (record it) or a copy of a stamp already held (skip it)."""
        if stamp <= self.newest.get(topic, -1):
            self.repeats[topic] = self.repeats.get(topic, 0) + 1
            return False
        self.newest[topic] = stamp
        self.counts[topic] = self.counts.get(topic, 0) + 1
        return True

    def advance(self, published: Callable[[str], bool] = lambda _topic: True) -> bool:
        """Move `recorded_ns` as far as the rule allows; whether it moved.

        `published(topic)` says whether a clock or command topic not heard yet has a publisher;
        a heard one is waited for without asking.
        """
        if not self._states:
            return False
        candidate = min(map(self.newest.__getitem__, self._states))  # per message: in C, not a generator
        if candidate <= self.recorded_ns:
            return False

        def behind(topic: str, bound: int) -> bool:
            newest = self.newest[topic]
            return newest < bound and (newest >= 0 or published(topic))

        def clock_behind(topic: str) -> bool:
            return behind(topic, candidate) or (self.newest[topic] < candidate and self._awaiting_first_clock())

        if any(map(clock_behind, self._clocks)) or any(behind(t, self.recorded_ns) for t in self._commands):
            return False
        self.recorded_ns = candidate
        return True

    def _awaiting_first_clock(self) -> bool:
        """Whether the first word still waits for an unheard clock without a publisher (`clock_grace`)."""
        if self.recorded_ns >= 0 or self._clock_grace <= 0.0:
            return False
        now = self._now()
        if self._grace_ends is None:
            self._grace_ends = now + self._clock_grace
        return now < self._grace_ends
