"""The suite's start-up waits: each bounded, the bound growing with the vehicles, and a wait that runs
out names every node still missing and what it did not do; and, at the end of a lockstep flight, the
wait for the world to count the last answers."""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Sequence
from typing import Any

from hexa_bench.bringup.processes import NodeProcess
from hexa_common.ros.interface import COMMAND

LAST_ANSWER_WAIT = 5.0  # s of wall time for the world to count the last answers: ten of its diagnostics periods


def startup_timeout(vehicles: int) -> float:
    """Wall time, s, for the graph of a run with this many vehicles to connect."""
    return 30.0 + 5.0 * vehicles


class StartupWaits:
    """Waits of one run's start-up, spun on its probe, failing at once if a watched process exits."""

    def __init__(self, probe: Any, vehicles: int, processes: Sequence[NodeProcess]) -> None:
        self.probe, self.vehicles, self.processes = probe, vehicles, processes
        self.timeout = startup_timeout(vehicles)

    def until(self, missing: Callable[[], list[str]], what: str) -> None:
        """Spin until missing() is empty; a timeout names each node still missing and what it did not do."""
        try:
            self.probe.spin_until(lambda: not missing(), self.timeout, what, watch=self.processes)
        except TimeoutError:
            late = missing()
            raise TimeoutError(f'{_some(late)}: no answer {what} within {self.timeout:g} s (the start-up timeout '
                               f'for {self.vehicles} vehicle(s))') from None

    def last_answers(self, watch: Any) -> None:
        """Until the world has counted the answer to its last state (RunWatch.last_answers_counted), at most
        LAST_ANSWER_WAIT: a controller that never answers it leaves the world's counts as they stand, and
        hexa_suite warns of it (`RunWatch.unanswered_last_states`)."""
        with contextlib.suppress(TimeoutError):
            self.probe.spin_until(watch.last_answers_counted, LAST_ANSWER_WAIT,
                                  'the world to count the answers to its last state', watch=self.processes)

    def external_controllers(self, namespaces: Sequence[str], setpoints: Sequence[Any]) -> None:
        """Until each vehicle has a publisher of its commands and a subscriber of its setpoints."""
        def uncontrolled() -> list[str]:
            return [namespace for namespace, setpoint in zip(namespaces, setpoints)
                    if not self.probe.node.count_publishers(COMMAND.under(namespace))
                    or not setpoint.get_subscription_count()]

        try:
            self.probe.spin_until(lambda: not uncontrolled(), self.timeout, 'external controllers',
                                  watch=self.processes)
        except TimeoutError:
            raise TimeoutError(f'nobody controls {_some(uncontrolled())}: no publisher of command/motor_speed and '
                               f'subscriber of setpoint within {self.timeout:g} s (the start-up timeout for '
                               f'{self.vehicles} vehicle(s))') from None


def _some(names: list[str]) -> str:
    return f'{", ".join(names[:8])}{" and others" if len(names) > 8 else ""}'
