"""Many vehicles on one sim clock, free of ROS: the lockstep rule and the recorders' word.

A `World` advances every `Simulator` it holds by the same steps, so all vehicles share
one time. In lockstep it steps past a state only when every vehicle has taken the command
stamped with it and every recorder named in `WorldParameters.lockstep_recorders` has said
it holds that state (or, with `lockstep_recorder_lag`, the state that many publish periods
back): a slow recorder slows the loop instead of losing states. With
`end_time` it stops stepping there and holds, in either mode. It never publishes a sample that
would push out of the state writers' history a state a recorder still lacks (`may_publish`).
"""

from __future__ import annotations

import collections
from collections.abc import Mapping

from hexa_dynamics.physics.simulation import Simulator
from hexa_dynamics.physics.world_parameters import WorldParameters


class World:
    """The vehicles of one process, stepped together."""

    def __init__(self, settings: WorldParameters, vehicles: Mapping[str, Simulator],
                 history_depth: int | None = None) -> None:
        """history_depth: how many samples each state topic's writer keeps (KEEP_LAST); None = not tracked."""
        if not vehicles:
            raise ValueError('a world needs at least one vehicle')
        self.settings = settings
        self.vehicles = dict(vehicles)  # namespace -> simulator, in the order given
        self.recorded_ns = {recorder: -1 for recorder in settings.lockstep_recorders}
        self._clock = next(iter(self.vehicles.values()))
        # The stamps of the samples the state writers hold, oldest first: one per publish, republishes too.
        self._history: collections.deque[int] = collections.deque(maxlen=history_depth)

    @property
    def step_index(self) -> int:
        return self._clock.step_index

    @property
    def time_ns(self) -> int:
        """Sim time of the current state, exact integer nanoseconds."""
        return self._clock.time_ns

    @property
    def period_ns(self) -> int:
        return self._clock.period_ns

    @property
    def end_step(self) -> int | None:
        """The physics step at which the world holds, or None when it never does."""
        if self.settings.end_time <= 0.0:
            return None
        return round(self.settings.end_time * self.settings.physics_rate)

    @property
    def finished(self) -> bool:
        end = self.end_step
        return end is not None and self.step_index >= end

    def steps_to_end(self, steps: int) -> int:
        """How many of `steps` the world may take before it reaches end_time."""
        end = self.end_step
        return steps if end is None else max(0, min(steps, end - self.step_index))

    def acknowledge(self, recorder: str, stamp_ns: int) -> None:
        """A recorder holds every state up to stamp_ns; unknown recorders are ignored."""
        if recorder in self.recorded_ns and stamp_ns > self.recorded_ns[recorder]:
            self.recorded_ns[recorder] = stamp_ns

    @property
    def recorder_floor_ns(self) -> int:
        """The oldest stamp a recorder may hold and still let the world step: `lockstep_recorder_lag`
        periods back, but never before t = 0 (a recorder that has said nothing may not have matched
        the state topics yet), and once the world is finished, the current state itself."""
        lag = 0 if self.finished else self.settings.lockstep_recorder_lag
        return max(0, self.time_ns - lag * self.period_ns)

    def awaiting(self) -> list[str]:
        """Lockstep: what the current state still waits for, e.g. ['/hexa2 command', '/hexa_bench recorded']."""
        if not self.settings.lockstep:
            return []
        floor = self.recorder_floor_ns
        waiting = [f'{namespace} command' for namespace, sim in self.vehicles.items() if not sim.answered]
        waiting += [f'{recorder} recorded' for recorder, stamp in self.recorded_ns.items() if stamp < floor]
        return waiting

    @property
    def ready_to_step(self) -> bool:
        """Lockstep: every answer and every recorder is in, the state it leads to may go out (`may_publish`),
        and time is neither held nor at its end."""
        if self.settings.paused or self.finished:
            return False
        floor = self.recorder_floor_ns
        return (all(sim.answered for sim in self.vehicles.values())
                and all(stamp >= floor for stamp in self.recorded_ns.values()) and self.may_publish)

    def note_published(self) -> None:
        """The current state went out once more on every state topic: a new state, or a republish."""
        self._history.append(self.time_ns)

    @property
    def may_publish(self) -> bool:
        """Whether one more sample on every state topic keeps, in the writers' history, every state that a
        lockstep recorder which has spoken does not yet hold.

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

    def advance(self, steps: int) -> None:
        """Integrate every vehicle `steps` physics steps."""
        for sim in self.vehicles.values():
            sim.advance(steps)

    def reconfigure(self, settings: WorldParameters) -> None:
        """New world-wide settings (the read-only ones cannot change while the node runs)."""
        self.settings = settings
        for sim in self.vehicles.values():
            sim.world = settings
