"""Stopped rotors, found from the measured rotor speeds against the commanded ones.

A healthy motor follows its command through the motor lag; a stopped one decays to 0 and
stays there. A rotor is declared stopped when, for `failure_detection_time` of sim time
without a break, it was commanded at least `failure_min_command` and measured below
`failure_speed_ratio` times that command. With the Firefly's 25 ms lag a healthy rotor
stepped from rest passes half its command in 17 ms, so the 0.1 s default cannot mistake it.
When every rotor still counted healthy is low at once, none is declared: that is a common
cause (a simulator's failsafe spinning all motors down while commands come late), and a
controller that took it for six failures would have nothing left to fly with.
Pure Python; times in sim-time nanoseconds.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from hexa_dynamics.physics.parameter_spec import check_described, described


@dataclass(frozen=True)
class FailureDetection:
    """When the controller concludes by itself that a rotor has stopped."""

    detect_rotor_failures: bool = described(True, 'Watch motor_speed for rotors that stay far below their command.')
    failure_speed_ratio: float = described(
        0.5, 'A rotor measured below this share of its command is suspect, 1.', minimum=0.0, maximum=1.0)  # 1
    failure_min_command: float = described(
        100.0, 'Only a command at least this fast is judged, rad/s.', minimum=0.0, maximum=1e4)  # rad/s
    failure_detection_time: float = described(
        0.1, 'Sim time a rotor must stay suspect before it is declared stopped, s.', positive=True,
        maximum=10.0)  # s

    def __post_init__(self) -> None:
        check_described(self)


@dataclass(frozen=True)
class DetectedFailure:
    """One rotor the detector declared stopped."""

    rotor: int  # from 0
    suspect_since_ns: int  # sim time the measured speed first stayed low
    detected_ns: int  # sim time it was declared stopped


class RotorFailureDetector:
    """Declares rotors stopped from (commanded, measured) speed pairs over sim time."""

    def __init__(self, settings: FailureDetection, rotor_count: int) -> None:
        self.settings = settings
        self._suspect_since: list[int | None] = [None] * rotor_count
        self.detected: dict[int, DetectedFailure] = {}

    def update(self, commanded: Sequence[float], measured: Sequence[float], stamp_ns: int) -> list[DetectedFailure]:
        """Rotors newly declared stopped at stamp_ns (at most once each)."""
        settings = self.settings
        if not settings.detect_rotor_failures or not len(commanded) == len(measured) == len(self._suspect_since):
            return []
        window_ns = round(settings.failure_detection_time * 1e9)
        judged = [rotor for rotor in range(len(commanded)) if rotor not in self.detected]
        if judged and all(commanded[r] >= settings.failure_min_command
                          and measured[r] < settings.failure_speed_ratio * commanded[r] for r in judged):
            # Every rotor still counted healthy is low at once: a common cause (the simulator's failsafe
            # spinning all motors down, a reset, commands arriving late), not a failure of each.
            self._suspect_since = [None] * len(self._suspect_since)
            return []
        found = []
        for rotor, (command, speed) in enumerate(zip(commanded, measured)):
            if rotor in self.detected:
                continue
            if command >= settings.failure_min_command and speed < settings.failure_speed_ratio * command:
                since = self._suspect_since[rotor]
                if since is None:
                    self._suspect_since[rotor] = since = stamp_ns
                if stamp_ns - since >= window_ns:
                    self.detected[rotor] = DetectedFailure(rotor, since, stamp_ns)
                    found.append(self.detected[rotor])
            else:
                self._suspect_since[rotor] = None
        return found
