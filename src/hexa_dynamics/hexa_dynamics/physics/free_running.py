"""Free-running pacing of a world against the wall clock, free of ROS.

Sim time advances at `real_time_factor` x the steady wall clock, but every physics step
integrates exactly the configured dt: the wall clock only decides when steps run. A world
that falls more than `MAX_CATCH_UP` s of sim time behind drops the backlog rather than
spiral, and counts the dropped steps.
"""

from __future__ import annotations

import collections
import threading
import time
from collections.abc import Callable
from contextlib import AbstractContextManager

from hexa_dynamics.physics.world import World

MAX_CATCH_UP = 0.25  # s of sim time one tick may integrate before it drops time
PAUSED_POLL = 0.01  # s of wall time between looks at a paused or finished world


class Pacer:
    """Decides, at each tick, how many steps are due; integrates them, publishing every period."""

    def __init__(self, world: World, publish: Callable[[], None]) -> None:
        self.world = world
        self._publish = publish
        self._origin_wall = 0.0
        self._origin_step = 0
        self._pace: float | None = None  # steps per wall second, or 0 while held
        self.dropped_steps = 0
        self.lateness: collections.deque[float] = collections.deque(maxlen=10_000)  # s behind, per late tick

    def tick(self, now: float) -> float:
        """Run the steps due at wall time `now` (s, monotonic); the wall time the next one is due."""
        world, settings = self.world, self.world.settings
        held = settings.paused or world.finished
        pace = 0.0 if held else settings.real_time_factor * settings.physics_rate
        if pace != self._pace:  # start, pause, resume, end or a new real_time_factor: re-anchor
            self._origin_wall, self._origin_step, self._pace = now, world.step_index, pace
        if not pace:
            return now + PAUSED_POLL
        behind = self._origin_step + int((now - self._origin_wall) * pace) - world.step_index
        if behind > 0:
            self.lateness.append(now - self._origin_wall - (world.step_index + 1 - self._origin_step) / pace)
        limit = int(MAX_CATCH_UP * settings.physics_rate)
        if behind > limit:
            self.dropped_steps += behind - limit
            self._origin_step -= behind - limit
            behind = limit
        self._advance_publishing(world.steps_to_end(behind))
        return self._origin_wall + (world.step_index + 1 - self._origin_step) / pace

    def run(self, stopping: threading.Event, lock: AbstractContextManager) -> None:
        """Tick against the steady wall clock until `stopping` is set, each tick under `lock`.

        Meant for a thread of its own: cheaper than a 1 kHz timer, and the wait between ticks
        ends at once when `stopping` is set.
        """
        while not stopping.is_set():
            with lock:
                next_due = self.tick(time.monotonic())
            stopping.wait(max(0.0, next_due - time.monotonic()))

    def _advance_publishing(self, steps: int) -> None:
        world = self.world
        steps_per_publish = world.settings.steps_per_publish
        while steps > 0:
            chunk = min(steps, steps_per_publish - world.step_index % steps_per_publish)
            world.advance(chunk)
            steps -= chunk
            if world.step_index % steps_per_publish == 0:
                self._publish()

    def status_values(self) -> dict[str, object]:
        values: dict[str, object] = {'dropped_steps': self.dropped_steps}
        if self.lateness:
            ordered = sorted(self.lateness)
            values['step_lateness_p99_ms'] = f'{1e3 * ordered[int(0.99 * (len(ordered) - 1))]:.3f}'
            values['step_lateness_max_ms'] = f'{1e3 * ordered[-1]:.3f}'
        return values
