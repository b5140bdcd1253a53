"""Stopped rotors, found from the measured rotor speeds against the commanded ones.

A healthy motor follows its command through the motor lag; a stopped one decays to 0 and
stays there. A rotor is declared stopped when, for `failure_detection_time` of sim time
without a break, every reading had it commanded at least `failure_min_command` and measured
below `failure_speed_ratio` times that command. With the Firefly's 25 ms lag a healthy rotor
stepped from rest passes half its command in 17 ms, so the 0.1 s default cannot mistake it.

The evidence must be evidence (issue #25: three forged messages 0.06 s apart once made the
controller give up a healthy rotor for good):
- a reading is judged only if its stamp is not older than the last one judged and not ahead
  of the controller's own sim clock (the newest state it has flown) by more than
  `failure_stamp_tolerance`; the others are refused, and the node counts them. A late reading
  still ends a streak it contradicts from the streak's start on, so a forger stamping just
  ahead of the world cannot make the world's own readings void;
- suspicion needs readings over the whole window: two readings further apart than
  `failure_max_gap` break it, and any reading of the rotor turning clears it, so a forger
  must outvote every real reading of a whole window;
- a declared rotor is still commanded at `failure_min_command` (the probe, a tiny thrust the
  other loops absorb), and one that reads turning with it for `failure_recovery_time` is
  taken back into the mix: a motor that restarts, or a detection that was wrong.
When every rotor still counted healthy is low at once, none is declared: that is a common
cause (a simulator's failsafe spinning all motors down while commands come late), and a
controller that took it for six failures would have nothing left to fly with.
Pure Python; times in sim-time nanoseconds.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from hexa_common.core.parameter_spec import check_described, described
from hexa_common.core.refusals import Refusal


@dataclass(frozen=True)
class FailureDetection:
    """When the controller concludes by itself that a rotor has stopped, or has come back."""

    detect_rotor_failures: bool = described(True, 'Watch motor_speed for rotors that stay far below their command.')
    failure_speed_ratio: float = described(
        0.5, 'A rotor measured below this share of its command is suspect, 1.', minimum=0.0, maximum=1.0)  # 1
    failure_min_command: float = described(
        100.0, 'Only a command at least this fast is judged, rad/s; a rotor declared stopped is still commanded '
        'this fast, to see it if it restarts.', minimum=0.0, maximum=1e4)  # rad/s
    failure_detection_time: float = described(
        0.1, 'Sim time a rotor must stay suspect, reading after reading, before it is declared stopped, s.',
        positive=True, maximum=10.0)  # s
    failure_max_gap: float = described(
        0.02, 'Readings further apart than this, s of sim time, do not make one window of evidence.',
        positive=True, maximum=10.0)  # s
    failure_stamp_tolerance: float = described(
        0.01, 'A motor_speed stamped further ahead of the newest state flown than this is refused, s.',
        minimum=0.0, maximum=10.0)  # s
    failure_recovery_time: float = described(
        0.5, 'Sim time a declared rotor must read turning again before it is taken back into the mix, s.',
        positive=True, maximum=60.0)  # s

    def __post_init__(self) -> None:
        check_described(self)


@dataclass(frozen=True)
class DetectedFailure:
    """One rotor the detector declared stopped."""

    rotor: int  # from 0
    suspect_since_ns: int  # sim time the measured speed first stayed low
    detected_ns: int  # sim time it was declared stopped


class ReadingRefusal(Refusal):
    """Why a motor_speed reading was not judged. The value is its counter name in /diagnostics."""

    STALE = 'rejected_motor_speed_stale'  # older than the last reading judged
    FUTURE = 'rejected_motor_speed_future'  # ahead of the controller's sim clock


@dataclass(frozen=True)
class Judgement:
    """What one reading changed: refused, or the rotors newly declared stopped and taken back."""

    refused: ReadingRefusal | None = None
    found: tuple[DetectedFailure, ...] = ()
    restored: tuple[int, ...] = ()  # rotors (from 0) that read turning again for the recovery time


NO_CHANGE = Judgement()  # a reading judged that changed nothing: the usual answer, made once (it is frozen)


class RotorFailureDetector:
    """Declares rotors stopped, and back, from (commanded, measured) speed readings over sim time."""

    def __init__(self, settings: FailureDetection, rotor_count: int) -> None:
        self.settings = settings
        self._suspect_since: list[int | None] = [None] * rotor_count
        self._turning_since: list[int | None] = [None] * rotor_count  # declared rotors reading healthy
        self._last_ns: int | None = None  # stamp of the last reading judged
        self.detected: dict[int, DetectedFailure] = {}

    @property
    def settings(self) -> FailureDetection:
        return self._settings

    @settings.setter
    def settings(self, settings: FailureDetection) -> None:
        # The windows in sim-time ns, rounded once per setting rather than at every reading.
        self._settings = settings
        self._tolerance_ns = round(settings.failure_stamp_tolerance * 1e9)
        self._max_gap_ns = round(settings.failure_max_gap * 1e9)
        self._window_ns = round(settings.failure_detection_time * 1e9)
        self._recovery_ns = round(settings.failure_recovery_time * 1e9)

    def _restart_windows(self) -> None:
        self._suspect_since = [None] * len(self._suspect_since)
        self._turning_since = [None] * len(self._turning_since)

    def update(self, commanded: Sequence[float], measured: Sequence[float], stamp_ns: int,
               clock_ns: int | None = None) -> Judgement:
        """Judge one reading stamped stamp_ns; clock_ns is the controller's sim clock (None: not checked)."""
        settings = self.settings
        if not settings.detect_rotor_failures or not len(commanded) == len(measured) == len(self._suspect_since):
            return NO_CHANGE
        if self._last_ns is not None and stamp_ns < self._last_ns:
            self._contradict(commanded, measured, stamp_ns)
            return Judgement(ReadingRefusal.STALE)
        if clock_ns is not None and stamp_ns > clock_ns + self._tolerance_ns:
            return Judgement(ReadingRefusal.FUTURE)
        if self._last_ns is not None and stamp_ns - self._last_ns > self._max_gap_ns:
            self._restart_windows()  # a gap in the evidence: no window spans it
        self._last_ns = stamp_ns
        judgeable, lows = self._readings(commanded, measured)
        detected = self.detected
        judged = [rotor for rotor in range(len(commanded)) if rotor not in detected]
        if judged and all(lows[r] for r in judged):
            # Every rotor still counted healthy is low at once: a common cause (the simulator's failsafe
            # spinning all motors down, a reset, commands arriving late), not a failure of each.
            self._restart_windows()
            return NO_CHANGE
        if not detected and True not in lows:  # the usual reading: what the loop below does with it, at once
            self._suspect_since = [None] * len(lows)
            return NO_CHANGE
        window_ns, recovery_ns = self._window_ns, self._recovery_ns
        suspect_since, turning_since = self._suspect_since, self._turning_since
        found, restored = [], []
        for rotor, low in enumerate(lows):
            if rotor in detected:
                if judgeable[rotor] and not low:
                    since = turning_since[rotor]
                    if since is None:
                        turning_since[rotor] = since = stamp_ns
                    if stamp_ns - since >= recovery_ns:
                        del detected[rotor]
                        turning_since[rotor] = None
                        restored.append(rotor)
                else:
                    turning_since[rotor] = None
            elif low:
                since = suspect_since[rotor]
                if since is None:
                    suspect_since[rotor] = since = stamp_ns
                if stamp_ns - since >= window_ns:
                    detected[rotor] = DetectedFailure(rotor, since, stamp_ns)
                    suspect_since[rotor] = None
                    found.append(detected[rotor])
            else:
                suspect_since[rotor] = None
        return Judgement(None, tuple(found), tuple(restored)) if found or restored else NO_CHANGE

    def _readings(self, commanded: Sequence[float], measured: Sequence[float]) -> tuple[list[bool], list[bool]]:
        """Per rotor: whether it is commanded fast enough to judge, and whether, so judged, it turns slower
        than the speed ratio allows (low)."""
        minimum, ratio = self.settings.failure_min_command, self.settings.failure_speed_ratio
        judgeable = [command >= minimum for command in commanded]
        return judgeable, [fast and speed < ratio * command for fast, command, speed in zip(judgeable, commanded,
                                                                                             measured)]

    def _contradict(self, commanded: Sequence[float], measured: Sequence[float], stamp_ns: int) -> None:
        """A late reading adds no evidence, but one that contradicts a streak from its start on ends it:
        a forger that stamps a period ahead of the world makes the world's readings late, not void."""
        for rotor, (judgeable, low) in enumerate(zip(*self._readings(commanded, measured))):
            streak = self._turning_since if rotor in self.detected else self._suspect_since
            since = streak[rotor]
            contradicts = low if rotor in self.detected else (judgeable and not low)
            if since is not None and stamp_ns >= since and contradicts:
                streak[rotor] = None

    def probed(self, speeds: Sequence[float], rotors: Sequence[int] | None = None) -> tuple[float, ...]:
        """The command with each of `rotors` (default: every declared rotor) at the probe speed
        (failure_min_command), at least."""
        probed = self.detected if rotors is None else rotors
        if not probed:
            return tuple(speeds)
        probe = self.settings.failure_min_command
        return tuple(max(speed, probe) if rotor in probed else speed for rotor, speed in enumerate(speeds))
