"""What the world says on /diagnostics: its lockstep waits and costs, and a status per vehicle.

The dynamics node notes each lockstep period's costs and each republish here; `statuses`
builds the DiagnosticStatus list from that and from the world, its vehicles and the pacer.
"""

from __future__ import annotations

import collections
import statistics
import time
from collections.abc import Sequence

from diagnostic_msgs.msg import DiagnosticStatus

from hexa_common.ros.diagnostics import diagnostic_status
from hexa_dynamics.node.vehicle_endpoint import VehicleEndpoint
from hexa_dynamics.physics.free_running import Pacer
from hexa_dynamics.physics.world import World


class WorldReport:
    """The world's lockstep accounting (wall time), and its /diagnostics statuses."""

    def __init__(self) -> None:
        self.wait_started = time.monotonic()  # wall time the current wait for answers began
        self.longest_wait = 0.0  # s
        self.republishes = 0
        self.republishes_withheld = 0  # held back: they would have pushed a state a recorder lacks out of history
        # Lockstep periods, s: (waiting for the answers, physics, building and publishing the states)
        self._period_costs: collections.deque[tuple[float, float, float]] = collections.deque(maxlen=2_000)

    def waited(self, now: float) -> float:
        """The wait so far, s of wall time, kept as the longest if it is."""
        wait = now - self.wait_started
        self.longest_wait = max(self.longest_wait, wait)
        return wait

    def period(self, wait: float, physics: float, publish: float) -> None:
        self._period_costs.append((wait, physics, publish))

    def world_status(self, world: World, pacer: Pacer | None) -> tuple[int, str, dict[str, object]]:
        settings = world.settings
        waiting = time.monotonic() - self.wait_started if settings.lockstep else 0.0
        awaiting = world.awaiting() if settings.lockstep and not world.finished else []
        level, message = DiagnosticStatus.OK, 'running'
        if world.finished:
            message = f'finished: holding at end_time {settings.end_time:g} s'
        elif settings.paused:
            message = 'paused: sim time held'
        elif awaiting and waiting > settings.lockstep_warn_after:
            level = DiagnosticStatus.WARN
            message = f'lockstep stalled {waiting:.1f} s, waiting for {", ".join(awaiting)}'
        values: dict[str, object] = {
            'sim_time': f'{world.time_ns / 1e9:.9f}', 'vehicles': len(world.vehicles),
            'lockstep': settings.lockstep, 'paused': settings.paused, 'finished': world.finished,
            'lockstep_awaited_stamp_ns': world.time_ns if settings.lockstep else '',
            'lockstep_waiting_for': ' '.join(awaiting), 'lockstep_current_wait': f'{waiting:.3f}',
            'lockstep_longest_wait': f'{self.longest_wait:.3f}', 'lockstep_republishes': self.republishes,
            'lockstep_republishes_withheld': self.republishes_withheld,
            **{f'recorded {r}': stamp for r, stamp in world.recorded_ns.items()},
        }
        if self._period_costs:
            for index, name in enumerate(('wait', 'physics', 'publish')):
                median = statistics.median(cost[index] for cost in self._period_costs)
                values[f'lockstep_{name}_median_us'] = f'{1e6 * median:.0f}'
        if pacer is not None:
            values.update(pacer.status_values())
        return level, message, values

    def statuses(self, world: World, endpoints: Sequence[VehicleEndpoint], pacer: Pacer | None,
                 namespace: str, several: bool) -> list[DiagnosticStatus]:
        """One status for the world and one per vehicle; merged into one for the single vehicle."""
        world_level, world_message, world_values = self.world_status(world, pacer)
        dropped = pacer.dropped_steps if pacer is not None else 0
        statuses = [] if not several else [diagnostic_status(
            'hexa_dynamics: world', namespace, world_level, world_message, world_values)]
        for endpoint in endpoints:
            sim = endpoint.sim
            if sim.halted_reason:
                level, message = DiagnosticStatus.ERROR, f'model halted: {sim.halted_reason}'
            elif sim.failsafe_active and sim.counters['commands_accepted'] and not world.settings.lockstep:
                level, message = DiagnosticStatus.WARN, 'failsafe: command timeout, motors spun down'
            elif sim.failsafe_active:  # nothing flies this vehicle yet: not OK, though nothing is broken
                level, message = DiagnosticStatus.WARN, 'failsafe: waiting for the first command; motors off'
            else:
                level, message = world_level, world_message
            faults = sim.vehicle.fault_text()
            if faults and level < DiagnosticStatus.ERROR:  # injected faults are what the user is testing: say so
                level, message = max(level, DiagnosticStatus.WARN), f'{message}; faults: {faults}'
            values = {**endpoint.status_values(), 'dropped_steps': dropped}
            if not several:  # the single vehicle carries the world's figures, and its worse state
                values = {**world_values, **values}
                if world_level > DiagnosticStatus.OK and world_message != message:
                    level, message = max(level, world_level), f'{world_message}; {message}'
            statuses.append(diagnostic_status('hexa_dynamics: simulation', endpoint.namespace, level, message,
                                              values))
        return statuses
