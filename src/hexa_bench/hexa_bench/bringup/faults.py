"""Timed rotor faults of a scenario, and the vehicle parameters they come to.

A scenario's `faults:` list holds events such as

    faults:
      - {t: 5.0, rotor: 1, kind: stop}                 # rotor 1's motor stops at 5 s
      - {t: 8.0, rotor: 4, kind: efficiency, value: 0.6}  # rotor 4 delivers 60 % from 8 s

The suite holds the world at each event's time (its `end_time`), sets `rotor_failed` and
`rotor_efficiency` on every vehicle it flies (an Euler shadow too: it copies vehicle 1),
and lets the world go on, so a fault lands exactly at its time, in lockstep and free-running.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

KINDS = ('stop', 'efficiency')
FAULT_KEYS = {'t', 'rotor', 'kind', 'value'}


@dataclass(frozen=True)
class FaultEvent:
    """One fault, from sim time t on."""

    t: float  # s of sim time
    rotor: int  # from 1
    kind: str  # 'stop' or 'efficiency'
    value: float = 0.0  # the efficiency, in [0, 1] (kind 'efficiency')
    entry: int = -1  # its place in the scenario's faults list (from 0), for errors; -1 when built in code


def parse_faults(entries: Any, duration: float, fail_at: Callable[[int, str], Exception]) -> tuple[FaultEvent, ...]:
    """The checked events of a `faults:` list; fail_at(index, message) builds the error for entry index."""
    if entries is None:
        return ()
    if not isinstance(entries, list):
        raise fail_at(-1, f'faults must be a list of {{t, rotor, kind[, value]}}, got {entries!r}')
    events = []
    for index, entry in enumerate(entries):
        def fail(message: str, index: int = index) -> Exception:
            return fail_at(index, message)

        if not isinstance(entry, dict) or not {'t', 'rotor', 'kind'} <= set(entry):
            raise fail(f'each fault needs t, rotor and kind, got {entry!r}')
        unknown = set(entry) - FAULT_KEYS
        if unknown:
            raise fail(f'unknown fault key {sorted(unknown)[0]!r}; known: {sorted(FAULT_KEYS)}')
        t, rotor, kind = entry['t'], entry['rotor'], entry['kind']
        if isinstance(t, bool) or not isinstance(t, (int, float)) or not 0.0 < t < duration:
            raise fail(f'a fault time t must be in (0, duration = {duration:g}) s, got {t!r}')
        if isinstance(rotor, bool) or not isinstance(rotor, int) or rotor < 1:
            raise fail(f'rotor must be a rotor number from 1, got {rotor!r}')
        if kind not in KINDS:
            raise fail(f'kind must be one of {list(KINDS)}, got {kind!r}')
        value = entry.get('value', 0.0)
        if kind == 'efficiency' and (isinstance(value, bool) or not isinstance(value, (int, float))
                                     or not math.isfinite(value) or not 0.0 <= value <= 1.0):
            raise fail(f'an efficiency fault takes value in [0, 1], got {value!r}')
        if kind == 'stop' and 'value' in entry:
            raise fail('a stop takes no value')
        events.append(FaultEvent(float(t), rotor, kind, float(value), index))
    return tuple(sorted(events, key=lambda e: e.t))


def check_rotors(events: Sequence[FaultEvent], rotor_count: int,
                 fail_at: Callable[[int, str], Exception] = lambda _index, message: ValueError(message)) -> None:
    """Refuse an event for a rotor the flown vehicle does not have; fail_at(entry, message) builds the error."""
    for event in events:
        if event.rotor > rotor_count:
            raise fail_at(event.entry, f'faults: rotor {event.rotor} at t = {event.t:g} s: the vehicle has rotors '
                                       f'1-{rotor_count}')


def fault_times(events: Sequence[FaultEvent]) -> list[float]:
    """The distinct times at which the world must hold for faults, in order."""
    return sorted({event.t for event in events})


def fault_parameters(events: Sequence[FaultEvent], rotor_count: int, until: float) -> dict[str, list]:
    """rotor_failed and rotor_efficiency once every event up to sim time `until` has happened."""
    failed, efficiency = [False] * rotor_count, [1.0] * rotor_count
    for event in events:
        if event.t <= until:
            if event.kind == 'stop':
                failed[event.rotor - 1] = True
            else:
                efficiency[event.rotor - 1] = event.value
    return {'rotor_failed': failed, 'rotor_efficiency': efficiency}


def apply_faults(set_parameter: Callable[[str, str, Any], Any], node: str,
                 events: Sequence[FaultEvent], rotor_count: int, now: float) -> None:
    """Give a vehicle node (e.g. '/hexa1/hexa_dynamics') of rotor_count rotors the faults due by sim time `now`."""
    for name, value in fault_parameters(events, rotor_count, now).items():
        result = set_parameter(node, name, value)
        if not result.successful:
            raise RuntimeError(f'{node} refused {name} = {value}: {result.reason}')


class FaultWindow:
    """A vehicle's flight around its first fault, taken one recorded state at a time: the summary's figures.

    Each state is (t, altitude, yaw rate): s of sim time, m up, rad/s, in stamp order;
    detected_at is the sim time the controller first found a stopped rotor (its /diagnostics
    `first_failure_detected_s`), None if it never did.
    """

    def __init__(self, events: Sequence[FaultEvent], detected_at: float | None) -> None:
        self._at = events[0].t if events else None
        self._detected_at = detected_at
        self._altitude_at_fault: float | None = None  # the last state at or before the fault
        self._lowest_after = math.inf
        self._yaw_rates_after = 0.0
        self._after = 0

    def add(self, t: float, altitude: float, yaw_rate: float) -> None:
        at = self._at
        if at is None:
            return
        if t <= at:
            self._altitude_at_fault = altitude
        if t >= at:
            self._lowest_after = min(self._lowest_after, altitude)
            self._yaw_rates_after += yaw_rate
            self._after += 1

    def figures(self, any_state: bool) -> dict[str, Any]:
        """The figures; empty without faults or without a recorded state."""
        if self._at is None or not any_state:
            return {}
        figures: dict[str, Any] = {'fault_at_s': self._at, 'detection_latency_s': math.nan,
                                   'peak_altitude_loss_m': math.nan, 'mean_yaw_rate_after_rad_s': math.nan}
        if self._altitude_at_fault is not None and self._after:
            figures['peak_altitude_loss_m'] = max(0.0, self._altitude_at_fault - self._lowest_after)
            figures['mean_yaw_rate_after_rad_s'] = self._yaw_rates_after / self._after
        if self._detected_at is not None:
            figures['detection_latency_s'] = self._detected_at - self._at
        return figures
